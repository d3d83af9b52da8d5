"""``rw_bag``: look at, replay, analyse and compare rosbag2 MCAP bags of the stack.

``info``, ``analyze``, ``compare`` and ``synth`` need no ROS (mcap + mcap_ros2 only);
``play`` imports rclpy and must run inside scripts/isolated.sh here. Recording is the
``recorder`` node (``install/rw_bag/lib/rw_bag/recorder``, package://rw_bag/config/recorder.yaml).
"""

from __future__ import annotations

import argparse
import math
import sys

EPILOG = """\
A BAG is a bag directory (metadata.yaml + *_N.mcap, as ros2 bag record writes it) or a
bare .mcap file; bags written by rosbag2, by rosbags and by our recorder all work.

examples:
  rw_bag info bags/run1                      topics, types, counts, duration, time range
  rw_bag analyze bags/run1 bags/run2 --out results/runs
                                             metrics.json per bag, Figs. 4-9 overlaid, report.md
  rw_bag compare bags/zero_ref bags/moving_ref --out results/cmp
                                             metrics side by side with B - A, difference plots
  scripts/isolated.sh rw_bag play bags/run1 --rate 2 --topics /rider/command
                                             drive a live controller with a recorded rider
  rw_bag synth /tmp/synthetic_60s --duration 60
                                             a made-up 60 s bag of the real message types
  rw_bag add-visuals bags/old_run            bags/old_run_visual: the bag with /tf, /tf_static,
                                             /joint_states and /robot_description (Foxglove, RViz)
  rw_bag animate bags/run1                   bags/run1.mp4 (.gif without ffmpeg): the bike from
                                             behind and from above

record with:  ros2 run rw_bag recorder --ros-args -p bag_name:=run1          (stop: Ctrl-C)

Every bag is checked first (each chunk's CRC and the data section's: a corrupt bag is reported,
not read; --no-crc skips the check). A bad argument or an unreadable or corrupt bag: one line
naming it on stderr and exit 2.
"""


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="rw_bag", description="Look at, replay, analyse and compare rosbag2 (Jazzy, MCAP) bags "
        "of the reaction-wheel stack.", epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("info", help="topics, types, counts, duration and time range (like ros2 bag info)")
    p.add_argument("bag", metavar="BAG")
    _no_crc(p)

    p = sub.add_parser("play", help="republish with the original timing (rclpy; use scripts/isolated.sh)",
                       description="Republish the stored CDR bytes in log-time order with the original "
                       "spacing. The bag's /clock is replayed as recorded; --clock HZ publishes /clock "
                       "from the bag time instead (like ros2 bag play --clock).")
    p.add_argument("bag", metavar="BAG")
    p.add_argument("--rate", type=_positive, default=1.0,
                   help="playback speed factor > 0 (default 1.0; 2 = twice as fast)")
    p.add_argument("--topics", nargs="+", metavar="TOPIC", help="only these topics (default: all)")
    p.add_argument("--loop", action="store_true", help="play again from the start until Ctrl-C")
    p.add_argument("--start-offset", type=_not_negative, default=0.0, metavar="S",
                   help="skip the first S seconds of the bag (default 0)")
    p.add_argument("--clock", type=_not_negative, default=0.0, metavar="HZ",
                   help="publish /clock from the bag time at HZ (default 0: replay the recorded /clock)")
    p.add_argument("--delay", type=_not_negative, default=0.0, metavar="S",
                   help="wait S seconds before playing (default 0)")
    p.add_argument("--wait-for-subscribers", type=_not_negative, default=0.0, metavar="S",
                   help="wait up to S seconds until every topic has a subscriber (default 0)")
    p.add_argument("--qos-depth", type=_integer(1, 1_000_000), default=1000,
                   help="keep-last depth of the publishers, 1 or more (default 1000)")
    _no_crc(p)
    p.add_argument("--realtime-priority", type=_integer(0, 99), default=0, metavar="N",
                   help="SCHED_FIFO priority 1-99 for the publishing thread (needs root or CAP_SYS_NICE); "
                   "keeps the timing within a millisecond on a busy machine (default 0: off)")

    p = sub.add_parser("analyze", help="metrics.json per bag, Figs. 4-9 overlaid, Markdown report",
                       description="Extract the run channels (sampled at /controller/status), compute "
                       "the manoeuvre metrics, plot the paper's Figs. 4-9 with every bag overlaid and "
                       "write OUT/report.md. No ROS needed.")
    p.add_argument("bags", nargs="+", metavar="BAG")
    _no_crc(p)
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--workers", type=int, default=None, help="decoding processes (default: CPU count)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")

    p = sub.add_parser("compare", help="metrics of A and B side by side with differences; difference plots")
    p.add_argument("a", metavar="A")
    p.add_argument("b", metavar="B")
    _no_crc(p)
    p.add_argument("--out", default=None, metavar="DIR", help="output directory (default: compare_<A>_<B>)")
    p.add_argument("--workers", type=int, default=None, help="decoding processes (default: CPU count)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")

    p = sub.add_parser("add-visuals",
                       help="copy a bag adding /tf, /tf_static, /joint_states, /robot_description",
                       description="Copy BAG with the viewer topics it lacks, made from its "
                       "/vehicle/ground_truth "
                       "(or, in a hardware bag, /vehicle/state: IMU attitude, joints, position dead-reckoned "
                       "from the forward speed), so that Foxglove, Lichtblick or RViz show the bike. Every "
                       "message of BAG is copied unchanged. No ROS and no tf2_msgs needed.")
    p.add_argument("bag", metavar="BAG")
    p.add_argument("--out", default=None, metavar="DIR", help="new bag directory (default: BAG_visual)")
    p.add_argument("--in-place", action="store_true", help="replace BAG (a bag directory) by the result")
    p.add_argument("--rate", type=float, default=None, metavar="HZ",
                   help="/tf and /joint_states per second of header time (default: package://rw_bag/config/"
                   "visuals.yaml, as the simulator's tf_rate_hz)")
    p.add_argument("--description", default=None, metavar="FILE",
                   help="vehicle file (or pendulum model file) of the bag's plant (default: the stack's own "
                   "for the plant named in the ground truth)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")

    p = sub.add_parser("animate", help="MP4 (GIF without ffmpeg) of the bike from behind and from above",
                       description="Animate BAG: the bike (the URDF's shapes at the ground-truth pose and "
                       "joints, or a hardware bag's state) seen from behind and from above, with roll and "
                       "the reaction-wheel torque over the run. Defaults: package://rw_bag/config/visuals.yaml.")
    p.add_argument("bag", metavar="BAG")
    p.add_argument("--out", default=None, metavar="FILE",
                   help="FILE.mp4 (needs ffmpeg) or FILE.gif (default: BAG.mp4 with ffmpeg, else BAG.gif)")
    p.add_argument("--fps", type=int, default=None, help="frames per second of video")
    p.add_argument("--speed", type=float, default=None, help="plant seconds per video second")
    p.add_argument("--still", type=_not_negative, default=None, metavar="T",
                   help="write only the frame at plant time T s as a PNG (--out FILE.png)")
    p.add_argument("--description", default=None, metavar="FILE",
                   help="vehicle (or pendulum model) file of the bag's plant (default: the stack's own)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")

    p = sub.add_parser("synth", help="write a synthetic bag of the real message types at the real rates")
    p.add_argument("out", metavar="DIR", help="new bag directory")
    p.add_argument("--duration", type=_positive, default=60.0, metavar="S", help="length > 0, s (default 60)")
    return parser


def _positive(text: str) -> float:
    """A finite number > 0 (argparse type)."""
    value = _finite(text)
    if value <= 0.0:
        raise argparse.ArgumentTypeError(f"{text}: must be > 0")
    return value


def _not_negative(text: str) -> float:
    """A finite number >= 0 (argparse type)."""
    value = _finite(text)
    if value < 0.0:
        raise argparse.ArgumentTypeError(f"{text}: must be >= 0")
    return value


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text}: not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text}: must be finite")
    return value


def _integer(lo: int, hi: int):
    """An argparse type: an integer in [lo, hi]."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text}: not an integer") from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"{text}: allowed {lo} to {hi}")
        return value
    return parse


def _no_crc(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--no-crc", action="store_true",
                        help="skip the integrity check (chunk and data-section CRCs): read a corrupt bag")


def _bags(args) -> list[str]:
    """The bags a command reads (none for synth)."""
    named = [getattr(args, key, None) for key in ("bag", "a", "b")]
    return [b for b in named if b] + list(getattr(args, "bags", None) or [])


def _info(args) -> int:
    from rw_bag.info import format_info
    from rw_bag.reader import open_bag

    print(format_info(open_bag(args.bag).info))
    return 0


def _play(args) -> int:
    from rw_bag.player import PlayOptions, play

    result = play(args.bag, PlayOptions(rate=args.rate, topics=args.topics, loop=args.loop,
                                        start_offset_s=args.start_offset, clock_hz=args.clock,
                                        delay_s=args.delay, wait_for_subscribers_s=args.wait_for_subscribers,
                                        qos_depth=args.qos_depth, realtime_priority=args.realtime_priority))
    total = sum(result.published.values())
    print(f"play: {total} messages in {result.loops} pass(es), worst lateness "
          f"{result.max_lateness_s * 1e3:.3f} ms" + (" (interrupted)" if result.interrupted else ""),
          file=sys.stderr)
    for topic, count in result.published.items():
        print(f"  {topic}: {count}", file=sys.stderr)
    return 0


def _analyze(args) -> int:
    from rw_bag.analysis import analyze

    bags = analyze(args.bags, args.out, show_progress=not args.quiet, workers=args.workers)
    for bag in bags:
        print(f"{bag.label}: {args.out}/{bag.label}/metrics.json")
    print(f"report: {args.out}/report.md")
    return 0


def _compare(args) -> int:
    import pathlib

    from rw_bag.analysis import compare

    out = args.out or f"compare_{pathlib.Path(args.a).name}_{pathlib.Path(args.b).name}"
    _, table = compare(args.a, args.b, out, show_progress=not args.quiet, workers=args.workers)
    print(table)
    print(f"\ndifference plots and compare.md in {out}")
    return 0


def _synth(args) -> int:
    from rw_bag.progress import Progress
    from rw_bag.synth import SynthSpec, synthesise

    bar = Progress("synth")
    counts = synthesise(args.out, SynthSpec(duration_s=args.duration), progress=bar)
    bar.done(f"{sum(counts.values())} messages in {args.out}")
    return 0


def _add_visuals(args) -> int:
    import pathlib

    from rw_bag.progress import Progress
    from rw_bag.settings import load_settings
    from rw_bag.viewer_topics import add_in_place, add_viewer_topics

    rate = args.rate if args.rate is not None else load_settings().viewer_rate_hz
    if not rate > 0.0:
        print(f"rw_bag add-visuals: --rate {rate:g} must be > 0", file=sys.stderr)
        return 2
    bar = Progress("add-visuals", enabled=not args.quiet)
    if args.in_place:
        added, out = add_in_place(args.bag, rate, args.description, bar), args.bag
    else:
        out = args.out or str(pathlib.Path(args.bag).with_suffix("")) + "_visual"
        added = add_viewer_topics(args.bag, out, rate, args.description, bar)
    bar.done(f"{out}: " + ", ".join(f"{topic} {count}" for topic, count in added.items()))
    return 0


def _animate(args) -> int:
    import dataclasses

    from rw_bag.animation import animate, still
    from rw_bag.progress import Progress
    from rw_bag.settings import load_settings

    settings = load_settings().animation
    for name in ("fps", "speed"):
        value = getattr(args, name)
        if value is not None and not value > 0:
            print(f"rw_bag animate: --{name} {value} must be > 0", file=sys.stderr)
            return 2
        if value is not None:
            settings = dataclasses.replace(settings, **{name: value})
    if args.still is not None:
        if not args.out or not args.out.endswith(".png"):
            print("rw_bag animate: --still needs --out FILE.png", file=sys.stderr)
            return 2
        print(f"still: {still(args.bag, args.out, args.still, settings, args.description)}")
        return 0
    bar = Progress("animate", enabled=not args.quiet)
    path = animate(args.bag, args.out, settings, args.description, bar)
    bar.done(str(path))
    print(f"animation: {path}")
    return 0


COMMANDS = {"info": _info, "play": _play, "analyze": _analyze, "compare": _compare, "synth": _synth,
            "add-visuals": _add_visuals, "animate": _animate}


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``rw_bag`` and ``python -m rw_bag``."""
    from rw_bag.reader import BagError, open_bag, verify

    from rw_common.config import ConfigError

    args = _parser().parse_args(argv)
    try:
        if not getattr(args, "no_crc", True):
            for bag in _bags(args):
                verify(open_bag(bag))
        return COMMANDS[args.command](args)
    except (ConfigError, BagError, FileExistsError, LookupError, OSError) as exc:
        print(f"rw_bag {args.command}: {' '.join(str(exc).split())}", file=sys.stderr)   # one line
        return 2


if __name__ == "__main__":
    sys.exit(main())
