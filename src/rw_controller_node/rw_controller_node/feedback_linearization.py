"""Feedback-linearising roll law of the reaction-wheel pendulum (paper eqs. 3-15).

States (paper eq. 4): x1 roll (rad), x2 roll rate (rad/s), x3 wheel speed relative to the
body (rad/s). Output h = M x2 + I_w x3 (eq. 8) with M = I_b + I_w + (m_b + m_w) l^2, the
total angular momentum about the pivot; its derivatives give the sigma chain (eqs. 11-12)
closed by u = -k sigma (eq. 14) and tau = (u - L_f^3 h) / (L_g L_f^2 h) (eq. 13).

Differences from the paper (docs/derivation.md): L_g L_f^2 h = -I_w m l g cos(x1) / DetD
(the paper prints +); the law takes a roll offset (moving reference, eq. 20: x1 -> x1 - ref)
and an effective gravity (gain scheduling, g -> g sqrt(1 + (U r / g)^2)); near
|x1 - ref| = pi/2 the divisor is saturated at ``min_cos`` and the result is flagged.
Roll has the same sign in REP-103 and in the paper's SAE axes, so nothing is converted here.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from rw_description.pendulum_model import PendulumModel

CONJUGATE_TOL = 1e-9   # relative tolerance for matching a complex pole with its conjugate
BISECTION_STEPS = 20   # halvings of the pole scale under saturation (2^-20 of its range)


class PoleError(ValueError):
    """A requested pole set that cannot be placed by u = -k sigma."""


def gains_from_poles(poles: Sequence[complex]) -> tuple[float, float, float]:
    """Gains k = (k1, k2, k3) placing the chain (12) with u = -k sigma at ``poles`` (1/s).

    The closed chain has the characteristic polynomial s^3 + k3 s^2 + k2 s + k1, so k are
    the coefficients of prod(s - p). Refuses (PoleError) a wrong count, non-finite or
    non-negative real parts, and complex poles without their conjugate.
    """
    p = np.asarray(list(poles), dtype=complex)
    if p.shape != (3,):
        raise PoleError(f"need exactly 3 closed-loop poles for the sigma chain, got {len(p)}: {list(p)}")
    if not np.all(np.isfinite(p)):
        raise PoleError(f"poles must be finite, got {list(p)}")
    if np.any(p.real >= 0.0):
        raise PoleError(f"every pole must have a negative real part (stable), got {list(p)}")
    scale = max(1.0, float(np.max(np.abs(p))))
    for pole in p:
        if np.min(np.abs(p - np.conj(pole))) > CONJUGATE_TOL * scale:
            raise PoleError(f"pole {pole} has no complex conjugate in {list(p)}: the gains would not be real")
    coeffs = np.real(np.poly(p))          # [1, k3, k2, k1]
    return float(coeffs[3]), float(coeffs[2]), float(coeffs[1])


def chain_poles(gains: Sequence[float]) -> np.ndarray:
    """Poles (1/s) of the chain (12) closed by u = -k sigma: roots of s^3 + k3 s^2 + k2 s + k1."""
    k1, k2, k3 = gains
    return np.roots([1.0, k3, k2, k1])


@dataclass(frozen=True)
class LawOutput:
    """One evaluation of the law: torque (N m), sigma (N m s, N m, N m/s), u (N m/s^2)."""

    torque_n_m: float
    sigma: tuple[float, float, float]
    virtual_input: float
    lf3h: float            # L_f^3 h, N m/s^2
    lglf2h: float          # L_g L_f^2 h as used (saturated near pi/2), 1/s^2 per N m
    singular: bool         # the divisor was saturated


def sigma_coordinates(model: PendulumModel, roll_rad: float, roll_rate_rad_s: float,
                      wheel_speed_rad_s: float, roll_offset_rad: float = 0.0,
                      gravity_m_s2: float | None = None,
                      roll_rate_offset_rad_s: float = 0.0) -> tuple[float, float, float]:
    """Sigma of eq. (11) with x1 -> x1 - roll_offset (eq. 20), g -> gravity_m_s2.

    ``roll_rate_offset_rad_s`` (tracking form, docs/throw.md): x2 -> x2 - ref', so that a
    moving reference is followed without the wheel carrying the body's roll momentum.
    """
    mlg = model.gravity_moment_n_m(gravity_m_s2)
    x1 = roll_rad - roll_offset_rad
    x2 = roll_rate_rad_s - roll_rate_offset_rad_s
    return (model.pivot_inertia_kg_m2 * x2 + model.wheel_inertia_kg_m2 * wheel_speed_rad_s,
            mlg * math.sin(x1),
            mlg * math.cos(x1) * x2)


def lie_derivatives(model: PendulumModel, roll_rad: float, roll_rate_rad_s: float,
                    roll_offset_rad: float = 0.0, gravity_m_s2: float | None = None) -> tuple[float, float]:
    """(L_f^3 h, L_g L_f^2 h) of eq. (10), with L_g L_f^2 h = -I_w m l g cos(x1) / DetD (sign corrected)."""
    mlg = model.gravity_moment_n_m(gravity_m_s2)
    x1 = roll_rad - roll_offset_rad
    s, c = math.sin(x1), math.cos(x1)
    ratio = model.wheel_inertia_kg_m2 / model.det_d
    lf3h = -mlg * s * roll_rate_rad_s ** 2 + mlg ** 2 * ratio * c * s
    return lf3h, -ratio * mlg * c


def control_torque(model: PendulumModel, gains: Sequence[float], roll_rad: float,
                   roll_rate_rad_s: float, wheel_speed_rad_s: float, roll_offset_rad: float = 0.0,
                   gravity_m_s2: float | None = None, min_cos: float = 0.05,
                   roll_rate_offset_rad_s: float = 0.0, roll_accel_offset_rad_s2: float = 0.0) -> LawOutput:
    """Wheel torque (N m, on the wheel about +x) of eqs. (13)-(14).

    ``min_cos`` in (0, 1): where cos(x1 - offset) < min_cos (near or past pi/2) the divisor
    L_g L_f^2 h is evaluated at cos = min_cos instead, so the torque stays finite and keeps
    the sign of the upright branch, and ``singular`` is set (FAULT_SINGULAR).
    Tracking form (both offsets zero gives the paper's law): x2 -> x2 - ref' and the
    reference's acceleration ref'' fed forward, u - L_f^3 h + m l g cos(x1 - ref) ref''.
    """
    sigma = sigma_coordinates(model, roll_rad, roll_rate_rad_s, wheel_speed_rad_s, roll_offset_rad,
                              gravity_m_s2, roll_rate_offset_rad_s)
    lf3h, lglf2h = lie_derivatives(model, roll_rad, roll_rate_rad_s - roll_rate_offset_rad_s,
                                   roll_offset_rad, gravity_m_s2)
    cos_x1 = math.cos(roll_rad - roll_offset_rad)
    lf3h -= model.gravity_moment_n_m(gravity_m_s2) * cos_x1 * roll_accel_offset_rad_s2
    u = -sum(k * s for k, s in zip(gains, sigma))
    singular = not cos_x1 >= min_cos
    if singular:
        lglf2h = -model.wheel_inertia_kg_m2 / model.det_d * model.gravity_moment_n_m(gravity_m_s2) * min_cos
    return LawOutput(torque_n_m=(u - lf3h) / lglf2h, sigma=sigma, virtual_input=u, lf3h=lf3h,
                     lglf2h=lglf2h, singular=singular)


def steady_state(model: PendulumModel, gains: Sequence[float],
                 lateral_acceleration_m_s2: float) -> tuple[float, float]:
    """Closed-form equilibrium (roll rad, wheel speed rad/s) under a constant lateral acceleration.

    The plant rests where m l (g sin x1 + a cos x1) = 0, x1 = -atan(a / g); tau = 0 there,
    so u = L_f^3 h with x2 = 0, i.e. -k1 I_w x3 - k2 m l g sin x1 = (m l g)^2 (I_w / DetD)
    cos x1 sin x1, giving x3 = -m l g sin x1 (k2 + m l g (I_w / DetD) cos x1) / (k1 I_w)
    (docs/derivation.md; replaces the paper's eq. 16).
    """
    k1, k2, _ = gains
    roll = -math.atan2(lateral_acceleration_m_s2, model.gravity_m_s2)
    mlg = model.gravity_moment_n_m()
    i_w = model.wheel_inertia_kg_m2
    wheel = -mlg * math.sin(roll) * (k2 + mlg * i_w / model.det_d * math.cos(roll)) / (k1 * i_w)
    return roll, wheel


def scaled_gains(gains: Sequence[float], scale: float) -> tuple[float, float, float]:
    """Gains of the poles multiplied by ``scale`` (time scaling): k_i -> scale^(4-i) k_i."""
    k1, k2, k3 = gains
    return k1 * scale ** 3, k2 * scale ** 2, k3 * scale


def pole_scale_within(torque_at: Callable[[float], float], limit_n_m: float, min_scale: float,
                      iterations: int = BISECTION_STEPS) -> float:
    """Largest pole scale in [min_scale, 1] whose torque |torque_at(scale)| <= limit_n_m (bisection).

    Under saturation the chain is slowed instead of clipped: the closed loop keeps the
    shape of its pole pattern at a lower bandwidth, so the law's torque stays consistent
    with the state (docs/throw.md). Returns 1 when no scaling is needed, min_scale when
    even that does not fit (the actuator limits then clip).
    """
    if abs(torque_at(1.0)) <= limit_n_m:
        return 1.0
    if abs(torque_at(min_scale)) > limit_n_m:
        return min_scale
    lo, hi = min_scale, 1.0
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if abs(torque_at(mid)) <= limit_n_m else (lo, mid)
    return lo
