"""Reproduce the paper's studies: ``python -m rw_studies.paper --study NAME``.

Each study runs in process (rw_studies.closed_loop, no ROS) and writes
``<out>/<name>/metrics.json`` and its figures. Studies are registered in STUDIES as
name -> (module, summary); the module has ``run(out_dir: pathlib.Path) -> dict`` returning
its metrics. To add one, write the module and add a line here.
"""

from __future__ import annotations

import argparse
import importlib
import json
import pathlib
import sys
from collections.abc import Sequence

from rw_common.config import ConfigError, writable_dir

STUDIES: dict[str, tuple[str, str]] = {
    "pendulum": ("rw_studies.pendulum_study",
                 "§2.2, Fig. 2: reaction-wheel pendulum under a 0 -> 0.8 g lateral ramp, zero_ref law, "
                 "poles -6, -6 +/- 5.29i; final roll, steady wheel-speed error, peak torque and power"),
    "eigenmodes": ("rw_studies.eigenmodes_study",
              "§3: motorcycle plant modes (plant developer)"),
    "manoeuvre": ("rw_studies.manoeuvre_study",
                  "§3.3, Figs. 4-9: motorcycle at 20 m/s, steer ramp to 0.8 deg in 4 s, 10 s, every "
                  "controller mode overlaid (zero_ref, moving_ref, moving_ref_throw, gain_scheduled)"),
    "steady_turn": ("rw_studies.steady_turn_study",
                    "§3.3 steady turn at 20 m/s: steer needed vs lean (0-0.6 rad), published and "
                    "paper-like generic tyres; the lean of the paper's 0.8 deg steer (docs/steady_turn.md)"),
    "tyre_sensitivity": ("rw_studies.tyre_sensitivity_study",
                         "§3.3 manoeuvre on each stand-in tyre: the camber-slope criterion 1 - s, "
                         "closed-loop linearisation and runs, the paper's poles where stable"),
    "whipple": ("rw_studies.whipple_study",
                "Whipple bicycle benchmark (Meijaard et al. 2007) on the plant: weave and capsize speeds, "
                "Table 2 eigenvalues 0-10 m/s, convergence as the knife-edge tyres stiffen"),
    "robustness": ("rw_studies.robustness_study",
                   "§3.3 manoeuvre under 120 random perturbations of tyre stiffness and camber curve, CoM "
                   "height, mass, speed and ramp time (rw_studies/config/robustness.yaml), moving_ref and "
                   "moving_ref_throw: peak power and torque, capsized or saturated (rw_studies.sweep)"),
    "turn_pendulum": ("rw_studies.turn_pendulum_study",
                      "§3.3 reduction: the manoeuvre's lateral acceleration on the pendulum, every mode, "
                      "paper and retuned poles (the throw's design case, docs/throw.md)"),
}


def run_study(name: str, out_root: pathlib.Path) -> dict:
    """Run one study into ``out_root/<name>``; returns its metrics."""
    module = importlib.import_module(STUDIES[name][0])
    return module.run(out_root / name)


def write_json(path: pathlib.Path, data: dict) -> None:
    """Write ``data`` as indented JSON, creating the folder."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2) + "\n")


def _parser() -> argparse.ArgumentParser:
    lines = "\n".join(f"  {name:10s} {summary}" for name, (_, summary) in STUDIES.items())
    return argparse.ArgumentParser(
        prog="python -m rw_studies.paper",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Reproduce the studies of 'Enhanced Motorcycle Roll Stability by use of a Reaction "
                    "Wheel Actuator' in process (no ROS). Each writes <out>/<study>/metrics.json and "
                    "its figures; parameters come from config/*.yaml.",
        epilog=f"studies:\n{lines}\n\nexamples:\n  make paper STUDY=pendulum\n"
               "  python -m rw_studies.paper --study pendulum --out /tmp/paper\n"
               "  python -m rw_studies.paper --list")


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    """Command-line arguments."""
    parser = _parser()
    parser.add_argument("--study", default="all", choices=["all", *STUDIES],
                        help="which study to run (default: all)")
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("results/paper"),
                        help="output folder (default: results/paper)")
    parser.add_argument("--list", action="store_true", help="list the studies with what each reproduces")
    return parser.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the process exit code."""
    args = parse_args(argv)
    if args.list:
        for name, (_, summary) in STUDIES.items():
            print(f"{name:16s} {summary}")
        return 0
    names = list(STUDIES) if args.study == "all" else [args.study]
    try:
        writable_dir(args.out, "--out")
    except ConfigError as exc:
        print(f"paper: {exc}", file=sys.stderr)
        return 2
    for name in names:
        metrics = run_study(name, args.out)
        print(f"paper: {name}: {json.dumps(metrics)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
