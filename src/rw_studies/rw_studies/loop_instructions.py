"""Instructions per control period of the in-process loop, counted by valgrind's callgrind.

The load-free companion of plant_realtime_factor: on a shared host the CPU time of the same
loop drifts by 2x, its instruction count does not. A study's manoeuvre runs in a child process
under callgrind for a short and a long duration (the same start-up, imports and set-up in
both), and the difference of their instruction counts over the control periods between is
the loop's cost per period, for each controller backend. ``PYTHONHASHSEED`` is fixed so the
two runs differ only by the periods.

    python -m rw_studies.loop_instructions run --study manoeuvre --duration-s 1.0 --controller compiled

runs the loop once (the child); ``rw_studies.bench`` entry ``loop_instructions`` measures.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import re
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor

COLLECTED = re.compile(r"Collected : (\d+)")
HASH_SEED = "0"


def run_once(study: str, duration_s: float, controller_backend: str) -> None:
    """The study's manoeuvre for ``duration_s`` (s) through run_closed_loop, on ``controller_backend``."""
    from rw_controller_node.compiled_controller import roll_controller
    from rw_controller_node.controller import ControllerConfig
    from rw_rider_node.scenarios import load_scenario
    from rw_sim_node.motorcycle import MotorcyclePlant
    from rw_studies.closed_loop import run_closed_loop
    from rw_studies.settings import StudySettings

    s = StudySettings.load(study)
    plant = MotorcyclePlant.from_config(s.plant_config, s.vehicle_config or None)
    controller = roll_controller(ControllerConfig.from_config(s.controller_config), controller_backend)
    run_closed_loop(plant, controller, load_scenario(s.scenario), duration_s, s.physics_dt_s, s.control_dt_s)


def instructions(study: str, duration_s: float, controller_backend: str, log_dir: pathlib.Path) -> int:
    """Instructions callgrind counts in a child running the manoeuvre for ``duration_s`` (s)."""
    log = log_dir / f"{controller_backend}_{duration_s:g}.%p.log"
    cmd = ["valgrind", "--tool=callgrind", "--trace-children=yes", f"--log-file={log}",
           "--callgrind-out-file=/dev/null", sys.executable, "-m", "rw_studies.loop_instructions", "run",
           "--study", study, "--duration-s", repr(duration_s), "--controller", controller_backend]
    env = dict(os.environ, PYTHONHASHSEED=HASH_SEED)
    subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    counts = [int(m.group(1)) for path in log_dir.glob(f"{controller_backend}_{duration_s:g}.*.log")
              if (m := COLLECTED.search(path.read_text()))]
    if len(counts) != 1:
        raise RuntimeError(f"callgrind logs of the {duration_s:g} s run: {len(counts)} totals, expected 1")
    return counts[0]


def per_period(study: str, short_s: float, long_s: float, backends: tuple[str, ...]) -> dict[str, dict]:
    """{backend: instructions per control period and the counts they come from}; runs in pairs."""
    from rw_studies.settings import StudySettings

    periods = round((long_s - short_s) / StudySettings.load(study).control_dt_s)
    with tempfile.TemporaryDirectory(prefix="rw_loop_instructions_") as tmp, ThreadPoolExecutor(2) as pool:
        jobs = {(b, d): pool.submit(instructions, study, d, b, pathlib.Path(tmp))
                for b in backends for d in (short_s, long_s)}
        counts = {key: job.result() for key, job in jobs.items()}
    return {b: {"per_period": (counts[b, long_s] - counts[b, short_s]) / periods, "periods": periods,
                "short_run": counts[b, short_s], "long_run": counts[b, long_s]} for b in backends}


def main(argv: list[str] | None = None) -> int:
    """``run``: the child process that callgrind counts."""
    from rw_controller_node.compiled_controller import BACKENDS

    parser = argparse.ArgumentParser(prog="python -m rw_studies.loop_instructions",
                                     description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="what", required=True)
    run = sub.add_parser("run", help="run the study's manoeuvre once (the counted child)")
    run.add_argument("--study", default="manoeuvre", help="study of rw_studies/config/studies.yaml")
    run.add_argument("--duration-s", type=float, required=True, help="simulated time, s")
    run.add_argument("--controller", choices=BACKENDS, default=BACKENDS[0], help="controller backend")
    args = parser.parse_args(argv)
    if not args.duration_s > 0.0:
        parser.error(f"--duration-s {args.duration_s}: must be > 0 s")
    run_once(args.study, args.duration_s, args.controller)
    return 0


if __name__ == "__main__":
    sys.exit(main())
