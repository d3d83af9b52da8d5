"""One closed-loop HIL run: the emulated device in a namespace of its own, and the graph with plant hil.

:func:`run_hil` must be called inside scripts/isolated.sh. It starts hil_netns.sh (the device
armed by the first command, ``start_on_first_command``, running ``duration_s`` of plant time);
inside it, this module's ``graph`` entry runs the graph of rw_studies/config/graph.yaml with
``plant: hil`` (rw_studies.graph): the bridge (with the injected command-path delay, jitter and
drop), the controller node with its own parameter file (realtime, as the description derives it
for hardware: its timer answers the frozen device's states and so arms it) and the rider node
when a scenario is named (on the bridge's state stamps), until the device has written its final
report. Returns the device's and the bridge's counters. No ROS node here: processes only.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from rw_common.config import resolve_path
from rw_studies.bringup import KEY_NEW, GraphOptions
from rw_studies.graph import run

HIL_NETNS = "package://rw_studies/scripts/hil_netns.sh"   # the device in a namespace of its own
STOP_TIMEOUT_S = 10.0


@dataclass(frozen=True)
class HilRun:
    """Set-up of one run: plant, its config, duration (s of plant time), controller, impairment."""

    plant: str = "pendulum"
    plant_config: str = "package://rw_sim_node/config/pendulum.yaml"
    duration_s: float = 5.0
    controller_config: str = "package://rw_controller_node/config/controller.yaml"   # the controller node's
    controller_mode: str = "zero_ref"
    actuator_profile: str = "paper"
    scenario: str = "pendulum_hold"    # rider scenario (rw_rider_node/config/scenarios.yaml); "": no rider
    delay_s: float = 0.0
    jitter_s: float = 0.0
    drop_fraction: float = 0.0
    seed: int = 1
    timeout_s: float = 120.0           # wall-time bound of the whole run
    device_overrides: tuple[str, ...] = ()   # more key=value overrides of package://rw_sim_node/config/device_emulator.yaml


def run_hil(cfg: HilRun, out_dir: pathlib.Path, kill_device_after_s: float | None = None) -> dict:
    """Run ``cfg``; logs and reports in ``out_dir``. Returns {"device": ..., "bridge": ..., "rc": ...}.

    ``kill_device_after_s``: SIGKILL the device this long (wall) after the bridge forwarded
    the controller's first command to it, for the fault-injection test; the run then ends
    once the bridge has held a controller command at zero (its log says so), or at the
    graph's own bounds. Waiting for these events, not for fixed times, keeps the test's
    outcome independent of how busy the host is.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    device_report, bridge_report = out_dir / "device_report.json", out_dir / "bridge_report.json"
    for f in (device_report, bridge_report):
        f.unlink(missing_ok=True)
    env = dict(os.environ, HIL_DEVICE_REPORT=str(device_report),
               HIL_DEVICE_PIDFILE=str(out_dir / "device.pid"))
    cmd = [str(resolve_path(HIL_NETNS)), f"plant={cfg.plant}", f"plant_config={cfg.plant_config}",
           f"duration_s={cfg.duration_s}", "start_on_first_command=true", "report_period_s=0",
           *cfg.device_overrides, "--", sys.executable, "-m", "rw_studies.hil_run", "graph",
           "--out", str(out_dir), "--device-report", str(device_report),
           "--timeout", str(cfg.timeout_s), "--vehicle", cfg.plant,
           "--controller-config", cfg.controller_config,
           "--mode", cfg.controller_mode,
           "--profile", cfg.actuator_profile, "--scenario", cfg.scenario,
           "--delay", str(cfg.delay_s), "--jitter", str(cfg.jitter_s),
           "--drop", str(cfg.drop_fraction), "--seed", str(cfg.seed)]
    if kill_device_after_s is not None:
        cmd += ["--kill-device-after", str(kill_device_after_s)]
    with open(out_dir / "hil_netns.log", "w") as log:
        proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT)
        try:
            rc = proc.wait(timeout=cfg.timeout_s + 3 * STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:      # SIGTERM first, so its trap removes the namespace
            proc.terminate()
            try:
                rc = proc.wait(timeout=3 * STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                proc.kill()
                rc = proc.wait()
    return {"rc": rc, "device": _last_json(device_report), "bridge": _last_json(bridge_report)}


def _last_json(path: pathlib.Path) -> dict | None:
    lines = path.read_text().strip().splitlines() if path.exists() else []
    for line in reversed(lines):
        try:
            return json.loads(line)
        except json.JSONDecodeError:
            continue
    return None


def _device_pid(out: pathlib.Path) -> int | None:
    """PID of this run's device (written by hil_netns.sh), for the kill test; None if not yet."""
    path = out / "device.pid"
    return int(path.read_text()) if path.exists() and path.read_text().strip() else None


def graph(args: argparse.Namespace) -> int:
    """The command hil_netns.sh runs: the graph with plant hil until the device reports."""
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))   # so run_graph stops the nodes
    out = pathlib.Path(args.out)
    extra = {"bridge_node": {"report_path": str(out / "bridge_report.json"),
                             "bridge_host": os.environ["HIL_BRIDGE_HOST"],      # set by hil_netns.sh
                             "device_host": os.environ["HIL_DEVICE_HOST"],
                             "link_key_file": os.environ["HIL_LINK_KEY_FILE"],     # made by hil_netns.sh
                             "inject_delay_s": str(args.delay), "inject_jitter_s": str(args.jitter),
                             "inject_drop_fraction": str(args.drop), "inject_seed": str(args.seed)},
             "controller_node": {"controller_config": args.controller_config,
                                 "actuator_profile": args.profile}}
    opt = GraphOptions(plant="hil", vehicle=args.vehicle, mode=args.mode, scenario=args.scenario,
                       scheduling="fifo", message_key_file=KEY_NEW, extra=extra)
    report = pathlib.Path(args.device_report)
    kill = _DeviceKiller(out, args.kill_device_after, args.after_kill)

    def finished() -> bool:
        return (report.exists() and report.stat().st_size > 0 and _last_json(report) is not None) or kill()

    result = run(opt, out, args.timeout, finished=finished)
    return 0 if result.ok else 1


class _DeviceKiller:
    """Fault injection: SIGKILL the device ``after_s`` (wall) after the bridge closed the loop.

    The run then ends once the bridge held a command at zero, or ``grace_s`` after the kill.
    """

    def __init__(self, out: pathlib.Path, after_s: float | None, grace_s: float) -> None:
        self.out, self.after_s, self.grace_s = out, after_s, grace_s
        self.killed_at: float | None = None

    def __call__(self) -> bool:
        """Kill when due; True once the bridge held a command at zero, or the grace time passed."""
        from rw_hw_bridge.bridge_node import FORWARDED_LOG, HELD_LOG   # the lines this waits for

        if self.after_s is None:
            return False
        if self.killed_at is None:
            pid = _device_pid(self.out)
            if pid is not None and _bridge_logged(self.out, FORWARDED_LOG):
                time.sleep(self.after_s)
                os.kill(pid, signal.SIGKILL)
                self.killed_at = time.monotonic()
                (self.out / "device_killed_at").write_text(str(self.killed_at))
            return False
        return _bridge_logged(self.out, HELD_LOG) or time.monotonic() > self.killed_at + self.grace_s


def _bridge_logged(out: pathlib.Path, line: str) -> bool:
    """True once the bridge's log holds ``line`` (FORWARDED_LOG: the loop through the device is closed)."""
    log = out / "bridge_node.log"
    return log.exists() and line in log.read_text()


def main(argv: list[str] | None = None) -> int:
    """``python -m rw_studies.hil_run graph ...`` (run by hil_netns.sh)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="what", required=True)
    g = sub.add_parser("graph", help="the graph with plant hil until the device reports")
    g.add_argument("--out", required=True)
    g.add_argument("--device-report", required=True)
    g.add_argument("--timeout", type=float, required=True)
    g.add_argument("--vehicle", required=True)
    g.add_argument("--controller-config", required=True)
    g.add_argument("--mode", required=True)
    g.add_argument("--profile", required=True)
    g.add_argument("--scenario", default="")
    g.add_argument("--delay", type=float, required=True)
    g.add_argument("--jitter", type=float, required=True)
    g.add_argument("--drop", type=float, required=True)
    g.add_argument("--seed", type=int, required=True)
    g.add_argument("--kill-device-after", type=float, default=None)
    g.add_argument("--after-kill", type=float, default=20.0,
                   help="after the kill, wait until the bridge holds a command at zero, at most S s")
    return graph(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
