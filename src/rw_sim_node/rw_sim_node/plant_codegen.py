"""Generate and build the motorcycle plant's compiled backend: ``python -m rw_sim_node.plant_codegen``.

Writes C with CasADi's code generator for (rw_sim_node.compiled_plant's layouts):

- ``rw_derivative(x, u, p)``: accelerations, lag rates, external forces and contacts of
  MotorcyclePlant._evaluate (contact geometry, tyres, drag, suspension, ABA);
- ``rw_step_<method>(x, u, h, p)``: one step of each integrator of MotorcyclePlant.step;
- ``rw_step_<method>_carried(x, u, h, p, carry)``: the same step, its first stage's road and
  drag forces and lag rates taken from ``carry``;
- ``rw_readout(x, u, p)``: what MotorcyclePlant._current caches (accelerations, contacts, IMU
  specific-force terms, CoM acceleration, rotor momentum, energies, attitude) and the loop
  block (the controller's Measurement and the recorded channels);
- ``rw_loop_readout(x, u, p) -> (loop block, carry)``: the loop block alone, and the forces and
  lag rates at x (which do not depend on u) as the next step's carry;
- ``rw_advance_<method>(x, u, h, p, n, carry) -> (x', readout, carry)``: n[0] steps over the two
  state buffers in turn (the first carried if n[2] != 0), then the loop readout at the final
  state if n[1] != 0 (a few lines of C written here, not generated: a control period in one
  call);

x = (q, v, z), u = (reaction wheel, steer, drive) torques, p the parameter vector. Then gcc
compiles it into one shared library with the sources' signature. CasADi and gcc are needed
here only; the plant at run time loads the library with ctypes (compiled_plant).

Why CasADi code generation (measured, docs/plant.md "Backends"): the whole step as
straight-line C called once through ctypes is 25-30x faster than the Python step, where numba
on the tyre and contact kernels alone gave 1.5-2x and calling a casadi.Function from Python
per step costs more than the Python step itself.
"""

from __future__ import annotations

import dataclasses
import pathlib
import sys
import tempfile

import casadi as ca
import numpy as np

from rw_common.generated_code import LibraryMissing, build_command, compile_library, signature_function
from rw_sim_node import compiled_plant as cp
from rw_sim_node import symbolic_dynamics as sd
from rw_sim_node import symbolic_tyre as st

# ----------------------------------------------------------------------------- parameters

def _param(p: ca.SX, name: str) -> ca.SX:
    start, size = cp.LAYOUT[name]
    return p[start:start + size]


def _matrix(values: ca.SX) -> ca.SX:
    """A 3x3 from 9 row-major values."""
    return ca.vertcat(*(ca.horzcat(*(values[3 * r + c] for c in range(3))) for r in range(3)))


def joint_numbers(p: ca.SX) -> list[sd.JointNumbers]:
    """The joints' placements and inertias as symbols of p (pin.Model order)."""
    out = []
    for j in range(1, cp.N_JOINTS + 1):
        get = lambda f, j=j: _param(p, f"joint{j}.{f}")   # noqa: E731
        out.append(sd.JointNumbers(_matrix(get("rotation")), get("translation"), get("mass")[0],
                                   get("lever"), _matrix(get("inertia"))))
    return out


def tyre_numbers(p: ca.SX, wheel: str) -> dict:
    """A wheel's tyre coefficients as symbols of p (the keys symbolic_tyre reads)."""
    k = {name: _param(p, f"{wheel}.{name}") for name in ("kx", "ky", "kz", "kc", "linear")}
    for name in ("radius", "crown", "stiffness", "damping", "c0", "c1", "c2", "is_linear", "similarity",
                 "nominal_load", "inv_fz0"):
        k[name] = _param(p, f"{wheel}.{name}")[0]
    return k


# ----------------------------------------------------------------------------- plant pieces

def suspension_force(x, x_dot, law):
    """rw_sim_node.motorcycle.suspension_force on symbols (law: k, c, preload, x_min, x_max, stop)."""
    stiffness, damping, preload, x_min, x_max, stop = (law[i] for i in range(6))
    force = preload + stiffness * x + damping * x_dot
    return force + ca.if_else(x > x_max, stop * (x - x_max), ca.if_else(x < x_min, stop * (x - x_min), 0.0))


def contact(k: dict, p: ca.SX, rot, centre, lin_w, ang_w, spin, lag_alpha):
    """MotorcyclePlant._tyre on symbols: (lag rate, local force (6), raw contact tuple (17))."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = (rot[i, j] for i in range(3) for j in range(3))
    cx, cy, cz = centre[0], centre[1], centre[2]
    dcx, dcy, dcz = lin_w[0], lin_w[1], lin_w[2]
    wx, wy, wz = ang_w[0], ang_w[1], ang_w[2]
    ax, ay, az = r01, r11, r21
    s = ca.sqrt(ax * ax + ay * ay)
    xcx, xcy = ay / s, -ax / s
    az_dot = wx * ay - wy * ax
    s_dot = -az * az_dot / s
    dx, dy, dz = -az * xcy, az * xcx, -s
    reach = cz / s
    lever = k["radius"] - k["crown"]
    height = cz - lever * s
    disc = _param(p, "disc")[0] > 0.5
    sel = lambda a, b: ca.if_else(disc, a, b)   # noqa: E731
    pen = sel(k["radius"] - reach, k["crown"] - height)
    pen_dot = sel(-dcz / s + cz * s_dot / (s * s), -(dcz - lever * s_dot))
    rx, ry = sel(reach * dx, lever * dx), sel(reach * dy, lever * dy)
    rz = sel(reach * dz, lever * dz - height)
    px, py, pz = cx + rx, cy + ry, cz + rz
    gamma = ca.atan2(az, s)
    ox, oy, oz = wx - spin * ax, wy - spin * ay, wz - spin * az
    vpx, vpy = dcx + oy * rz - oz * ry, dcy + oz * rx - ox * rz
    vx = vpx * xcx + vpy * xcy
    vy = -vpx * xcy + vpy * xcx
    v_slip_x = vx + spin * ((ay * rz - az * ry) * xcx + (az * rx - ax * rz) * xcy)
    kappa = -v_slip_x / ca.fmax(ca.fabs(vx), _param(p, "min_long_slip_speed")[0])
    alpha_ss = ca.atan(-vy / ca.fmax(ca.fabs(vx), _param(p, "min_slip_speed")[0]))
    touching = pen > 0
    fz = ca.if_else(touching, k["stiffness"] * pen + k["damping"] * pen_dot, 0.0)
    relax = _param(p, "relaxation")[0] > 0.5
    alpha = ca.if_else(relax, lag_alpha, alpha_ss)
    sigma = st.relaxation_length(k, ca.fmax(fz, 0.0), ca.fabs(vx))
    lag_rate = ca.if_else(relax, ca.fabs(vx) * (alpha_ss - lag_alpha) / sigma, 0.0)
    radius = ca.sqrt(rx * rx + ry * ry + rz * rz)
    energy = ca.if_else(touching, 0.5 * k["stiffness"] * pen * pen, 0.0)
    fx, fy, mx, my, mz = st.forces(k, fz, kappa, alpha, gamma)
    gx, gy, gz = fx * xcx - fy * xcy, fx * xcy + fy * xcx, fz
    tx = ry * gz - rz * gy + mx * xcx - my * xcy
    ty = rz * gx - rx * gz + mx * xcy + my * xcx
    tz = rx * gy - ry * gx + mz
    loaded = fz > 0
    on = lambda value: ca.if_else(loaded, value, 0.0)   # noqa: E731
    local = [on(e) for e in (r00 * gx + r10 * gy + r20 * gz, r01 * gx + r11 * gy + r21 * gz,
                             r02 * gx + r12 * gy + r22 * gz, r00 * tx + r10 * ty + r20 * tz,
                             r01 * tx + r11 * ty + r21 * tz, r02 * tx + r12 * ty + r22 * tz)]
    raw = [px, py, pz, on(fx), on(fy), on(fz), on(mx), on(my), on(mz), ca.fmax(pen, 0.0), kappa, alpha,
           alpha_ss, gamma, vx, radius, energy]
    return lag_rate, local, raw


class PlantSymbols:
    """The plant's expressions at one symbolic state: kinematics, contacts, forces, accelerations."""

    def __init__(self, tree: cp.Tree, mm, x: ca.SX, u: ca.SX, p: ca.SX, spin_free: bool = False) -> None:
        """Build every expression of MotorcyclePlant._evaluate at x = (q, v, z) with torques u.

        ``spin_free``: the rotors' kinematics at spin angle 0 (compiled_plant.ROTORS; exact for
        rotors symmetric about their spin axes, whose dynamics do not depend on that angle).
        """
        self.tree, self.mm = tree, mm
        self.q, self.v, self.z = x[0:tree.nq], x[tree.nq:tree.nq + tree.nv], x[tree.nq + tree.nv:]
        self.numbers = joint_numbers(p)
        self.gravity = _param(p, "gravity")
        q_kin = ca.SX(self.q)
        for joint, axis in (cp.ROTORS if spin_free else ()):
            assert tree.kinds[joint - 1] == ("rx", "ry", "rz")[axis] and joint not in tree.parents, \
                f"compiled_plant.ROTORS: joint {joint} is not a leaf revolute about axis {axis}"
            q_kin[tree.idx_q[joint - 1]] = 0.0
        self.kin = sd.forward_kinematics(tree, self.numbers, q_kin, self.v)
        enabled = _param(p, "tyres_enabled")[0] > 0.5
        self.contacts, self.wheel_forces, rates = [], [], []
        for index, name in enumerate(("front", "rear")):
            j = mm.joint_id[f"{name}_wheel"]
            rot = self.kin.o_rot[j]
            rate, local, raw = contact(tyre_numbers(p, name), p, rot, self.kin.o_pos[j],
                                       rot @ self.kin.lin[j], rot @ self.kin.ang[j],
                                       self.v[mm.iv[f"{name}_wheel"]], self.z[index])
            rates.append(ca.if_else(enabled, rate, 0.0))
            self.wheel_forces.append([ca.if_else(enabled, e, 0.0) for e in local])
            self.contacts.append([ca.if_else(enabled, e, 0.0) for e in raw])
        self.zdot = ca.vertcat(*rates)
        self.base_force = self._drag(p)
        self.fext = ca.vertcat(*self.wheel_forces[0], *self.wheel_forces[1], *self.base_force)
        self.u, self.p = u, p
        self.a = self.accelerations(self.fext)

    def accelerations(self, fext: ca.SX) -> ca.SX:
        """ABA at this state and torques under the forces ``fext`` (MotorcyclePlant._evaluate's last line).

        ``fext``: front wheel, rear wheel, base, 6 each, in their local frames.
        """
        mm = self.mm
        joints = (mm.joint_id["front_wheel"], mm.joint_id["rear_wheel"], mm.joint_id["root"])
        forces = {j: (fext[6 * k:6 * k + 3], fext[6 * k + 3:6 * k + 6]) for k, j in enumerate(joints)}
        tau = self._joint_torques(self.u, self.p)
        return sd.aba(self.tree, self.numbers, self.kin, self.gravity, tau, forces)

    def _drag(self, p: ca.SX) -> list:
        """MotorcyclePlant._drag: -0.5 rho CdA |u| u at the total CoM, main body's local frame."""
        point = _param(p, "drag_point")
        rx, ry, rz = point[0], point[1], point[2]
        vx, vy, vz, wx, wy, wz = (self.v[i] for i in range(6))
        ux, uy, uz = vx + wy * rz - wz * ry, vy + wz * rx - wx * rz, vz + wx * ry - wy * rx
        k = -_param(p, "drag_k")[0] * ca.sqrt(ux * ux + uy * uy + uz * uz)
        fx, fy, fz = k * ux, k * uy, k * uz
        return [fx, fy, fz, ry * fz - rz * fy, rz * fx - rx * fz, rx * fy - ry * fx]

    def _joint_torques(self, u: ca.SX, p: ca.SX) -> ca.SX:
        """MotorcyclePlant._joint_torques: actuators, steering damper, suspension."""
        iq, iv, q, v = self.mm.iq, self.mm.iv, self.q, self.v
        tau = ca.SX.zeros(self.tree.nv)
        tau[iv["steer"]] = u[1] - _param(p, "steer_damping")[0] * v[iv["steer"]]
        tau[iv["reaction_wheel"]] = u[0]
        tau[iv["rear_wheel"]] = u[2]
        tau[iv["fork"]] = -suspension_force(q[iq["fork"]], v[iv["fork"]], _param(p, "fork_law"))
        tau[iv["swingarm"]] = -suspension_force(q[iq["swingarm"]], v[iv["swingarm"]], _param(p, "rear_law"))
        return tau

    def readout(self, p: ca.SX) -> ca.SX:
        """The READOUT vector: MotorcyclePlant._current's cache, then the loop block."""
        tree, kin, mm = self.tree, self.kin, self.mm
        acc = sd.body_accelerations(tree, kin, self.a)
        root = mm.joint_id["root"]
        imu = _param(p, "imu_position")
        al, aw = acc[root]
        lin, ang = kin.lin[root], kin.ang[root]
        imu_acc = al + ca.cross(aw, imu) + ca.cross(ang, lin + ca.cross(ang, imu))
        f = self.fext
        acom = sd.com_acceleration(self.numbers, kin, self.gravity, {
            mm.joint_id["front_wheel"]: f[0:3], mm.joint_id["rear_wheel"]: f[6:9], root: f[12:15]})
        rw = mm.joint_id["reaction_wheel"]
        rw_momentum = kin.o_rot[rw] @ (self.numbers[rw - 1].inertia @ kin.ang[rw])
        kinetic, potential = sd.energies(self.numbers, kin, self.gravity)
        rot = kin.o_rot[root]
        block = ca.vertcat(self.a, *self.contacts[0], *self.contacts[1], imu_acc, acom, rw_momentum, kinetic,
                           potential, *(rot[i, j] for i in range(3) for j in range(3)), self.zdot,
                           self._loop_block(rot, acom))
        assert block.shape[0] == cp.NR
        return block

    def _loop_block(self, rot, acom) -> ca.SX:
        """Measurement.from_sensors (Euler angles and rates) and the recorded truth of the loop."""
        q, v, mm = self.q, self.v, self.mm
        x, y, z, w = q[3], q[4], q[5], q[6]
        roll = ca.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
        pitch = ca.asin(ca.fmax(-1.0, ca.fmin(1.0, 2.0 * (w * y - z * x))))
        p_, q_, r_ = v[3], v[4], v[5]
        turn = q_ * ca.sin(roll) + r_ * ca.cos(roll)
        world = rot @ v[0:3]
        hx, hy = rot[0, 0], rot[1, 0]
        forward = (world[0] * hx + world[1] * hy) / ca.hypot(hx, hy)
        yx, yy = rot[0, 1], rot[1, 1]
        lateral = (acom[0] * yx + acom[1] * yy) / ca.hypot(yx, yy)
        return ca.vertcat(roll, pitch, p_ + turn * ca.tan(pitch), turn / ca.cos(pitch), forward,
                          v[mm.iv["reaction_wheel"]], q[mm.iq["steer"]], v[mm.iv["steer"]], q[0], q[1],
                          self.contacts[0][5], self.contacts[1][5], lateral)


# ----------------------------------------------------------------------------- functions

def functions(model, mm, mask: np.ndarray, values: np.ndarray, suffix: str,
              spin_free: bool) -> list[ca.Function]:
    """The CasADi functions of one variant (rw_derivative, rw_readout, rw_step_<method>, + suffix).

    The entries of the parameter vector in ``mask`` are built in as the constants ``values``:
    every product with a zero drops out, and a fixed option flag keeps one branch of each
    selection on it. ``spin_free``: PlantSymbols'.
    """
    tree = cp.Tree.of(model)
    x, u, p = ca.SX.sym("x", cp.NX), ca.SX.sym("u", cp.NU), ca.SX.sym("p", cp.NP)
    p_eff = ca.SX(p)
    for i in mask.nonzero()[0]:
        p_eff[int(i)] = float(values[i])
    sym = PlantSymbols(tree, mm, x, u, p_eff, spin_free)
    derivative = ca.Function(f"rw_derivative{suffix}", [x, u, p],
                             [ca.vertcat(sym.a, sym.zdot, sym.fext, *sym.contacts[0], *sym.contacts[1])])
    block = sym.readout(p_eff)
    readout = ca.Function(f"rw_readout{suffix}", [x, u, p], [block])
    carry = ca.SX.sym("carry", cp.NC)
    loop_readout = ca.Function(f"rw_loop_readout{suffix}", [x, u, p],
                               [block[cp.READOUT["loop"][0]:], ca.vertcat(sym.fext, sym.zdot)])
    rates = ca.Function(f"rw_rates{suffix}", [x, u, p], [sym.a, sym.zdot])
    carried = ca.Function(f"rw_rates_carried{suffix}", [x, u, p, carry],
                          [sym.accelerations(carry[0:18]), carry[18:cp.NC]])
    qs, dv = ca.SX.sym("q", tree.nq), ca.SX.sym("dv", tree.nv)
    integ = ca.Function(f"rw_integrate{suffix}", [qs, dv], [sd.integrate(tree, qs, dv)])
    steps = [_step(method, rates, integ, tree, suffix, first)
             for method in cp.METHODS for first in (None, carried)]
    return [derivative, readout, loop_readout, *steps]


def _step(method: str, rates: ca.Function, integ: ca.Function, tree: cp.Tree, suffix: str,
          carried: ca.Function | None) -> ca.Function:
    """rw_step_<method>: MotorcyclePlant._rk4/_rk3/_rk2/_semi_implicit_euler, same arithmetic order.

    With ``carried`` (rw_step_<method><suffix>_carried, an argument more): the first stage's road and
    drag forces and lag rates are the carry of a loop readout at this state (they do not
    depend on the torques), so that stage is the ABA alone, as the Pinocchio backend's
    _first_stage does.
    """
    x, u, h, p = ca.MX.sym("x", cp.NX), ca.MX.sym("u", cp.NU), ca.MX.sym("h"), ca.MX.sym("p", cp.NP)
    carry = ca.MX.sym("carry", cp.NC)
    nq, nv = tree.nq, tree.nv
    q, v, z = x[0:nq], x[nq:nq + nv], x[nq + nv:]

    def f(qq, vv, zz):
        return rates(ca.vertcat(qq, vv, zz), u, p)

    half, sixth = 0.5 * h, h / 6.0
    a1, z1 = f(q, v, z) if carried is None else carried(x, u, p, carry)
    if method == "semi_implicit_euler":
        v_new = v + h * a1
        q_new, z_new = integ(q, h * v_new), z + h * z1
    elif method == "rk2":
        v2 = v + 0.5 * h * a1
        a2, z2 = f(integ(q, 0.5 * h * v), v2, z + 0.5 * h * z1)
        q_new, v_new, z_new = integ(q, h * v2), v + h * a2, z + h * z2
    elif method == "rk3":
        v2 = v + half * a1
        a2, z2 = f(integ(q, half * v), v2, z + half * z1)
        v3 = v + h * (2.0 * a2 - a1)
        a3, z3 = f(integ(q, h * (2.0 * v2 - v)), v3, z + h * (2.0 * z2 - z1))
        q_new = integ(q, sixth * (v + 4.0 * v2 + v3))
        v_new = v + sixth * (a1 + 4.0 * a2 + a3)
        z_new = z + sixth * (z1 + 4.0 * z2 + z3)
    else:
        v2 = v + half * a1
        a2, z2 = f(integ(q, half * v), v2, z + half * z1)
        v3 = v + half * a2
        a3, z3 = f(integ(q, half * v2), v3, z + half * z2)
        v4 = v + h * a3
        a4, z4 = f(integ(q, h * v3), v4, z + h * z3)
        q_new = integ(q, sixth * (v + 2.0 * (v2 + v3) + v4))
        v_new = v + sixth * (a1 + 2.0 * (a2 + a3) + a4)
        z_new = z + sixth * (z1 + 2.0 * (z2 + z3) + z4)
    if carried is None:
        return ca.Function(f"rw_step_{method}{suffix}", [x, u, h, p], [ca.vertcat(q_new, v_new, z_new)])
    return ca.Function(f"rw_step_{method}{suffix}_carried", [x, u, h, p, carry],
                       [ca.vertcat(q_new, v_new, z_new)])


# ----------------------------------------------------------------------------- build

def generate(out_dir: pathlib.Path, model, mm, params: np.ndarray) -> pathlib.Path:
    """Write the C source of both variants and the signature; returns the C file.

    ``params`` (the parameter vector of the build's configuration) gives the variants'
    constants (compiled_plant.fixed_entries) and whether the symmetric and configured sets leave
    the rotors' spin angles out (compiled_plant.axisymmetric_rotors), which ``rw_constants<suffix>()``
    returns.
    """
    gen = ca.CodeGenerator("motorcycle_plant.c", {"with_header": False, "casadi_int": "long long"})
    for variant, suffix in cp.VARIANTS.items():
        mask, values = cp.fixed_entries(params, variant)
        spin_free = variant != "general" and cp.axisymmetric_rotors(params)
        for fn in functions(model, mm, mask, values, suffix, spin_free):
            gen.add(fn)
        constants = np.concatenate([mask, values, [spin_free]])
        gen.add(ca.Function(f"rw_constants{suffix}", [], [ca.DM(constants)]))
    source = out_dir / "motorcycle_plant.c"
    gen.generate(str(out_dir) + "/")
    sig = cp.signature(cp.Tree.of(model).signature())
    with source.open("a") as f:
        for method in cp.METHODS:
            for suffix in cp.VARIANTS.values():
                f.write(_ADVANCE_C.format(name=f"rw_advance_{method}{suffix}",
                                          step=f"rw_step_{method}{suffix}", loop=f"rw_loop_readout{suffix}",
                                          loop_offset=cp.READOUT["loop"][0]))
        f.write(signature_function("rw_plant_signature", sig))
    return source


_ADVANCE_C = """
/* {name}(x, u, h, p, n, carry) -> (x', readout, carry'): n[0] steps of {step} from arg[0], the
   state buffers arg[0] and res[0] in turn (the final state is in arg[0] when n[0] is even), the
   first as {step}_carried with arg[5] if n[2] != 0; then, if n[1] != 0, {loop} at the final state:
   the loop block into res[1] + {loop_offset}, the carry into res[2]. The inner calls get arg + 6
   and res + 3: CasADi functions use their arrays beyond their own arguments as scratch (sizes
   from {name}_work). */
CASADI_SYMBOL_EXPORT int {name}(const casadi_real** arg, casadi_real** res, casadi_int* iw,
                                casadi_real* w, int mem) {{
  casadi_real* buf[2] = {{(casadi_real*) arg[0], res[0]}};
  const casadi_real** a = arg + 6;
  casadi_real** r = res + 3;
  long long k, count = (long long) arg[4][0];
  for (k = 0; k < count; ++k) {{
    a[0] = buf[k & 1]; a[1] = arg[1]; a[2] = arg[2]; a[3] = arg[3]; a[4] = arg[5];
    r[0] = buf[(k + 1) & 1];
    if ((k == 0 && arg[4][2] != 0.0 ? {step}_carried(a, r, iw, w, mem) : {step}(a, r, iw, w, mem))) return 1;
  }}
  if (arg[4][1] == 0.0) return 0;
  a[0] = buf[count & 1]; a[1] = arg[1]; a[2] = arg[3];
  r[0] = res[1] + {loop_offset}; r[1] = res[2];
  return {loop}(a, r, iw, w, mem);
}}

CASADI_SYMBOL_EXPORT int {name}_work(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw,
                                     casadi_int* sz_w) {{
  casadi_int a1, r1, i1, w1, a2, r2, i2, w2, a3, r3, i3, w3;
  {step}_work(&a1, &r1, &i1, &w1);
  {step}_carried_work(&a2, &r2, &i2, &w2);
  {loop}_work(&a3, &r3, &i3, &w3);
  a1 = a1 > a2 ? a1 : a2; r1 = r1 > r2 ? r1 : r2; i1 = i1 > i2 ? i1 : i2; w1 = w1 > w2 ? w1 : w2;
  *sz_arg = 6 + (a1 > a3 ? a1 : a3);
  *sz_res = 3 + (r1 > r3 ? r1 : r3);
  *sz_iw = i1 > i3 ? i1 : i3;
  *sz_w = w1 > w3 ? w1 : w3;
  return 0;
}}
"""


def build(target: pathlib.Path, compiler: str = "gcc") -> pathlib.Path:
    """Generate and compile the library into ``target`` (a .so path); returns it."""
    from rw_common.config import resolve_path
    from rw_sim_node.motorcycle import MotorcyclePlant, PlantOptions
    from rw_description.vehicle_params import load_vehicle

    options = dataclasses.replace(PlantOptions.from_config(), backend="pinocchio")
    plant = MotorcyclePlant(load_vehicle(resolve_path(options.vehicle_path)), options)
    params = cp.pack_parameters(plant.model, plant.wheels, plant.params, options, options.imu_position_m)
    with tempfile.TemporaryDirectory(prefix="rw_plant_codegen_") as tmp:
        return compile_library(generate(pathlib.Path(tmp), plant.model, plant.mm, params), target, compiler)


def is_current(target: pathlib.Path) -> bool:
    """True when ``target`` loads and carries the signature of these sources."""
    from rw_sim_node.motorcycle import PlantOptions
    from rw_sim_node.motorcycle_model import build_model
    from rw_description.vehicle_params import load_vehicle
    from rw_common.config import resolve_path

    if not target.exists():
        return False
    mm = build_model(load_vehicle(resolve_path(PlantOptions.from_config().vehicle_path)))
    try:
        cp.load_library(mm.model, target)
    except LibraryMissing:
        return False
    return True


def main(argv: list[str] | None = None) -> int:
    """Command line: build the library unless it is current (make setup runs this)."""
    return build_command("rw_sim_node.plant_codegen", __doc__.splitlines()[0], cp.default_library_path,
                         is_current, build, "plants run on Pinocchio (backend pinocchio)", argv)


if __name__ == "__main__":
    sys.exit(main())
