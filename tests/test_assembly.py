"""Incremental assembly of Monte Carlo studies (srhc_drake.analysis.studies.montecarlo: fsum, digest_chunk,
StudyAssembler; issue 7).

The assembly must give the same study, bit for bit, whatever the order in which the chunks
arrive, whether their segment values stay in memory or are spilled to files, and whether they
come as in-memory columns or as chunk files. Its sums are correctly rounded: :func:`fsum` must
equal ``math.fsum`` bit for bit, special values and errors included.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scenes import SMALL_SCENE

from srhc_drake.analysis.studies import chunk_store as cs
from srhc_drake.analysis.studies import montecarlo as mc
from srhc_drake.core.errors import InputError
from srhc_drake.planning.plan_selection import plan_scenario
from srhc_drake.scenario import scenario_from_yaml


# ------------------------------------------------------------------ fsum
def _cases():
    rng = np.random.default_rng(20261213)
    yield np.zeros(0)
    yield np.array([1e-16, 1.0, 1e16])  # half-even rounding across partials
    yield np.array([-0.0, -0.0])  # math.fsum gives +0.0
    yield np.array([5e-324, -5e-324, 5e-324])  # subnormals
    yield np.full(5000, 2.0**53 - 1)  # one exponent bin, carried every 1000 values
    yield np.concatenate([np.full(3001, 1.0 - 2.0**-53), [-3001.0]])
    for k in range(400):
        size = int(rng.integers(1, 4000 if k % 20 == 0 else 80))
        kind = k % 5
        if kind == 0:
            x = rng.normal(size=size)
        elif kind == 1:  # many orders of magnitude (down to subnormal, up to 2^900)
            x = np.ldexp(rng.normal(size=size), rng.integers(-1074, 900, size=size))
        elif kind == 2:  # near-total cancellation
            x = rng.normal(size=size)
            x = np.concatenate([x, -x[::-1], rng.normal(size=3) * 1e-20])
        elif kind == 3:  # small integers times powers of two: exact ties
            x = np.ldexp(rng.integers(-3, 4, size=size).astype(float), rng.integers(-60, 60, size))
        else:
            x = rng.choice([0.0, -0.0, 5e-324, 1.0, 2.0**53, -(2.0**53), 2.0**-53, 1e300], size)
        rng.shuffle(x)
        yield x
    yield rng.exponential(size=200_000)


def test_fsum_equals_math_fsum_bit_for_bit():
    n = 0
    for x in _cases():
        assert mc.fsum(x).hex() == math.fsum(x.tolist()).hex(), x[:8]
        n += 1
    assert n > 400


@pytest.mark.parametrize(
    "x",
    [
        [1.0, math.nan],
        [1.0, math.inf, 2.0],
        [-math.inf, 1.0],
        [2.0**950, -(2.0**950), 1.0],  # huge: left to math.fsum
        [1e308, 1e308, -1e308, 5.0],
    ],
)
def test_fsum_special_values_like_math_fsum(x):
    try:
        want = math.fsum(x)
    except (ValueError, OverflowError) as exc:
        with pytest.raises(type(exc)):
            mc.fsum(np.array(x))
    else:
        assert mc.fsum(np.array(x)).hex() == want.hex()


def test_fsum_errors_like_math_fsum():
    with pytest.raises(ValueError):
        mc.fsum(np.array([math.inf, -math.inf]))
    with pytest.raises(OverflowError):
        mc.fsum(np.array([1.7e308, 1.7e308]))


def test_exact_sum_of_parts_is_the_fsum_of_all():
    rng = np.random.default_rng(7)
    for special in (None, [math.inf], [2.0**960, -(2.0**960)]):
        parts = [np.ldexp(rng.normal(size=50), rng.integers(-60, 60, size=50)) for _ in range(7)]
        if special is not None:
            parts.insert(3, np.array(special))
        acc = mc.ExactSum()
        for p in parts:
            acc.add(p)
        want = math.fsum(np.concatenate(parts).tolist())
        assert acc.value().hex() == want.hex()


# ------------------------------------------------------------------ assembly
RUNS, FAN = 90, 20
SIZES = (1, 5, 13, 22, 17, 9, 23)  # sum 90: uneven chunks; the fan and the examples span several


@pytest.fixture(scope="module")
def chunks():
    sc = scenario_from_yaml(SMALL_SCENE)
    plan = plan_scenario(sc)
    ctx = mc.prepare_study(sc, plan, "bounded", runs=RUNS, seed=11, M=1.5, verdicts=True, fan=FAN)
    out, first = [], 0
    for c in SIZES:
        out.append(mc.compute_chunk(ctx, first, c)[0])
        first += c
    assert first == RUNS
    return ctx, out


def _stats(study) -> str:
    d = {k: v for k, v in study.to_dict().items() if k not in ("wall_seconds", "engine_seconds")}
    d["switch_states"] = [a.tolist() for a in study.samples["switch_states"]]
    return json.dumps(d, sort_keys=True)


def _assemble(ctx, digests, order, spill=None):
    with mc.StudyAssembler(ctx, spill_segments=spill) as asm:
        for j in order:
            asm.add(digests[j])
        spilled = asm.spill is not None
        return asm.finish(wall=0.0, engine_seconds=0.0), spilled


def test_arrival_order_and_spill_do_not_matter(chunks):
    ctx, cols = chunks
    digests = [mc.digest_chunk(ctx, c) for c in cols]
    ref, spilled = _assemble(ctx, digests, range(len(digests)))
    assert not spilled
    # the checks exercise what they should: outer exits, failed verdicts, a fan across chunks
    assert ref.outer_exits > 0 and ref.verdicts["all_hold"] <= RUNS - 5
    assert len(ref.verdicts["examples"]) == 5 and len(ref.samples["switch_states"]) == FAN
    assert ref.bounded["p_out_theory_total"] > 0
    want = _stats(ref)
    rng = np.random.default_rng(3)
    for spill in (None, 1, 60):  # memory; every chunk spilled; spilled part way
        for _ in range(3):
            order = rng.permutation(len(digests))
            study, spilled = _assemble(ctx, digests, order, spill)
            assert spilled == (spill is not None)
            assert _stats(study) == want, (spill, order)


def test_incremental_equals_batch_assembly_of_chunk_files(chunks, tmp_path):
    ctx, cols = chunks
    ref = mc.assemble_study(ctx, cols, wall=0.0, engine_seconds=0.0)
    paths = []
    for c in cols:
        p = tmp_path / f"chunk-{int(c['first']):012d}-{int(c['count']):09d}.npz"
        p.write_bytes(cs.encode_chunk(c))
        paths.append(p)
    shuffled = [paths[j] for j in (4, 0, 6, 2, 1, 5, 3)]
    from_files = mc.assemble_study(ctx, shuffled, wall=0.0, engine_seconds=0.0)
    assert _stats(from_files) == _stats(ref)
    # a digest read back from a chunk file equals the digest of the in-memory columns
    with np.load(paths[2]) as z:
        a = mc.digest_chunk(ctx, z)
    b = mc.digest_chunk(ctx, cs.decode_chunk(cs.encode_chunk(cols[2])))
    assert a.keys() == b.keys()
    for k in a:
        assert np.array_equal(np.asarray(a[k]), np.asarray(b[k])), k
    # and equals a study run in one go, in chunks of another size
    sc, plan = ctx.scenario, ctx.plan
    run = mc.run_study(sc, plan, "bounded", runs=RUNS, seed=11, M=1.5, chunk=31, fan=FAN)
    assert _stats(run) == _stats(ref)


def test_overlaps_and_gaps_are_refused(chunks):
    ctx, cols = chunks
    digests = [mc.digest_chunk(ctx, c) for c in cols]
    with mc.StudyAssembler(ctx) as asm:
        asm.add(digests[1])
        with pytest.raises(InputError, match="overlap") as e:
            asm.add(digests[1])
        assert e.value.field == "chunks"
        for d in digests[2:]:
            asm.add(d)
        with pytest.raises(InputError, match="cover") as e:
            asm.finish(wall=0.0, engine_seconds=0.0)
        assert e.value.field == "chunks"
    # a chunk reaching past the study is refused
    bad = dict(digests[-1], first=RUNS - 5)
    with mc.StudyAssembler(ctx) as asm, pytest.raises(InputError, match="not inside"):
        asm.add(bad)
