"""``rw_bag animate``: the bike of a bag seen from behind and from above over time, as MP4 or GIF.

The shapes are the URDF's (rw_description.vehicle_tree: tyres, frame, fork, swing arm, rotor
and the bars that show the wheels' spin), placed by the same joint transforms as /tf
(rw_description.robot_tree) at the pose and joint positions of /vehicle/ground_truth (a
hardware bag: /vehicle/state, as rw_bag add-visuals reads it). Left, from behind: the bike
in its heading frame (lean and steer); right, from above: the bike and its path on the road
(odom, REP-103: y left); below, roll and the reaction-wheel torque over the run with the
frame's time marked; the title line gives time, roll, steer, wheel speed and torque.
Frames follow plant time at ``speed`` plant seconds per video second, ``fps`` frames a second
(package://rw_bag/config/visuals.yaml). MP4 through matplotlib's ffmpeg writer where ffmpeg
is on PATH, else GIF through its Pillow writer; progress on stderr.
"""

from __future__ import annotations

import math
import pathlib
from dataclasses import dataclass

import numpy as np
from matplotlib import animation
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from rw_bag.reader import BagError, open_bag
from rw_bag.settings import AnimationSettings
from rw_bag.viewer_topics import DeadReckoning, truth_sample
from rw_contract.signals import euler_zyx
from rw_contract.topics import GROUND_TRUTH, STATE, STATUS
from rw_description.robot_tree import RobotTree, TreeKinematics, Visual, rotation_matrix
from rw_description.urdf import DEFAULT_FILES
from rw_description.vehicle_tree import plant_tree

CIRCLE_POINTS = 24
NS_PER_S = 1e9
COLOURS = {"frame": "#404550", "fork": "#8a9099", "tyre": "#111111", "rotor": "#cc2020", "marker": "#e0a000"}


@dataclass
class Run:
    """The sampled run: times (s from the first sample), poses, joints, roll (rad), torque (N m)."""

    t_s: np.ndarray
    position_m: np.ndarray            # (n, 3) base_link in odom
    orientation_xyzw: np.ndarray      # (n, 4)
    joints: list[dict[str, float]]    # joint positions by name
    rates: list[dict[str, float]]     # joint rates by name
    roll_rad: np.ndarray
    torque_t_s: np.ndarray            # /controller/status stamps, s from the first sample
    torque_n_m: np.ndarray
    plant: str


def read_run(path: str | pathlib.Path) -> Run:
    """The samples of a bag (ground truth, else the state) and its controller torques."""
    bag = open_bag(path)
    has_truth = GROUND_TRUTH.name in bag.info.topics and bag.info.topics[GROUND_TRUTH.name].count > 0
    topic = GROUND_TRUTH.name if has_truth else STATE.name
    if topic not in bag.info.topics:
        raise BagError(f"{path}: has neither {GROUND_TRUTH.name} nor {STATE.name} to animate")
    reckoning, samples, plant = DeadReckoning(), [], "motorcycle"
    for message in bag.messages([topic]):
        decoded = bag.decode(message)
        if has_truth:
            plant = decoded.plant
        samples.append(truth_sample(decoded) if has_truth else reckoning.sample(decoded))
    if len(samples) < 2:
        raise BagError(f"{path}: {topic} has {len(samples)} message(s); an animation needs two")
    samples.sort(key=lambda s: s.stamp_ns)
    t0 = samples[0].stamp_ns
    has_status = STATUS.name in bag.info.topics
    torques = [(m, bag.decode(m)) for m in bag.messages([STATUS.name])] if has_status else []
    stamps = [s.header.stamp.sec * NS_PER_S + s.header.stamp.nanosec for _, s in torques]
    return Run(t_s=np.array([(s.stamp_ns - t0) / NS_PER_S for s in samples]),
               position_m=np.array([s.position_m for s in samples]),
               orientation_xyzw=np.array([s.orientation_xyzw for s in samples]),
               joints=[{n: v[0] for n, v in s.joints.items()} for s in samples],
               rates=[{n: v[1] for n, v in s.joints.items()} for s in samples],
               roll_rad=np.array([euler_zyx(s.orientation_xyzw)[0] for s in samples]),
               torque_t_s=(np.array(stamps) - t0) / NS_PER_S,
               torque_n_m=np.array([s.reaction_wheel_torque_n_m for _, s in torques]), plant=plant)


def _box_edges(size) -> np.ndarray:
    """The 12 edges of a box centred at the origin, (12, 2, 3)."""
    half = np.asarray(size) / 2.0
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half
    pairs = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]
    return np.array([[corners[a], corners[b]] for a, b in pairs])


def _cylinder_edges(radius: float, length: float) -> np.ndarray:
    """Both rims and four lines between them of a cylinder about z, (2 N + 4, 2, 3)."""
    angles = np.linspace(0.0, 2.0 * math.pi, CIRCLE_POINTS + 1)
    rims = []
    for z in (-length / 2.0, length / 2.0):
        ring = np.stack([radius * np.cos(angles), radius * np.sin(angles), np.full_like(angles, z)], axis=1)
        rims += [[ring[i], ring[i + 1]] for i in range(CIRCLE_POINTS)]
    quarters = np.arange(4) * math.pi / 2.0
    sides = [[[radius * math.cos(a), radius * math.sin(a), -length / 2.0],
              [radius * math.cos(a), radius * math.sin(a), length / 2.0]] for a in quarters]
    return np.array(rims + sides)


def _rpy_matrix(rpy) -> np.ndarray:
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def shape_segments(visual: Visual) -> np.ndarray:
    """A visual's outline as segments in its link frame, (k, 2, 3)."""
    edges = _box_edges(visual.size) if visual.shape == "box" else _cylinder_edges(*visual.size)
    return edges @ _rpy_matrix(visual.rpy).T + np.asarray(visual.xyz)


class BikeDrawing:
    """The tree's outlines placed at a pose: segments and colours, link by link."""

    def __init__(self, tree: RobotTree) -> None:
        """Outline every visual once."""
        self.kinematics = TreeKinematics(tree)
        self.parts = [(link.name, shape_segments(v), COLOURS.get(v.material, "#000000"))
                      for link in tree.links for v in link.visuals]
        self.colours = [c for _, segs, c in self.parts for _ in range(len(segs))]

    def segments(self, position, orientation, joints) -> np.ndarray:
        """Every segment in odom for the base pose and joint positions, (m, 2, 3)."""
        poses = self.kinematics.link_poses((tuple(position), tuple(orientation)), joints)
        out = []
        for link, segs, _ in self.parts:
            t, q = poses[link]
            out.append(segs @ np.array(rotation_matrix(q)).T + np.asarray(t))
        return np.concatenate(out)


def writer_for(path: pathlib.Path, fps: int) -> animation.AbstractMovieWriter:
    """The writer of ``path``: matplotlib's ffmpeg writer for .mp4, its Pillow writer for .gif."""
    if path.suffix == ".mp4":
        return animation.FFMpegWriter(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"])
    return animation.PillowWriter(fps=fps)


def default_output(bag: str | pathlib.Path) -> pathlib.Path:
    """``<bag>.mp4`` where ffmpeg is available, else ``<bag>.gif``, beside the bag."""
    suffix = ".mp4" if animation.writers.is_available("ffmpeg") else ".gif"
    path = pathlib.Path(bag)
    return path.parent / ((path.name if path.is_dir() else path.stem) + suffix)


class Animator:
    """The figure of one run and the update that draws frame ``k``."""

    def __init__(self, run: Run, tree: RobotTree, settings: AnimationSettings) -> None:
        """Lay out the three panels."""
        self.run, self.settings = run, settings
        self.bike = BikeDrawing(tree)
        self.figure = Figure(figsize=settings.figure_in)
        FigureCanvasAgg(self.figure)
        grid = self.figure.add_gridspec(2, 2, height_ratios=(3, 1), left=0.07, right=0.98, top=0.9,
                                        bottom=0.09, hspace=0.35, wspace=0.18)
        self.behind, self.above = self.figure.add_subplot(grid[0, 0]), self.figure.add_subplot(grid[0, 1])
        self.strip = self.figure.add_subplot(grid[1, :])
        w = settings.behind_half_width_m
        self.behind.set(xlim=(-w, w), ylim=(-0.05, 2 * w - 0.05), aspect="equal", title="from behind",
                        xlabel="right of the heading, m", ylabel="height, m")
        self.behind.axhline(0.0, color="#888888", lw=1)
        self.above.set(aspect="equal", title="from above (odom)", xlabel="x, m", ylabel="y (left), m")
        self.above.plot(run.position_m[:, 0], run.position_m[:, 1], color="#bbbbbb", lw=1)
        self.trail, = self.above.plot([], [], color="#3060c0", lw=1.5)
        self.behind_lines = LineCollection([], colors=self.bike.colours, linewidths=1.5)
        self.above_lines = LineCollection([], colors=self.bike.colours, linewidths=1.2)
        self.behind.add_collection(self.behind_lines)
        self.above.add_collection(self.above_lines)
        self.strip.plot(run.t_s, np.degrees(run.roll_rad), color="#3060c0", lw=1, label="roll, deg")
        if run.torque_n_m.size:
            self.strip.plot(run.torque_t_s, run.torque_n_m, color="#cc2020", lw=1, label="wheel torque, N m")
        self.strip.set(xlim=(0.0, run.t_s[-1]), xlabel="time, s")
        self.strip.legend(loc="upper left", fontsize="small")
        self.cursor = self.strip.axvline(0.0, color="#000000", lw=1)
        self.title = self.figure.suptitle("", family="monospace", fontsize="medium")

    def frame_times(self) -> np.ndarray:
        """Plant times of the frames, s."""
        step = self.settings.speed / self.settings.fps
        return np.arange(0.0, self.run.t_s[-1] + 1e-9, step)

    def draw(self, t_s: float) -> None:
        """Put the bike at the sample nearest before ``t_s``."""
        run = self.run
        k = max(0, int(np.searchsorted(run.t_s, t_s, side="right")) - 1)
        segments = self.bike.segments(run.position_m[k], run.orientation_xyzw[k], run.joints[k])
        yaw = euler_zyx(run.orientation_xyzw[k])[2]
        c, s = math.cos(yaw), math.sin(yaw)
        rel = segments - run.position_m[k]
        lateral = -(-s * rel[..., 0] + c * rel[..., 1])          # from behind: the bike's right to the right
        self.behind_lines.set_segments(np.stack([lateral, segments[..., 2]], axis=-1))
        self.above_lines.set_segments(segments[..., :2])
        x, y = run.position_m[k, :2]
        w = self.settings.above_half_width_m
        self.above.set(xlim=(x - w, x + w), ylim=(y - w, y + w))
        self.trail.set_data(run.position_m[:k + 1, 0], run.position_m[:k + 1, 1])
        self.cursor.set_xdata([run.t_s[k]])
        joints, rates = run.joints[k], run.rates[k]
        torque = np.interp(run.t_s[k], run.torque_t_s, run.torque_n_m) if run.torque_n_m.size else math.nan
        self.title.set_text(f"t {run.t_s[k]:6.2f} s   roll {math.degrees(run.roll_rad[k]):6.2f} deg   "
                            f"steer {math.degrees(joints.get('steer', math.nan)):6.2f} deg   "
                            f"wheel {rates.get('reaction_wheel', math.nan):8.1f} rad/s   "
                            f"torque {torque:7.1f} N m")


def animate(bag: str | pathlib.Path, out: str | pathlib.Path | None, settings: AnimationSettings,
            description: str | None = None, progress=None) -> pathlib.Path:
    """Write the animation of ``bag`` to ``out`` (.mp4 or .gif; default :func:`default_output`)."""
    run = read_run(bag)
    path = pathlib.Path(out) if out is not None else default_output(bag)
    if path.suffix not in (".mp4", ".gif"):
        raise BagError(f"{path}: the animation is written as .mp4 or .gif")
    if path.suffix == ".mp4" and not animation.writers.is_available("ffmpeg"):
        raise BagError(f"{path}: .mp4 needs ffmpeg on PATH; write a .gif instead")
    animator = Animator(run, plant_tree(run.plant, description or DEFAULT_FILES[run.plant]), settings)
    times = animator.frame_times()
    if len(times) > settings.max_frames:
        raise BagError(f"{bag}: {len(times)} frames exceed animation.max_frames = {settings.max_frames}; "
                       f"raise --speed (now {settings.speed:g})")
    path.parent.mkdir(parents=True, exist_ok=True)
    writer = writer_for(path, settings.fps)
    with writer.saving(animator.figure, str(path), settings.dpi):
        for i, t_s in enumerate(times):
            animator.draw(float(t_s))
            writer.grab_frame()
            if progress is not None:
                progress((i + 1) / len(times))
    return path


def still(bag: str | pathlib.Path, out: str | pathlib.Path, t_s: float, settings: AnimationSettings,
          description: str | None = None) -> pathlib.Path:
    """One frame of the animation at plant time ``t_s`` as a PNG (LookupError beyond the run's end)."""
    run = read_run(bag)
    if t_s > run.t_s[-1]:
        raise LookupError(f"--still {t_s:g} s is beyond the run's {run.t_s[-1]:.3f} s")
    animator = Animator(run, plant_tree(run.plant, description or DEFAULT_FILES[run.plant]), settings)
    animator.draw(t_s)
    animator.figure.savefig(out, dpi=settings.dpi)
    return pathlib.Path(out)
