"""Rigid-body dynamics of a ``pin.Model``'s tree as CasADi SX expressions (code generation only).

The ``pin`` wheel has no ``pinocchio.casadi``, so the algorithms the plant takes from
Pinocchio are written here on CasADi scalars, from the model's structure (joint types and
parents, read from the ``pin.Model``) with every number (joint placements, inertias,
gravity) a symbol of the parameter vector: one generated library serves every vehicle
file. Conventions are Pinocchio's: spatial motions and forces are (linear, angular) in each
joint's local frame; the free flyer's velocity is the body twist in its own frame.

- forward kinematics (placements oMi, local velocities v_i);
- the articulated-body algorithm (Featherstone, Rigid Body Dynamics Algorithms, ch. 7),
  external forces in the joints' local frames, as ``pin.aba``;
- accelerations of the bodies for given joint accelerations (``pin.forwardKinematics``
  with ``a``), kinetic and gravitational potential energy;
- ``integrate``: q (+) v on the Lie group (SE(3) exponential of the free flyer's twist), as
  ``pin.integrate`` with Pinocchio's first-order quaternion renormalisation.

Needs casadi (a build-time dependency): imported by rw_sim_node.plant_codegen only.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from rw_sim_node.compiled_plant import Tree

_AXIS = {"rx": 0, "ry": 1, "rz": 2, "pz": 2}
SMALL_ANGLE_RAD = 1e-4     # below it exp3/exp6 use their Taylor series (the error is O(theta^4) there)


@dataclass(frozen=True)
class JointNumbers:
    """A joint's numbers in the parameter vector: placement in its parent (R, p), inertia (m, c, I_c)."""

    rotation: ca.SX       # 3x3
    translation: ca.SX    # 3x1
    mass: ca.SX           # scalar
    lever: ca.SX          # 3x1, CoM in the joint frame
    inertia: ca.SX        # 3x3 about the CoM, joint axes


# ----------------------------------------------------------------------------- spatial algebra

def skew(w: ca.SX) -> ca.SX:
    """[w]x, the 3x3 cross-product matrix."""
    return ca.vertcat(ca.horzcat(0, -w[2], w[1]), ca.horzcat(w[2], 0, -w[0]), ca.horzcat(-w[1], w[0], 0))


def quaternion_matrix(x, y, z, w) -> ca.SX:
    """Rotation matrix of a unit quaternion (Eigen's toRotationMatrix)."""
    tx, ty, tz = 2 * x, 2 * y, 2 * z
    twx, twy, twz = tx * w, ty * w, tz * w
    txx, txy, txz = tx * x, ty * x, tz * x
    tyy, tyz, tzz = ty * y, tz * y, tz * z
    return ca.vertcat(ca.horzcat(1 - (tyy + tzz), txy - twz, txz + twy),
                      ca.horzcat(txy + twz, 1 - (txx + tzz), tyz - twx),
                      ca.horzcat(txz - twy, tyz + twx, 1 - (txx + tyy)))


def axis_rotation(axis: int, angle) -> ca.SX:
    """Rotation by ``angle`` about local x (0), y (1) or z (2)."""
    c, s = ca.cos(angle), ca.sin(angle)
    if axis == 0:
        return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, -s), ca.horzcat(0, s, c))
    if axis == 1:
        return ca.vertcat(ca.horzcat(c, 0, s), ca.horzcat(0, 1, 0), ca.horzcat(-s, 0, c))
    return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))


def motion_act_inv(rot, pos, lin, ang):
    """M^-1 acting on a motion (lin, ang) given in the parent frame of M = (rot, pos)."""
    return rot.T @ (lin - ca.cross(pos, ang)), rot.T @ ang


def motion_cross_motion(v, w, v2, w2):
    """Spatial motion cross product (v, w) x (v2, w2)."""
    return ca.cross(w, v2) + ca.cross(v, w2), ca.cross(w, w2)


def motion_cross_force(v, w, f, n):
    """Spatial motion cross force (v, w) x* (f, n)."""
    return ca.cross(w, f), ca.cross(w, n) + ca.cross(v, f)


def spatial_inertia(mass, lever, inertia) -> ca.SX:
    """6x6 spatial inertia (linear, angular order) of a body of ``mass`` at ``lever`` with I_c."""
    c = skew(lever)
    return ca.vertcat(ca.horzcat(mass * ca.SX.eye(3), -mass * c),
                      ca.horzcat(mass * c, inertia - mass * (c @ c)))


def motion_transform_inv(rot, pos) -> ca.SX:
    """6x6 matrix of M^-1 acting on motions (parent -> child frame)."""
    rt = rot.T
    return ca.vertcat(ca.horzcat(rt, -rt @ skew(pos)), ca.horzcat(ca.SX.zeros(3, 3), rt))


def symmetric(entry) -> ca.SX:
    """The 6x6 symmetric matrix whose upper-triangle entry (i, j), i <= j, is entry(i, j)."""
    rows = [[None] * 6 for _ in range(6)]
    for i in range(6):
        for j in range(i, 6):
            rows[i][j] = rows[j][i] = entry(i, j)
    return ca.vertcat(*(ca.horzcat(*row) for row in rows))


def congruence(a: ca.SX, x: ca.SX) -> ca.SX:
    """x^T a x for a symmetric a, only the upper triangle computed (the rest mirrors it)."""
    b = a @ x
    return symmetric(lambda i, j: ca.dot(x[:, i], b[:, j]))


def ldl_solve(a: ca.SX, b: ca.SX) -> ca.SX:
    """The solution x of a x = b for a symmetric positive definite a (LDL^T, no pivoting)."""
    n = a.shape[0]
    low = [[None] * n for _ in range(n)]
    diag = [None] * n
    for j in range(n):
        diag[j] = a[j, j] - sum(low[j][k] * low[j][k] * diag[k] for k in range(j))
        for i in range(j + 1, n):
            low[i][j] = (a[i, j] - sum(low[i][k] * low[j][k] * diag[k] for k in range(j))) / diag[j]
    y = [None] * n
    for i in range(n):
        y[i] = b[i] - sum(low[i][k] * y[k] for k in range(i))
    x = [None] * n
    for i in reversed(range(n)):
        x[i] = y[i] / diag[i] - sum(low[k][i] * x[k] for k in range(i + 1, n))
    return ca.vertcat(*x)


# ----------------------------------------------------------------------------- algorithms

@dataclass
class Kinematics:
    """Per joint (index 1..n; 0 is the universe): placement in the parent, world placement, velocity."""

    li_rot: list
    li_pos: list
    o_rot: list
    o_pos: list
    lin: list           # local linear velocity of the joint origin
    ang: list           # local angular velocity
    vj: list            # joint velocity S qdot (local), (lin, ang)


def joint_placement(kind: str, q: ca.SX, iq: int):
    """(R, p) of a joint's motion for its coordinates q[iq:...]."""
    if kind == "free":
        return quaternion_matrix(q[iq + 3], q[iq + 4], q[iq + 5], q[iq + 6]), q[iq:iq + 3]
    if kind == "pz":
        return ca.SX.eye(3), ca.vertcat(0, 0, q[iq])
    return axis_rotation(_AXIS[kind], q[iq]), ca.SX.zeros(3)


def joint_velocity(kind: str, v: ca.SX, iv: int):
    """S qdot of a joint as (lin, ang)."""
    if kind == "free":
        return v[iv:iv + 3], v[iv + 3:iv + 6]
    e = ca.SX.zeros(3)
    e[_AXIS[kind]] = v[iv]
    return (e, ca.SX.zeros(3)) if kind == "pz" else (ca.SX.zeros(3), e)


def forward_kinematics(tree: Tree, numbers: list[JointNumbers], q: ca.SX, v: ca.SX) -> Kinematics:
    """Placements and velocities of every joint (pin.forwardKinematics(model, data, q, v))."""
    zero = ca.SX.zeros(3)
    kin = Kinematics([None], [None], [ca.SX.eye(3)], [zero], [zero], [zero], [None])
    for i, (kind, parent) in enumerate(zip(tree.kinds, tree.parents), start=1):
        jn = numbers[i - 1]
        rj, pj = joint_placement(kind, q, tree.idx_q[i - 1])
        rot = jn.rotation @ rj
        pos = jn.translation + jn.rotation @ pj
        kin.li_rot.append(rot)
        kin.li_pos.append(pos)
        kin.o_rot.append(kin.o_rot[parent] @ rot)
        kin.o_pos.append(kin.o_pos[parent] + kin.o_rot[parent] @ pos)
        vl, vw = joint_velocity(kind, v, tree.idx_v[i - 1])
        if parent == 0:
            lin, ang = vl, vw
        else:
            pl, pw = motion_act_inv(rot, pos, kin.lin[parent], kin.ang[parent])
            lin, ang = pl + vl, pw + vw
        kin.lin.append(lin)
        kin.ang.append(ang)
        kin.vj.append((vl, vw))
    return kin


def aba(tree: Tree, numbers: list[JointNumbers], kin: Kinematics, gravity: ca.SX, tau: ca.SX,
        fext: dict[int, tuple[ca.SX, ca.SX]]) -> ca.SX:
    """Joint accelerations ddq (nv) of pin.aba(model, data, q, v, tau, fext).

    ``fext`` maps a joint index to its external force (f, n) in that joint's local frame.
    """
    n = len(tree.kinds)
    ia, pa, c = [None] * (n + 1), [None] * (n + 1), [None] * (n + 1)
    xinv = [None] * (n + 1)
    for i in range(1, n + 1):
        jn = numbers[i - 1]
        inertia = spatial_inertia(jn.mass, jn.lever, jn.inertia)
        lin, ang = kin.lin[i], kin.ang[i]
        h = inertia @ ca.vertcat(lin, ang)
        bf, bn = motion_cross_force(lin, ang, h[0:3], h[3:6])
        if i in fext:
            bf, bn = bf - fext[i][0], bn - fext[i][1]
        ia[i], pa[i] = inertia, ca.vertcat(bf, bn)
        cl, cw = motion_cross_motion(lin, ang, *kin.vj[i])
        c[i] = ca.vertcat(cl, cw) if tree.parents[i - 1] != 0 else ca.SX.zeros(6)
        xinv[i] = motion_transform_inv(kin.li_rot[i], kin.li_pos[i])
    col, dinv, u = [None] * (n + 1), [None] * (n + 1), [None] * (n + 1)
    for i in range(n, 0, -1):
        kind, parent, iv = tree.kinds[i - 1], tree.parents[i - 1], tree.idx_v[i - 1]
        if kind == "free":
            u[i] = tau[iv:iv + 6] - pa[i]
            continue
        k = _AXIS[kind] + (0 if kind == "pz" else 3)
        col[i] = ia[i][:, k]
        dinv[i] = 1.0 / col[i][k]
        u[i] = tau[iv] - pa[i][k]
        if parent != 0:
            scaled = col[i] * dinv[i]
            art = symmetric(lambda r, k, i=i, scaled=scaled: ia[i][r, k] - scaled[r] * col[i][k])
            bias = pa[i] + art @ c[i] + col[i] * (dinv[i] * u[i])
            moved = congruence(art, xinv[i])
            ia[parent] = symmetric(lambda r, k, j=parent, moved=moved: ia[j][r, k] + moved[r, k])
            pa[parent] = pa[parent] + xinv[i].T @ bias
    ddq = ca.SX.zeros(tree.nv)
    acc = [ca.vertcat(-gravity, ca.SX.zeros(3))] + [None] * n
    for i in range(1, n + 1):
        kind, parent, iv = tree.kinds[i - 1], tree.parents[i - 1], tree.idx_v[i - 1]
        a_in = xinv[i] @ acc[parent] + c[i]
        if kind == "free":
            ddq[iv:iv + 6] = ldl_solve(ia[i], u[i]) - a_in
            acc[i] = a_in + ddq[iv:iv + 6]
            continue
        k = _AXIS[kind] + (0 if kind == "pz" else 3)
        ddq[iv] = dinv[i] * (u[i] - ca.dot(col[i], a_in))
        acc[i] = a_in + ca.SX.eye(6)[:, k] * ddq[iv]
    return ddq


def body_accelerations(tree: Tree, kin: Kinematics, ddq: ca.SX) -> list:
    """Spatial accelerations (lin, ang) of every joint, local frames, no gravity (pin FK with a)."""
    acc = [(ca.SX.zeros(3), ca.SX.zeros(3))]
    for i in range(1, len(tree.kinds) + 1):
        kind, parent = tree.kinds[i - 1], tree.parents[i - 1]
        al, aw = joint_velocity(kind, ddq, tree.idx_v[i - 1])
        if parent != 0:
            pl, pw = motion_act_inv(kin.li_rot[i], kin.li_pos[i], *acc[parent])
            cl, cw = motion_cross_motion(kin.lin[i], kin.ang[i], *kin.vj[i])
            al, aw = pl + cl + al, pw + cw + aw
        acc.append((al, aw))
    return acc


def energies(numbers: list[JointNumbers], kin: Kinematics, gravity: ca.SX):
    """(kinetic, gravitational potential) energy, J (pin.computeKineticEnergy / computePotentialEnergy)."""
    kinetic, potential = 0, 0
    for i, jn in enumerate(numbers, start=1):
        twist = ca.vertcat(kin.lin[i], kin.ang[i])
        kinetic = kinetic + 0.5 * ca.dot(twist, spatial_inertia(jn.mass, jn.lever, jn.inertia) @ twist)
        com = kin.o_pos[i] + kin.o_rot[i] @ jn.lever
        potential = potential - jn.mass * ca.dot(gravity, com)
    return kinetic, potential


def com_acceleration(numbers: list[JointNumbers], kin: Kinematics, gravity: ca.SX, forces: dict) -> ca.SX:
    """Acceleration of the total CoM, world axes, by Newton's second law (MotorcyclePlant._com_acceleration).

    Gravity plus the external forces (``forces``: joint -> linear force in that joint's frame)
    over the total mass: the actuators, suspension and damper are internal and drop out, so no
    accelerations are needed (equal to pin.centerOfMass at ACCELERATION to rounding).
    """
    total = numbers[0].mass
    for jn in numbers[1:]:
        total = total + jn.mass
    force = ca.SX.zeros(3)
    for joint, f in forces.items():
        force = force + kin.o_rot[joint] @ f
    return gravity + force / total


def _exp3_terms(w: ca.SX):
    """(theta^2, sin(theta)/theta, (1 - cos theta)/theta^2, (theta - sin theta)/theta^3), Taylor near 0."""
    t2 = ca.dot(w, w)
    t = ca.sqrt(t2)
    small = t < SMALL_ANGLE_RAD
    a = ca.if_else(small, 1 - t2 / 6, ca.sin(t) / t)
    b = ca.if_else(small, 0.5 - t2 / 24, (1 - ca.cos(t)) / t2)
    c = ca.if_else(small, 1.0 / 6 - t2 / 120, (t - ca.sin(t)) / (t2 * t))
    return t2, a, b, c


def integrate(tree: Tree, q: ca.SX, dv: ca.SX) -> ca.SX:
    """The configuration q (+) dv (pin.integrate): free flyer by the SE(3) exponential, others added."""
    out = ca.SX(q)
    for kind, iq, iv in zip(tree.kinds, tree.idx_q, tree.idx_v):
        if kind != "free":
            out[iq] = q[iq] + dv[iv]
            continue
        x, y, z, w = q[iq + 3], q[iq + 4], q[iq + 5], q[iq + 6]
        vl, om = dv[iv:iv + 3], dv[iv + 3:iv + 6]
        t2, _, b, c = _exp3_terms(om)
        k = skew(om)
        step = vl + b * (k @ vl) + c * (k @ (k @ vl))        # V(omega) v
        out[iq:iq + 3] = q[iq:iq + 3] + quaternion_matrix(x, y, z, w) @ step
        half = 0.5 * ca.sqrt(t2)
        s = ca.if_else(half < 0.5 * SMALL_ANGLE_RAD, 0.5 - t2 / 48, ca.sin(half) / (2 * half))
        ex, ey, ez, ew = s * om[0], s * om[1], s * om[2], ca.cos(half)
        qx = w * ex + x * ew + y * ez - z * ey                # q (x) exp(omega / 2)
        qy = w * ey - x * ez + y * ew + z * ex
        qz = w * ez + x * ey - y * ex + z * ew
        qw = w * ew - x * ex - y * ey - z * ez
        scale = (3 - (qx * qx + qy * qy + qz * qz + qw * qw)) / 2   # first-order renormalisation
        out[iq + 3:iq + 7] = ca.vertcat(qx, qy, qz, qw) * scale
    return out
