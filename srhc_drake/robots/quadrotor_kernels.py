"""The quadrotor's formulas as numba kernels: one home for the Drake plant, its inner loop and the
batch simulator (:mod:`srhc_drake.engine.aerial`).

Dynamics (Drake's ``QuadrotorPlant`` plus a world-frame wind acceleration a_w, docs/robots.md §2):
state s = (p, rpy, ṗ, rpẏ) ∈ R¹², rotor commands u ∈ R⁴,

    F_B = (0, 0, k_F Σ u_i),     τ_B = (L k_F (u₂ − u₄), L k_F (u₃ − u₁), k_M (u₁ − u₂ + u₃ − u₄)),
    p̈ = R(rpy) F_B / m − (0, 0, g) + a_w,
    ω_W = N(rpy) rpẏ,   ω_B = Rᵀ ω_W,   α_B = I⁻¹ (τ_B − ω_B × I ω_B),
    rpÿ = N(rpy)⁻¹ (R α_B − Ṅ rpẏ),

with R = R_z(y) R_y(p) R_x(r) (Drake's ``RollPitchYaw``) and N the map from rpy rates to the
world-frame angular velocity,

    N = [[c_y c_p, −s_y, 0], [s_y c_p, c_y, 0], [−s_p, 0, 1]]     (singular at p = ±π/2).

``tests/test_quadrotor.py`` checks :func:`quadrotor_derivatives` against ``QuadrotorPlant``'s
derivatives at random states (to 10⁻¹⁰).

Inner loop (:func:`velocity_loop`): the LQR gain K of the plant linearized at hover, with the
position error left out, tracking a commanded centre-of-mass velocity v_c,

    v̂_c = v_c · min(1, v_max/‖v_c‖),   e = s − (p, 0, v̂_c, 0),   e_v ← e_v · min(1, e_max/‖e_v‖),
    rotors = clip(u_hover − K e, 0, u_max),

where the velocity error is saturated at e_max (the tilt limit: the LQR's attitude response is
proportional to the velocity error, so without it a large jump of the command, e.g. at a recovery
replan, tilts the vehicle past 90° and it falls; e_max = ∞ is the loop without the limit) and the
command at the speed limit v_max (the vehicle's momentum: with the tilt limit its deceleration is
at most g tan θ_max, so its stopping distance grows like v²; v_max = ∞: no limit).

Parameters travel in one array ``prm`` (:func:`pack_params`): m, g, L, k_F, k_M, I (9, row-major),
I⁻¹ (9).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from srhc_drake.core.jit import kernel

__all__ = [
    "N_PARAMS",
    "pack_params",
    "quadrotor_derivatives",
    "tilt_cosine",
    "velocity_loop",
]

N_PARAMS = 23


def pack_params(
    m: float, g: float, L: float, kF: float, kM: float, inertia: npt.ArrayLike
) -> np.ndarray:
    """The ``prm`` array of the kernels: (m, g, L, k_F, k_M, I row-major, I⁻¹ row-major)."""
    inertia = np.asarray(inertia, dtype=float).reshape(3, 3)
    return np.concatenate(
        [[m, g, L, kF, kM], inertia.ravel(), np.linalg.inv(inertia).ravel()]
    ).astype(float)


@kernel(inline=True)
def tilt_cosine(s):
    """cos of the angle between the body z axis and the world z axis: R₂₂ = cos p cos r."""
    return math.cos(s[4]) * math.cos(s[3])


@kernel(inline=True)
def quadrotor_derivatives(s, u, a_w, prm, out):
    """Write ṡ (module docstring) into ``out`` for state s (12), rotor commands u (4), wind
    acceleration a_w (3, world frame) and parameters ``prm`` (:func:`pack_params`)."""
    m, g, L, kF, kM = prm[0], prm[1], prm[2], prm[3], prm[4]
    cr, sr = math.cos(s[3]), math.sin(s[3])
    cp, sp = math.cos(s[4]), math.sin(s[4])
    cy, sy = math.cos(s[5]), math.sin(s[5])
    # R = Rz(y) Ry(p) Rx(r)
    R00, R01, R02 = cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr
    R10, R11, R12 = sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr
    R20, R21, R22 = -sp, cp * sr, cp * cr
    F = kF * (u[0] + u[1] + u[2] + u[3])
    tx = L * kF * (u[1] - u[3])
    ty = L * kF * (u[2] - u[0])
    tz = kM * (u[0] - u[1] + u[2] - u[3])
    dr, dp, dy = s[9], s[10], s[11]
    # world angular velocity ω_W = N rpẏ, body ω_B = Rᵀ ω_W
    wx = cy * cp * dr - sy * dp
    wy = sy * cp * dr + cy * dp
    wz = dy - sp * dr
    bx = R00 * wx + R10 * wy + R20 * wz
    by = R01 * wx + R11 * wy + R21 * wz
    bz = R02 * wx + R12 * wy + R22 * wz
    # I ω_B and α_B = I⁻¹ (τ − ω_B × I ω_B)
    Ix = prm[5] * bx + prm[6] * by + prm[7] * bz
    Iy = prm[8] * bx + prm[9] * by + prm[10] * bz
    Iz = prm[11] * bx + prm[12] * by + prm[13] * bz
    qx = tx - (by * Iz - bz * Iy)
    qy = ty - (bz * Ix - bx * Iz)
    qz = tz - (bx * Iy - by * Ix)
    ax = prm[14] * qx + prm[15] * qy + prm[16] * qz
    ay = prm[17] * qx + prm[18] * qy + prm[19] * qz
    az = prm[20] * qx + prm[21] * qy + prm[22] * qz
    # α_W = R α_B; rpÿ = N⁻¹ (α_W − Ṅ rpẏ)
    gx = R00 * ax + R01 * ay + R02 * az
    gy = R10 * ax + R11 * ay + R12 * az
    gz = R20 * ax + R21 * ay + R22 * az
    gx -= (-sy * dy * cp - cy * sp * dp) * dr - cy * dy * dp
    gy -= (cy * dy * cp - sy * sp * dp) * dr - sy * dy * dp
    gz -= -cp * dp * dr
    ddr = (cy * gx + sy * gy) / cp
    ddp = -sy * gx + cy * gy
    ddy = gz + sp * ddr
    for k in range(6):
        out[k] = s[k + 6]
    out[6] = R02 * F / m + a_w[0]
    out[7] = R12 * F / m + a_w[1]
    out[8] = R22 * F / m - g + a_w[2]
    out[9] = ddr
    out[10] = ddp
    out[11] = ddy


@kernel(inline=True)
def velocity_loop(s, v_c, K, u_hover, u_max, e_max, v_max, out):
    """rotors = clip(u_hover − K e, 0, u_max) with e = s − (p, 0, v̂_c, 0), the command saturated
    at the speed limit, v̂_c = v_c min(1, v_max/‖v_c‖), and the velocity error saturated at e_max
    (module docstring), written into ``out`` (4)."""
    nc = math.sqrt(v_c[0] * v_c[0] + v_c[1] * v_c[1] + v_c[2] * v_c[2])
    fc = 1.0
    if nc > v_max:
        fc = v_max / nc
    ex = s[6] - fc * v_c[0]
    ey = s[7] - fc * v_c[1]
    ez = s[8] - fc * v_c[2]
    nv = math.sqrt(ex * ex + ey * ey + ez * ez)
    f = 1.0
    if nv > e_max:
        f = e_max / nv
    ex *= f
    ey *= f
    ez *= f
    for i in range(4):
        acc = u_hover
        for j in range(3, 6):
            acc -= K[i, j] * s[j]
        acc -= K[i, 6] * ex + K[i, 7] * ey + K[i, 8] * ez
        for j in range(9, 12):
            acc -= K[i, j] * s[j]
        out[i] = min(max(acc, 0.0), u_max)
