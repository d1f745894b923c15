"""Tests of the batch Monte Carlo engine (srhc_drake.engine.api).

Statistical tests use fixed seeds and a tolerance of 3 standard errors (SE from the sample);
the theory values come from srhc_drake.exitlaw.closed_form, which the engine's variant ``none`` does not
use at all and the controlled variants use only for the drift.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest

from srhc_drake.core.errors import InputError
from srhc_drake.core.geometry import radius_rtol
from srhc_drake.core.jit import kernel
from srhc_drake.core.markov import GOAL, INNER, TIMEOUT
from srhc_drake.core.rng import normal_stream, uniform_stream
from srhc_drake.engine.api import (
    BatchResult,
    StepControl,
    make_domain,
    simulate_batch,
    simulate_scenario,
)
from srhc_drake.engine.kernels import _below_exp
from srhc_drake.exitlaw import closed_form as ep

EPS, R = 0.25, 3.0
ONE = [make_domain([0.0, 0.0], R, EPS)]
CHAIN = [
    make_domain([1.0, 0.0], 1.5, 0.2),
    make_domain([2.0, 0.5], 1.5, 0.2),
    make_domain([2.5, 1.5], 1.6, 0.15),
]


def _se(p, n):
    return math.sqrt(max(p * (1 - p), 1.0 / n) / n)


# ------------------------------------------------------------------- RNG
def test_generator_streams_are_uniform_normal_and_distinct():
    u = uniform_stream(np.uint64(5), np.uint64(0), 200_000)
    assert 0 < u.min() and u.max() < 1
    assert abs(u.mean() - 0.5) < 3 * math.sqrt(1 / 12 / u.size)
    z = normal_stream(np.uint64(5), np.uint64(0), 200_000)
    assert abs(z.mean()) < 3 / math.sqrt(z.size)
    assert abs(z.var() - 1) < 3 * math.sqrt(2 / z.size)
    assert abs(np.mean(z**4) - 3) < 3 * math.sqrt(96 / z.size)
    # the ziggurat's wedges and tail: Kolmogorov–Smirnov, and the tail beyond its base r
    from scipy import stats

    assert stats.kstest(z, "norm").pvalue > 1e-3
    p_tail = 2 * stats.norm.sf(3.6541528853610088)
    f_tail = np.mean(np.abs(z) > 3.6541528853610088)
    assert abs(f_tail - p_tail) < 3 * math.sqrt(p_tail / z.size)
    # neighbouring paths and seeds give unrelated streams
    a = uniform_stream(np.uint64(5), np.uint64(1), 10_000)
    b = uniform_stream(np.uint64(6), np.uint64(0), 10_000)
    for other in (a, b):
        assert abs(np.corrcoef(u[:10_000], other)[0, 1]) < 3 / math.sqrt(10_000)


# -------------------------------------------------------- reproducibility
def _fields(res: BatchResult, rows=slice(None)):
    return {
        k: getattr(res, k)[rows]
        for k in BatchResult.__dataclass_fields__
        if isinstance(getattr(res, k), np.ndarray) and k not in ("centers", "R", "eps")
    }


def _same(a: dict, b: dict):
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def test_paths_depend_only_on_seed_and_index():
    kw = dict(seed=2**63 + 12345, variant="exact", t_max=50.0)
    full = simulate_batch(CHAIN, [0.0, 0.0], n_paths=40, **kw)
    a = simulate_batch(CHAIN, [0.0, 0.0], n_paths=13, **kw)
    b = simulate_batch(CHAIN, [0.0, 0.0], n_paths=27, first_path=13, **kw)
    _same(_fields(full), _fields(BatchResult.concatenate([a, b])))
    one = simulate_batch(CHAIN, [0.0, 0.0], n_paths=1, first_path=29, **kw)
    _same(_fields(full, slice(29, 30)), _fields(one))
    # the number of threads does not matter
    nt = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        serial = simulate_batch(CHAIN, [0.0, 0.0], n_paths=40, **kw)
    finally:
        numba.set_num_threads(nt)
    _same(_fields(full), _fields(serial))
    # another seed gives other paths
    other = simulate_batch(CHAIN, [0.0, 0.0], n_paths=40, **{**kw, "seed": 1})
    assert not np.array_equal(other.t_end, full.t_end)


def test_lanes_and_blocks_do_not_change_a_path():
    """The scalar kernel runs four paths side by side in blocks (their size follows the batch
    size and the threads): path i of a 1001-path batch equals path i run in batches of other
    sizes and offsets, and the general kernel's, with zero-dwell entries (x0 inside the first
    ε-ball) and time-outs among them."""
    kw = dict(seed=11, variant="exact", t_max=1.5)
    x0 = [1.1, 0.1]  # inside domain 0's ε-ball: its segment ends at once
    full = simulate_batch(CHAIN, x0, n_paths=1001, **kw)
    assert full.timeout.any() and full.goal.any()  # both endings among the lanes
    assert np.all(full.seg_t_exit[:, 0] == 0.0)  # the zero-dwell segment of every path
    parts = [
        simulate_batch(CHAIN, x0, n_paths=c, first_path=f, **kw)
        for f, c in ((0, 3), (3, 500), (503, 1), (504, 497))
    ]
    _same(_fields(full), _fields(BatchResult.concatenate(parts)))
    gen = simulate_batch(CHAIN, x0, n_paths=61, first_path=940, kernel="general", **kw)
    _same(_fields(full, slice(940, 1001)), _fields(gen))


@kernel
def _below_exp_reference(U, x):
    """The decision without the shortcut, compiled like the engine (the same ``math.exp``)."""
    return U < math.exp(-x)


#: two exponentials that are each faithful (error < 1 ulp, as glibc's and NumPy's SIMD ones are)
#: differ by at most 2 ulps; decisions are compared with an independent exp only beyond this margin
EXP_ULPS = 4


def test_bridge_test_without_exponential_decides_as_with_it():
    """_below_exp(U, x) is U < exp(−x): bit for bit against the same exp the engine compiles
    (also where the two sides are within an ulp), and against NumPy's exp wherever U is farther
    than EXP_ULPS ulps from it (NumPy's exp follows the host's SIMD code; its last bit may differ)."""
    rng = np.random.default_rng(3)
    x = np.concatenate([rng.uniform(0, 40, 20000), 10.0 ** rng.uniform(-17, 1, 20000)])
    e = np.array([math.exp(-v) for v in x])
    e_np = np.exp(-x)
    for U in (
        rng.uniform(0, 1, x.size),
        e,
        np.nextafter(e, 0),
        np.nextafter(e, 1),
        e * (1 + 1e-12),
        e * (1 - 1e-13),
        e_np,
        np.nextafter(e_np, 1),
    ):
        U = np.clip(U, 1e-300, 1 - 1e-16)
        got = np.array([_below_exp(float(u), float(v)) for u, v in zip(U, x)])
        ref = np.array([_below_exp_reference(float(u), float(v)) for u, v in zip(U, x)])
        np.testing.assert_array_equal(got, ref)
        far = np.abs(U - e_np) > EXP_ULPS * np.spacing(e_np)
        np.testing.assert_array_equal(got[far], (U < e_np)[far])


def test_concatenate_rejects_gaps():
    a = simulate_batch(ONE, [1.0, 0.0], n_paths=3, seed=1)
    b = simulate_batch(ONE, [1.0, 0.0], n_paths=3, seed=1, first_path=4)
    with pytest.raises(InputError, match="parts"):
        BatchResult.concatenate([a, b])


# ------------------------------------------------------------ statistics
def test_exact_law_never_exits_outer_and_matches_fleming():
    """10^4 paths started close to the outer sphere (r0 = 2.5, R = 3): no outer exit, and
    E[∫ ½ uᵀa⁻¹u dt] = −log g(x0) within 3 SE (plain estimator and martingale control variate)."""
    x0 = np.array([2.5, 0.0])
    res = simulate_batch(ONE, x0, n_paths=10_000, seed=11, variant="exact")
    assert res.outer.sum() == 0
    assert res.goal.all()
    I = float(ep.cost_to_go(x0, [0, 0], EPS, R))
    e = res.seg_energy[:, 0]
    assert abs(e.mean() - I) <= 3 * e.std(ddof=1) / math.sqrt(e.size)
    cv = e + res.seg_martingale[:, 0]
    assert cv.std() < 0.3 * e.std()  # the control variate works ...
    assert abs(cv.mean() - I) <= 3 * cv.std(ddof=1) / math.sqrt(cv.size)  # ... and is unbiased
    # every path ends on the inner sphere, r_max stays inside the domain
    r_end = np.linalg.norm(res.seg_x_exit[:, 0], axis=1)
    np.testing.assert_allclose(r_end, EPS, rtol=1e-12)
    assert np.all(res.seg_r_max[:, 0] < R)


@pytest.mark.parametrize("n", [2, 3])
@pytest.mark.parametrize("ratio", [1e-2, 1e-4, 1e-6])
def test_energy_is_unbiased_at_small_eps_over_R(n, ratio):
    """E[∫ ½ uᵀa⁻¹u dt] = −log g(x0) (Fleming, paper (11)) for the exact law on one annulus
    (R = 1, r0 = 0.5, 2·10⁴ paths) at ε/R = 10⁻², 10⁻⁴, 10⁻⁶, within 3 SE, and the per-path
    energy keeps the spread of a finite-variance estimator (sample std < 10; 2–6 measured). The
    trapezoid rule with the rate on the ε-sphere across the partial last step gave 2.87 ± 0.05
    against 2.59 at 10⁻⁴ and single paths of 10⁶ at 10⁻⁶ (a sample std in the thousands, which
    also made 3 SE meaningless). In 3-D the default step leaves an interior discretization bias
    of about +1 % at ε/R ≤ 10⁻⁴ (z = 2.9 and 5.9 at 10⁻⁴ and 10⁻⁶, set by c_drift: it vanishes
    at c_drift = 0.025), unrelated to the last step, so 3-D runs with c_drift = 0.025."""
    c, x0 = np.zeros(n), np.zeros(n)
    x0[0] = 0.5
    step = StepControl(c_drift=0.025) if n == 3 else None
    res = simulate_batch(
        [make_domain(c, 1.0, ratio)], x0, n_paths=20_000, seed=11, variant="exact", step=step
    )
    assert res.goal.all()
    e = res.seg_energy[:, 0]
    I = float(ep.cost_to_go(x0, c, ratio, 1.0))
    assert e.std(ddof=1) < 10.0, (e.std(ddof=1), e.max())
    assert abs(e.mean() - I) <= 3 * e.std(ddof=1) / math.sqrt(e.size), (e.mean(), I)


@pytest.mark.parametrize("n, r0", [(2, 1.0), (3, 0.6)])
def test_uncontrolled_inner_exit_frequency_is_g(n, r0):
    c = np.zeros(n)
    x0 = np.zeros(n)
    x0[-1] = r0
    res = simulate_batch(
        [make_domain(c, R, EPS)], x0, n_paths=8000, seed=3 + n, variant="none", t_max=500.0
    )
    assert res.timeout.sum() == 0
    p = res.goal.mean()
    g = float(ep.hitting_probability(x0, c, EPS, R))
    assert abs(p - g) <= 3 * _se(p, res.n_paths)
    assert np.all(res.seg_energy[:, 0] == 0.0)
    # the exit state is on the sphere the path left through
    r_end = np.linalg.norm(res.seg_x_exit[:, 0], axis=1)
    np.testing.assert_allclose(r_end, np.where(res.goal, EPS, R), rtol=1e-12)


def test_bounded_outer_exit_frequency_matches_formula():
    x0 = np.array([0.0, 1.0])
    res = simulate_batch(ONE, x0, n_paths=8000, seed=21, variant="bounded", M=2.0)
    p = res.outer.mean()
    th = float(ep.bounded_outer_exit_probability(x0, [0, 0], EPS, R, 2.0))
    assert abs(p - th) <= 3 * _se(p, res.n_paths)
    assert np.all(np.isfinite(res.seg_energy[:, 0]))


def test_general_sigma_uncontrolled_with_drift_runs_and_counts_steps():
    """Anisotropic σ (2 × 3) with a linear drift: the none variant accepts it, closed forms refuse."""
    sig = np.array([[1.0, 0.2, 0.0], [0.0, 0.5, 0.3]])
    res = simulate_batch(
        ONE,
        [1.0, 0.0],
        n_paths=200,
        seed=4,
        variant="none",
        sigma=sig,
        drift=(np.array([[-0.1, 0.0], [0.0, -0.1]]), np.array([0.2, 0.0])),
    )
    assert np.all(res.termination != 2) and np.all(res.n_steps > 0)
    with pytest.raises(InputError, match="sigma"):
        simulate_batch(ONE, [1.0, 0.0], n_paths=2, seed=0, variant="exact", sigma=sig)


# ------------------------------------------------------------ termination
def test_timeouts_are_reported():
    res = simulate_batch(ONE, [1.5, 0.0], n_paths=50, seed=0, variant="exact", t_max=0.05)
    assert np.all(res.timeout)
    assert np.all(res.seg_exit[:, 0] == 2)
    np.testing.assert_array_equal(res.t_end, 0.05)
    ms = res.markov_string(0)
    assert ms.termination == TIMEOUT and ms.segments[-1].exit == TIMEOUT
    assert math.isnan(ms.arrival_time)


def test_markov_strings_are_consistent():
    res = simulate_batch(
        CHAIN,
        [0.0, 0.0],
        n_paths=300,
        seed=9,
        variant="exact",
        obstacles=(np.array([[5.0, 5.0]]), np.array([0.5])),
        workspace=([0.0, 0.0], 20.0),
    )
    assert np.all(res.goal)
    for i in range(res.n_paths):
        ms = res.markov_string(i)
        assert ms.termination == GOAL
        segs = ms.segments
        assert [s.domain for s in segs] == list(range(len(CHAIN)))
        assert segs[0].t_entry == 0.0
        np.testing.assert_array_equal(segs[0].x_entry, [0.0, 0.0])
        for a, b in zip(segs[:-1], segs[1:]):
            assert a.exit == INNER
            assert a.t_exit == b.t_entry
            np.testing.assert_array_equal(a.x_exit, b.x_entry)
            assert a.t_exit >= a.t_entry
        last = segs[-1]
        assert last.exit == INNER
        assert math.isclose(np.linalg.norm(last.x_exit - CHAIN[-1].center), CHAIN[-1].eps)
        assert ms.arrival_time == last.t_exit == res.t_end[i]
        assert math.isclose(ms.energy, res.energy[i])
        # r_max is the kernel's own ‖x − c‖; another evaluation agrees to radius_rtol(n)
        for s in segs:
            r_entry = np.linalg.norm(s.x_entry - s.center)
            assert r_entry <= s.r_max * (1 + radius_rtol(s.x_entry.size)) and s.r_max < s.R
    # measured clearance vs the bound from r_max (the bound is a lower bound)
    oc, orad = np.array([[5.0, 5.0]]), np.array([0.5])
    bound = res.clearance_bound(oc, orad)
    bound_R = res.clearance_bound(oc, orad, use_R=True)
    obst = np.array([res.seg_x_exit[i, : res.n_segments[i]] for i in range(res.n_paths)])
    d_exit = (np.linalg.norm(obst - oc[0], axis=-1) - orad[0]).min(axis=1)
    assert np.all(bound_R <= bound) and np.all(bound <= d_exit + 1e-12)
    assert np.all(res.min_clearance >= bound - 1e-12)  # every grid point is within r_max
    assert np.all(res.min_clearance <= d_exit + 1e-12)  # the exit states are grid points too


def test_balls_already_inside_are_passed_at_once():
    """x0 inside the ε-balls of the first two domains: two zero-dwell segments, then domain 2."""
    doms = [
        make_domain([0, 0], 2.0, 0.5),
        make_domain([0.1, 0], 2.0, 0.4),
        make_domain([1, 0], 2, 0.2),
    ]
    res = simulate_batch(doms, [0.05, 0.0], n_paths=5, seed=0)
    ms = res.markov_string(0)
    assert [s.domain for s in ms.segments] == [0, 1, 2]
    assert ms.segments[0].dwell == 0.0 and ms.segments[1].dwell == 0.0
    assert ms.segments[2].dwell > 0.0 and ms.termination == GOAL


# ------------------------------------------------------------ validation
@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(domains=[]), "domains"),
        (dict(domains=[object()]), "domains[0]"),
        (dict(domains=[make_domain([0, 0], 1.0, 2.0)]), "domains[0].eps"),
        (dict(domains=[make_domain([0, 0], -1.0, 0.1)]), "domains[0].R"),
        (dict(x0=[1.0, 0.0, 0.0]), "x0"),
        (dict(x0=[np.nan, 0.0]), "x0"),
        (dict(n_paths=0), "n_paths"),
        (dict(n_paths=2.5), "n_paths"),
        (dict(seed=-1), "seed"),
        (dict(first_path=-3), "first_path"),
        (dict(variant="optimal"), "variant"),
        (dict(variant="bounded"), "M"),
        (dict(variant="bounded", M=-1.0), "M"),
        (dict(t_max=0.0), "t_max"),
        (dict(dt_max=math.inf), "dt_max"),
        (dict(s=-1.0), "s"),
        (dict(s=1.0, sigma=np.eye(2)), "sigma"),
        (dict(sigma=np.zeros((2, 2))), "sigma"),
        (dict(drift=(np.eye(3), None)), "drift"),
        (dict(obstacles=(np.zeros((2, 2)), np.ones(3))), "obstacles"),
        (dict(step=StepControl(c_diff=0.0)), "step.c_diff"),
        (dict(step=StepControl(scheme="rk4")), "step.scheme"),
    ],
)
def test_arguments_are_validated(kwargs, field):
    args = dict(domains=ONE, x0=[1.0, 0.0], n_paths=2, seed=0)
    args.update(kwargs)
    doms, x0 = args.pop("domains"), args.pop("x0")
    with pytest.raises(InputError) as info:
        simulate_batch(doms, x0, **args)
    assert info.value.field == field


def test_markov_string_index_is_validated():
    res = simulate_batch(ONE, [1.0, 0.0], n_paths=2, seed=0)
    with pytest.raises(InputError, match="i"):
        res.markov_string(2)


# ------------------------------------------------------------ scenarios
def test_simulate_scenario_paper_fig2_reaches_goal_without_collision():
    from srhc_drake.scenario import load_scenario

    sc = load_scenario("paper_fig2")
    from srhc_drake.planning.plan_selection import plan_scenario

    plan = plan_scenario(sc)
    res = simulate_scenario(sc, plan, 200, seed=0)
    assert np.all(res.goal)
    assert np.all(res.min_clearance > 0)
    assert np.all(res.n_segments >= len(plan.domains) - 1)
    with pytest.raises(InputError, match="controller.variant"):
        simulate_scenario(sc, plan, 2, seed=0, variant="magic")


def test_numerical_variant_matches_closed_form_energy():
    """b = 0, σ = I: the tabulated law (numerical_exit) must reproduce Fleming's I like the exact one."""
    x0 = np.array([1.0, 0.0])
    res = simulate_batch(ONE, x0, n_paths=3000, seed=5, variant="numerical", grid=(49, 64))
    assert res.outer.sum() == 0 and res.goal.all()
    I = float(ep.cost_to_go(x0, [0, 0], EPS, R))
    e = res.seg_energy[:, 0]
    assert abs(e.mean() - I) <= 3 * e.std(ddof=1) / math.sqrt(e.size)


# ------------------------------------------------- scalar kernel (n = 2, 3)
C3 = [make_domain([1.0, 0.0, 0.2], 1.5, 0.2), make_domain([2.0, 0.5, 0.0], 1.5, 0.2)]


@pytest.mark.parametrize(
    "doms, x0, kw",
    [
        (
            CHAIN,
            [0.0, 0.0],
            dict(
                variant="exact",
                s=0.7,
                obstacles=(np.array([[1.5, 1.0], [0.5, -0.5]]), np.array([0.1, 0.2])),
                workspace=([0, 0], 20.0),
            ),
        ),
        (CHAIN, [0.0, 0.0], dict(variant="bounded", M=3.0)),
        (CHAIN, [0.0, 0.0], dict(variant="paper")),
        (
            CHAIN,
            [0.0, 0.0],
            dict(
                variant="none",
                t_max=5.0,
                sigma=[[0.8, 0.3], [-0.3, 0.8]],
                drift=(np.array([[-0.1, 0.05], [0.0, -0.1]]), [0.3, 0.1]),
            ),
        ),
        (C3, [0.0, 0.0, 0.0], dict(variant="exact")),
        (C3, [0.0, 0.0, 0.0], dict(variant="bounded", M=2.0, step=StepControl(scheme="euler"))),
    ],
)
def test_scalar_kernel_gives_the_general_kernels_paths_bit_for_bit(doms, x0, kw):
    """The n = 2, 3 scalar kernel repeats the general kernel's arithmetic operation for operation."""
    fast = simulate_batch(doms, x0, n_paths=150, seed=7, **kw)
    gen = simulate_batch(doms, x0, n_paths=150, seed=7, kernel="general", **kw)
    _same(_fields(fast), _fields(gen))
    assert fast.n_steps.sum() > 150 * 10  # the runs did something
    with pytest.raises(InputError, match="kernel"):
        simulate_batch(doms, x0, n_paths=2, seed=0, kernel="fast")
