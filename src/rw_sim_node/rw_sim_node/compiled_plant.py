"""The motorcycle plant's compiled backend at run time: parameter vector, library, calls.

rw_sim_node.plant_codegen generates C for the plant's force evaluation, its four fixed-step
integrators and its readout from the Pinocchio model's structure and the tyre models, and
gcc builds it into one shared library (``make setup``). Everything numeric (joint
placements, inertias, gravity, tyre coefficients, suspension, drag, contact options) enters
through the parameter vector packed here from a MotorcyclePlant, so one library serves every
vehicle, tyre and option of rw_sim_node/config/motorcycle_plant.yaml without a rebuild. At run time this
module needs numpy and ctypes only: no CasADi, no compiler.

The library is looked up at ``$RW_PLANT_LIBRARY``, else in rw_sim_node's share directory
(``share/rw_sim_node/compiled/``, found through the ament index). It carries the signature of
the sources it was generated from (the generator, the tyre and dynamics twins, this layout);
a library of other sources is refused as stale, so an edit never runs an old plant.
"""

from __future__ import annotations

import ctypes
import pathlib
from dataclasses import dataclass

import numpy as np

from rw_common.generated_code import (GeneratedFunction, library_path, load_signed_library,
                                     source_signature)

LIBRARY_NAME = "libmotorcycle_plant.so"
LIBRARY_ENV = "RW_PLANT_LIBRARY"
METHODS = ("semi_implicit_euler", "rk2", "rk3", "rk4")
SOURCES = ("plant_codegen.py", "symbolic_dynamics.py", "symbolic_tyre.py")
"""Generator modules whose text the library's signature covers (with this module's layouts)."""

N_JOINTS = 7                  # free flyer + six 1-DOF joints (motorcycle_model._TREE)
NX = 13 + 12 + 2              # state: q, v, z
NU = 3                        # torques: reaction wheel, steer, drive (N m)
TYRE_MF = (("kx", 10), ("ky", 18), ("kz", 23), ("kc", 7))
_JOINT_FIELDS = (("rotation", 9), ("translation", 3), ("mass", 1), ("lever", 3), ("inertia", 9))
_TYRE_FIELDS = (("radius", 1), ("crown", 1), ("stiffness", 1), ("damping", 1), ("c0", 1), ("c1", 1),
                ("c2", 1), ("is_linear", 1), ("similarity", 1), ("nominal_load", 1), ("inv_fz0", 1),
                *TYRE_MF, ("linear", 5))
_GLOBAL_FIELDS = (("gravity", 3), ("fork_law", 6), ("rear_law", 6), ("steer_damping", 1), ("drag_k", 1),
                  ("drag_point", 3), ("min_slip_speed", 1), ("min_long_slip_speed", 1), ("disc", 1),
                  ("relaxation", 1), ("tyres_enabled", 1), ("imu_position", 3))


def _layout() -> dict[str, tuple[int, int]]:
    fields = [(f"joint{j}.{name}", size) for j in range(1, N_JOINTS + 1) for name, size in _JOINT_FIELDS]
    fields += [(f"{wheel}.{name}", size) for wheel in ("front", "rear") for name, size in _TYRE_FIELDS]
    fields += list(_GLOBAL_FIELDS)
    out, start = {}, 0
    for name, size in fields:
        out[name] = (start, size)
        start += size
    return out


LAYOUT = _layout()
"""Parameter vector: name -> (offset, size)."""
NP = sum(size for _, size in LAYOUT.values())

# Readout vector (rw_readout): what MotorcyclePlant._current caches, then the loop block
# (rw_contract.readout.LOOP_FIELDS).
READOUT = {"a": (0, 12), "front": (12, 17), "rear": (29, 17), "imu_acc": (46, 3), "acom": (49, 3),
           "rw_momentum": (52, 3), "kinetic": (55, 1), "gravity": (56, 1), "rotation": (57, 9),
           "zdot": (66, 2), "loop": (68, 13)}
NR = 81
NC = 18 + 2
"""Carry (rw_loop_readout to rw_step_<method>_carried): external forces (front wheel, rear wheel,
base; local frames) and lag rates at a state; they do not depend on the torques."""
# Derivative (rw_derivative): a, zdot, external forces (front wheel, rear wheel, base; local), contacts.
DERIVATIVE = {"a": (0, 12), "zdot": (12, 2), "fext": (14, 18), "contacts": (32, 34)}
ND = 66


JOINT_KINDS = {"JointModelFreeFlyer": "free", "JointModelRX": "rx", "JointModelRY": "ry",
               "JointModelRZ": "rz", "JointModelPZ": "pz"}
"""Pinocchio joint types the generator writes out, by short name."""


@dataclass(frozen=True)
class Tree:
    """The structure of a pin.Model: joint kinds, parents and q/v indices (joints 1..njoints-1)."""

    kinds: tuple[str, ...]
    parents: tuple[int, ...]
    idx_q: tuple[int, ...]
    idx_v: tuple[int, ...]
    nq: int
    nv: int

    @staticmethod
    def of(model) -> Tree:
        """The structure of ``model``; refuses joint types this module does not write out."""
        kinds = []
        for joint in list(model.joints)[1:]:
            name = joint.shortname()
            if name not in JOINT_KINDS:
                raise ValueError(f"joint type {name} is not one of {sorted(JOINT_KINDS)}")
            kinds.append(JOINT_KINDS[name])
        joints = list(model.joints)[1:]
        return Tree(tuple(kinds), tuple(model.parents[1:]), tuple(j.idx_q for j in joints),
                    tuple(j.idx_v for j in joints), model.nq, model.nv)

    def signature(self) -> str:
        """A text naming the structure (the library is valid for this structure only)."""
        return ";".join(f"{k}<{p}" for k, p in zip(self.kinds, self.parents)) + f";nq={self.nq};nv={self.nv}"



VARIANTS = {"configured": "_configured", "symmetric": "_symmetric", "general": ""}
"""The library's sets of functions by name (-> suffix of their C names), in the order a plant
takes the first that fits its parameter vector. ``general``: every number an input.
``symmetric``: built with the rigid-body numbers that are zero in the build vehicle as
structural zeros (joint rotations about y, no lateral offsets or y products of inertia: a
vehicle symmetric about its x-z plane, as every file of config/vehicle); it costs about half
the general set. ``configured``: the symmetric set with the option flags of the build's
configuration (OPTION_FLAGS) fixed too, so the branches of the other options drop out."""
OPTION_FLAGS = ("disc", "relaxation", "tyres_enabled", "front.similarity", "rear.similarity",
                "front.is_linear", "rear.is_linear")
"""Contact geometry, lateral relaxation, tyres on, each wheel's tyre model and combined-slip method."""
RIGID_FIELDS = ("rotation", "translation", "lever", "inertia")
ZERO_TOLERANCE = 1e-12     # relative to the largest magnitude of the field (rounding of rotated tensors)


def negligible(params: np.ndarray) -> np.ndarray:
    """Mask of the parameter entries that are zero to rounding (|p| <= 1e-12 x the field's scale)."""
    out = np.zeros(NP, dtype=bool)
    for start, size in LAYOUT.values():
        values = np.abs(params[start:start + size])
        out[start:start + size] = values <= ZERO_TOLERANCE * max(1.0, float(values.max()))
    return out


def fixed_entries(params: np.ndarray, variant: str) -> tuple[np.ndarray, np.ndarray]:
    """(mask, values): the entries of the parameter vector that ``variant`` has as constants.

    ``params`` is the build configuration's vector: its negligible rigid-body entries (and
    gravity's) are zeros of the symmetric and configured sets; its OPTION_FLAGS are fixed in
    the configured set.
    """
    mask = np.zeros(NP, dtype=bool)
    if variant != "general":
        for name, (start, size) in LAYOUT.items():
            if name.split(".")[-1] in RIGID_FIELDS or name == "gravity":
                mask[start:start + size] = True
        mask &= negligible(params)
    if variant == "configured":
        for name in OPTION_FLAGS:
            mask[LAYOUT[name][0]] = True
    return mask, np.where(mask & ~negligible(params), params, 0.0)


def fits(params: np.ndarray, mask: np.ndarray, values: np.ndarray, spin_free: bool) -> bool:
    """True when ``params`` fits a variant: its constants, and axisymmetric rotors if it is spin-free.

    Constants: negligible where they are 0, equal elsewhere.
    """
    zero, other = mask & (values == 0.0), mask & (values != 0.0)
    return bool(np.all(negligible(params)[zero]) and np.array_equal(params[other], values[other])
                and (not spin_free or axisymmetric_rotors(params)))


ROTORS = ((4, 1), (6, 1), (7, 0))
"""The rotors: Pinocchio joints (front wheel, rear wheel, reaction wheel of motorcycle_model's
tree, all leaves) and their spin axes (0 x, 1 y) in the joint frames."""


def axisymmetric_rotors(params: np.ndarray) -> bool:
    """True when every rotor's inertia is symmetric about its spin axis, its CoM on it (ZERO_TOLERANCE).

    Such a rotor's dynamics, and the forces its parent feels, do not depend on its spin angle,
    so the symmetric and configured sets compute its kinematics at angle 0: 3 sin and 3 cos calls
    and 7 % of the operations fewer per force evaluation (docs/performance-log.md "Compiled loop").
    """
    for joint, axis in ROTORS:
        start, _ = LAYOUT[f"joint{joint}.inertia"]
        inertia = params[start:start + 9].reshape(3, 3)
        start, _ = LAYOUT[f"joint{joint}.lever"]
        lever = params[start:start + 3]
        a, b = (k for k in range(3) if k != axis)
        tol = ZERO_TOLERANCE * max(1.0, float(np.abs(inertia).max()))
        off = inertia - np.diag(np.diag(inertia))
        if np.abs(off).max() > tol or abs(inertia[a, a] - inertia[b, b]) > tol:
            return False
        if max(abs(lever[a]), abs(lever[b])) > ZERO_TOLERANCE * max(1.0, float(np.abs(lever).max())):
            return False
    return True


def signature(tree_signature: str) -> str:
    """Hash of the generating sources, the layouts and the model structure the library must carry."""
    here = pathlib.Path(__file__).resolve().parent
    return source_signature((tree_signature, LAYOUT, READOUT, DERIVATIVE, NX, NU, NR, ND, NC),
                            (here / name for name in SOURCES))


def default_library_path() -> pathlib.Path:
    """$RW_PLANT_LIBRARY, else share/rw_sim_node/compiled/libmotorcycle_plant.so of the ament index."""
    return library_path("rw_sim_node", LIBRARY_NAME, LIBRARY_ENV)


def load_library(model, path: pathlib.Path | None = None) -> ctypes.CDLL:
    """The compiled plant library for ``model``'s structure, loaded once per process.

    Refused (LibraryMissing) unless it carries the signature of these sources.
    """
    return load_signed_library(path or default_library_path(), "rw_plant_signature",
                               signature(Tree.of(model).signature()), "python -m rw_sim_node.plant_codegen")


@dataclass(frozen=True)
class PeriodCalls:
    """A control period of the plant for a loop in C (MotorcyclePlant.period_calls)."""

    calls: tuple[tuple[int, ...], tuple[int, ...]]   # bound rw_advance from state buffer 0, from 1
    torques: np.ndarray                              # the torques they hold (NU), N m
    loop: np.ndarray                                 # the readout's loop block (LOOP_FIELDS) they write
    current: int                                     # the state buffer in use
    flip: int                                        # 1 when a period swaps the buffers (odd step count)


class CompiledDynamics:
    """The generated step, readout and derivative of one plant's parameter vector.

    The state lives in two buffers used in turn (a step reads one and writes the other), so
    ``q``, ``v``, ``z`` are views that stay valid until the step after next.
    """

    def __init__(self, lib: ctypes.CDLL, params: np.ndarray, variant: str | None = None) -> None:
        """Bind the library's functions to fresh state buffers and the parameter vector ``params``.

        ``variant``: the function set (a key of VARIANTS); by default the first whose constants
        ``params`` has (fits). ValueError if ``params`` does not have the constants of the one given.
        """
        self.params = np.ascontiguousarray(params, dtype=float)
        self.states = (np.zeros(NX), np.zeros(NX))
        self.current = 0
        self.torques = np.zeros(NU)
        self.h = np.zeros(1)
        self.n = np.zeros(3)              # rw_advance's (steps, loop readout wanted, carry valid)
        self.readout = np.zeros(NR)
        self.carry = np.zeros(NC)
        self.fresh = False                # readout holds the current state's with the set torques
        self.loop_fresh = False           # its loop block does
        self.carried = False              # carry holds the current state's
        self.derivative_out = np.zeros(ND)
        usable = [name for name in VARIANTS if fits(self.params, *_constants(lib, name))]
        if variant is not None and variant not in usable:
            raise ValueError(f"variant {variant}: these parameters have the constants of {usable} only")
        self.variant = variant or usable[0]
        tail = VARIANTS[self.variant]
        start, size = READOUT["loop"]
        self.loop = self.readout[start:start + size]
        self._advances = {m: tuple(GeneratedFunction(lib, f"rw_advance_{m}{tail}",
                                                     (self.states[k], self.torques, self.h, self.params,
                                                      self.n, self.carry),
                                                     (self.states[1 - k], self.readout, self.carry))
                                   for k in (0, 1)) for m in METHODS}
        self._readouts = tuple(GeneratedFunction(lib, f"rw_readout{tail}",
                                                 (self.states[k], self.torques, self.params), (self.readout,))
                               for k in (0, 1))
        self._loop_readouts = tuple(GeneratedFunction(lib, f"rw_loop_readout{tail}",
                                                      (self.states[k], self.torques, self.params),
                                                      (self.loop, self.carry)) for k in (0, 1))
        self._probe_state = np.zeros(NX)
        self._derivative = GeneratedFunction(lib, f"rw_derivative{tail}",
                                             (self._probe_state, self.torques, self.params),
                                             (self.derivative_out,))
        self._views = tuple((s[0:13], s[13:25], s[25:27]) for s in self.states)

    def views(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, v, z) views of the current state buffer."""
        return self._views[self.current]

    def set_state(self, q: np.ndarray, v: np.ndarray, z: np.ndarray) -> None:
        """Copy a state into the current buffer."""
        s = self.states[self.current]
        s[0:13], s[13:25], s[25:27] = q, v, z
        self.fresh = self.loop_fresh = self.carried = False

    def set_torques(self, reaction_wheel_n_m: float, steer_n_m: float, drive_n_m: float) -> None:
        """The torques held over the next step and seen by the next readout, N m (the carry stays)."""
        t = self.torques
        if t[0] != reaction_wheel_n_m or t[1] != steer_n_m or t[2] != drive_n_m:
            t[0], t[1], t[2] = reaction_wheel_n_m, steer_n_m, drive_n_m
            self.fresh = self.loop_fresh = False

    def step(self, method: str, h_s: float, count: int = 1, readout: bool = False) -> None:
        """``count`` steps of ``method`` over h_s (s) each with the set torques, in one call.

        ``readout``: evaluate the loop block at the final state in the same call (the loop's
        next sample), so loop_block returns it without another call, and the carry with it.
        """
        self.h[0], n = h_s, self.n
        n[0], n[1], n[2] = count, readout, self.carried
        self._advances[method][self.current]()
        if count % 2:
            self.current = 1 - self.current
        self.fresh, self.loop_fresh, self.carried = False, readout, readout

    def period_calls(self, method: str, h_s: float, count: int) -> tuple[tuple[int, ...], tuple[int, ...]]:
        """The bound rw_advance calls from state buffer 0 and from 1: ``count`` steps of h_s (s), loop block.

        For a loop in C (rw_studies.compiled_loop), which sets ``torques`` and makes the calls
        in turn; ``adopt`` after it. Evaluates the loop block at the current state (the first
        sample's) and so the carry the first call takes.
        """
        self.loop_block()
        self.h[0], self.n[0], self.n[1], self.n[2] = h_s, count, 1.0, 1.0
        return tuple(f.address() for f in self._advances[method])

    def adopt(self, current: int) -> None:
        """After a loop in C: state buffer ``current`` holds the state, ``loop`` and ``carry`` are its."""
        self.current, self.fresh, self.loop_fresh, self.carried = current, False, True, True

    def evaluate_readout(self) -> np.ndarray:
        """The readout vector (READOUT layout) at the current state and torques (evaluated unless fresh)."""
        if not self.fresh:
            self._readouts[self.current]()
            self.fresh = self.loop_fresh = True
        return self.readout

    def loop_block(self) -> np.ndarray:
        """The readout's loop block (rw_contract.readout.LOOP_FIELDS) at the current state and torques."""
        if not self.loop_fresh:
            self._loop_readouts[self.current]()
            self.loop_fresh = self.carried = True
        return self.loop

    def derivative(self, q: np.ndarray, v: np.ndarray, z: np.ndarray) -> np.ndarray:
        """The derivative vector (DERIVATIVE layout) at (q, v, z) with the set torques (no state change)."""
        s = self._probe_state
        s[0:13], s[13:25], s[25:27] = q, v, z
        self._derivative()
        return self.derivative_out


def _constants(lib: ctypes.CDLL, variant: str) -> tuple[np.ndarray, np.ndarray, bool]:
    """(mask, values, spin_free) of a variant, as the library's ``rw_constants<suffix>()`` gives them."""
    out = np.zeros(2 * NP + 1)
    GeneratedFunction(lib, f"rw_constants{VARIANTS[variant]}", (), (out,))()
    return out[:NP] > 0.5, out[NP:2 * NP], bool(out[2 * NP] > 0.5)


def pack_parameters(model, wheels, params, options, imu_position_m) -> np.ndarray:
    """The parameter vector of a plant: its Pinocchio model, wheels (tyres), vehicle and options."""
    p = np.zeros(NP)

    def put(name: str, values) -> None:
        start, size = LAYOUT[name]
        values = np.atleast_1d(np.asarray(values, dtype=float)).ravel()
        if values.size != size:
            raise ValueError(f"parameter {name}: {values.size} values, layout has {size}")
        p[start:start + size] = values

    for j in range(1, N_JOINTS + 1):
        placement, inertia = model.jointPlacements[j], model.inertias[j]
        put(f"joint{j}.rotation", placement.rotation)
        put(f"joint{j}.translation", placement.translation)
        put(f"joint{j}.mass", inertia.mass)
        put(f"joint{j}.lever", inertia.lever)
        put(f"joint{j}.inertia", inertia.inertia)
    for name, wheel in zip(("front", "rear"), wheels):
        tyre = wheel.tyre
        put(f"{name}.radius", wheel.radius_m)
        put(f"{name}.crown", wheel.crown_radius_m)
        put(f"{name}.stiffness", wheel.stiffness_n_m)
        put(f"{name}.damping", wheel.damping_n_s_m)
        put(f"{name}.c0", tyre._c0)
        put(f"{name}.c1", tyre._c1)
        put(f"{name}.c2", tyre._c2)
        if tyre.model == "linear":
            put(f"{name}.is_linear", 1.0)
            put(f"{name}.linear", (tyre.slip_stiffness_per_load, tyre.cornering_stiffness_per_load_rad,
                                   tyre.camber_stiffness_per_load_rad, tyre.aligning_stiffness_m_rad,
                                   tyre.twisting_stiffness_m_rad))
        else:
            put(f"{name}.similarity", 1.0 if tyre.combined == "similarity" else 0.0)
            put(f"{name}.nominal_load", tyre.nominal_load_n)
            put(f"{name}.inv_fz0", tyre._inv_fz0)
            for key, values in zip(("kx", "ky", "kz", "kc"), (tyre._kx, tyre._ky, tyre._kz, tyre._kc)):
                put(f"{name}.{key}", values)
    fork, rear = params.fork, params.rear_suspension
    put("gravity", model.gravity.linear)
    put("fork_law", (fork.stiffness_n_m, fork.damping_n_s_m, fork.preload_n, fork.travel_min_m,
                     fork.travel_max_m, fork.stop_stiffness_n_m))
    put("rear_law", (rear.stiffness_n_m_rad, rear.damping_n_m_s_rad, rear.preload_n_m, rear.angle_min_rad,
                     rear.angle_max_rad, rear.stop_stiffness_n_m_rad))
    put("steer_damping", params.steering_damper_n_m_s_rad)
    put("drag_k", 0.5 * params.air_density_kg_m3 * params.drag_area_m2)
    put("drag_point", params.total_com_m(with_reaction_wheel=True))
    put("min_slip_speed", options.min_slip_speed_m_s)
    put("min_long_slip_speed", options.min_longitudinal_slip_speed_m_s)
    put("disc", 1.0 if options.geometry == "disc" else 0.0)
    put("relaxation", 1.0 if options.lateral_relaxation else 0.0)
    put("tyres_enabled", 1.0 if options.tyres_enabled else 0.0)
    put("imu_position", imu_position_m)
    return p
