"""The command of the closed-form law in one compiled call: u(x) and its running cost.

One home for what the Drake exit-time controller (:mod:`srhc_drake.systems.controller`), the held
white noise and the aerial batch simulator (:mod:`srhc_drake.engine.aerial`) evaluate at a state:
u = a ∇ log g (the exit-time optimal law of eq. (11), a = s² I) and ½ uᵀ a⁻¹ u (the incremental
cost after eq. (11)), both from :func:`srhc_drake.exitlaw.closed_form.control_params`.
"""

from __future__ import annotations

import numpy as np

from srhc_drake.core.geometry import dist
from srhc_drake.core.jit import kernel
from srhc_drake.exitlaw.closed_form import control_params

__all__ = ["closed_form_command"]


@kernel
def closed_form_command(x, params, bounded, inv_s2, cmd):
    """cmd = [u(x), ½ uᵀ a⁻¹ u] for a = s² I, in one call: u = s² (d log g/dr)(x − c)/r from
    ``exit_problem.control_params`` on ``ExitLaw.params`` (c_1..c_n, ε, R, s², variant code, M [, the
    law table of a time penalty]), and
    ½ uᵀ a⁻¹ u = ½ |u|²/s² (the incremental cost L(x, u) after eq. (11)); ``inv_s2`` = 1/s².

    Beyond the outer sphere (only while the integrator isolates the outer-exit event) the bounded
    law is continued radially by its value at r = R (1 − 10⁻¹²); the unbounded laws are NaN there.
    """
    n = x.shape[0]
    c = params[:n]
    R = params[n + 1]
    u = cmd[:n].reshape((1, n))
    dl = control_params(x.reshape((1, n)), 0, params, u)
    if dl != dl and bounded:
        y = np.empty((1, n))
        f = R * (1.0 - 1e-12) / dist(x, c)
        for k in range(n):
            y[0, k] = c[k] + (x[k] - c[k]) * f
        control_params(y, 0, params, u)
    e = 0.0
    for k in range(n):
        e += cmd[k] * cmd[k]
    cmd[n] = 0.5 * inv_s2 * e
