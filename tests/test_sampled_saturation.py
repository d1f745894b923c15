"""The sampled command saturates on its size, not on the square of it (issue 24): at the penalty
cap M = M_CAP the bounded law at r = R is s²|g'|/(g + κ) with g + κ ≈ 1e-304, whose square
overflows; the command there must be the pull of size u_max toward the centre, not 0."""

import numpy as np
import pytest

from srhc_drake.sampled.commands import M_CAP, sampled_control_point


@pytest.mark.parametrize("n", [2, 3])
def test_cap_penalty_at_the_outer_sphere_pulls_at_u_max(n):
    c = np.full(n, 0.25)
    eps, R, u_max = 0.1, 1.0, 10.0
    p = np.array([*c, eps, R, 0.01, M_CAP, u_max, R + 0.3])
    e = np.zeros(n)
    e[0] = 1.0
    for r in (R, np.nextafter(R, 0.0)):
        u = np.empty(n)
        code = sampled_control_point(c + r * e, p, u)
        assert code == 0
        assert np.linalg.norm(u) == pytest.approx(u_max, rel=1e-12)
        assert u[0] < 0 and np.all(u[1:] == 0)  # toward the centre


def test_unsaturated_command_is_the_law():
    """Away from R the law is far below u_max and untouched by the projection."""
    n = 2
    p = np.array([0.0, 0.0, 0.1, 1.0, 0.01, M_CAP, 10.0, 1.3])
    u = np.empty(n)
    sampled_control_point(np.array([0.5, 0.0]), p, u)
    # exact law (κ ≈ 0): u = s² (1/(r log(R/r)))·(−e)
    assert u[0] == pytest.approx(-0.01 / (0.5 * np.log(2.0)), rel=1e-12)
    assert u[1] == 0.0
