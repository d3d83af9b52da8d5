"""``make demo``: the paper's manoeuvre (§3.3) on the full node graph, recorded and analysed.

Starts simulator (motorcycle), controller (moving_ref_throw), rider (paper_ramp_steer:
20 m/s, steer ramp to 0.8 deg in 4 s, left turn) and recorder as separate processes in
lock-step (rw_studies.graph), leaves the bag in bags/<name>/, then prints a summary and
writes the paper's Figs. 4-9 through the bag analysis (rw_bag analyze) into
results/demo/<name>/, makes the bag viewable (rw_bag add-visuals adds /tf and /tf_static in
place where the simulator could not import tf2_msgs) and leaves the animation of the run
(rw_bag animate: MP4 with ffmpeg, else GIF) next to the plots. Runs inside scripts/isolated.sh
(``make demo`` does this).
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time

from rw_common.config import writable_dir
from rw_studies import graph


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m rw_studies.demo", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    graph.add_run_arguments(parser, "motorcycle", "moving_ref_throw", "paper_ramp_steer")
    parser.add_argument("--name", default="", help="bag name (default demo_<mode>_<date-time>)")
    parser.add_argument("--out", default="results/demo",
                        help="parent directory of the analysis (default: results/demo)")
    parser.add_argument("--timeout", type=float, default=900.0,
                        help="wall-time limit of the run, s (default 900)")
    return parser


def summary(stats: dict, metrics: dict, bag: pathlib.Path, out: pathlib.Path) -> str:
    """The text printed at the end: the run's timing and the manoeuvre metrics."""
    lines = [f"bag:      {bag}",
             f"analysis: {out} (report.md, fig4..fig9 PNG, metrics.json)",
             f"run:      {stats['sim_time_s']:.2f} s simulated in {stats['wall_time_s']:.2f} s wall "
             f"({stats['realtime_factor']:.2f}x real time), {stats['states_published']} states, "
             f"{stats['lockstep_timeouts']} lock-step timeouts",
             "metrics:"]
    lines += [f"  {key:28s} {value:.6g}" if isinstance(value, float) else f"  {key:28s} {value}"
              for key, value in metrics.items()]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run the demo; 0 when the graph ran cleanly and the bag was analysed."""
    args = _parser().parse_args(argv)
    try:
        graph.require_isolation()
        writable_dir(args.out, "--out")
    except (graph.NotIsolated, graph.ConfigError) as exc:
        print(f"demo: refused: {exc}", file=sys.stderr)
        return 2
    name = args.name or f"demo_{args.mode}_{time.strftime('%Y%m%d-%H%M%S')}"
    stats_path = pathlib.Path("build") / "graph_logs" / name / "sim_stats.json"
    opt = graph.GraphOptions(plant=args.plant, vehicle=args.vehicle, mode=args.mode, scenario=args.scenario,
                             clock_mode=args.clock_mode, bag_name=name, stats_path=str(stats_path),
                             message_key_file=args.message_key_file)
    print(f"demo: {args.plant or 'sim'} / {args.vehicle} / {args.mode} / {args.scenario}, bag bags/{name}",
          flush=True)
    try:
        result = graph.run(opt, stats_path.parent, args.timeout,
                           progress=lambda line: print(f"  plant: {line}", flush=True))
    except graph.ConfigError as exc:
        print(f"demo: refused: {exc}", file=sys.stderr)
        return 2
    except (graph.NodeDied, TimeoutError) as exc:
        print(f"demo: the graph failed: {exc}", file=sys.stderr)
        return 1
    print(graph.report(result), flush=True)
    if not result.ok:
        print("demo: a node did not exit cleanly; see the logs above", file=sys.stderr)
        return 1
    from rw_bag.analysis import analyze

    bag = pathlib.Path(opt.bag_dir) / name
    out = pathlib.Path(args.out) / name
    analysed = analyze([bag], out)
    print(summary(json.loads(stats_path.read_text()), analysed[0].metrics, bag, out))
    print(f"animation: {viewable(bag, out)}")
    return 0


def viewable(bag: pathlib.Path, out: pathlib.Path) -> pathlib.Path:
    """Add the viewer topics the bag lacks (in place), then write the run's animation into ``out``."""
    from matplotlib import animation

    from rw_bag.animation import animate
    from rw_bag.progress import Progress
    from rw_bag.reader import open_bag
    from rw_bag.settings import load_settings
    from rw_bag.viewer_topics import VIEWER_TOPICS, add_in_place

    settings = load_settings()
    if not set(VIEWER_TOPICS) <= set(open_bag(bag).info.topics):
        bar = Progress("add-visuals")
        added = add_in_place(bag, settings.viewer_rate_hz, progress=bar)
        bar.done(", ".join(f"{topic} {count}" for topic, count in added.items()))
    suffix = ".mp4" if animation.writers.is_available("ffmpeg") else ".gif"
    bar = Progress("animation")
    path = animate(bag, out / f"animation{suffix}", settings.animation, progress=bar)
    bar.done(str(path))
    return path


if __name__ == "__main__":
    sys.exit(main())
