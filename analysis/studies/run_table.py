"""The per-run table of a Monte Carlo study (``srhc montecarlo … --table PATH``): one row per run,
written as CSV or Parquet by pyarrow, chosen by the file's extension.

Columns (:data:`COLUMNS`): ``variant`` (the controller's label, ``bounded(M=5)`` for the bounded
law), ``run`` (the run's index i), ``seed`` (the noise: batch run i is path i of the stream
``seed``; Drake run i is seeded with ``seed + i``, given here), ``termination`` (``goal``,
``outer`` or ``timeout``), ``reached_goal``, ``arrival_time`` (the end time of a run that reached
the goal, empty otherwise), ``t_end``, ``energy`` (∫ ½ uᵀ a⁻¹ u dt), ``collided`` (measured
clearance ≤ 0), ``min_clearance``, ``domains_passed`` (switches: inner exits), ``recoveries``
and ``outer_exits``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from srhc_drake.core.errors import InputError
from srhc_drake.core.markov import TERMINATIONS

__all__ = [
    "COLUMNS", "TABLE_SUFFIXES", "batch_columns", "concat_columns", "quadrotor_columns",
    "record_columns", "sampled_columns", "study_columns", "write_table",
]  # fmt: skip

TABLE_SUFFIXES = (".csv", ".parquet")
COLUMNS = (
    "variant", "run", "seed", "termination", "reached_goal", "arrival_time", "t_end", "energy",
    "collided", "min_clearance", "domains_passed", "recoveries", "outer_exits",
)  # fmt: skip


def study_columns(studies) -> dict[str, np.ndarray]:
    """The columns of :data:`COLUMNS` for every run of ``studies``
    (:class:`~srhc_drake.analysis.studies.montecarlo.VariantStudy`, in order)."""
    parts: dict[str, list] = {k: [] for k in COLUMNS}
    for s in studies:
        r = s.samples["runs"]
        n = int(s.runs)
        term = np.asarray(r["termination"], np.int64)
        goal = term == TERMINATIONS.index("goal")
        idx = np.arange(n, dtype=np.int64)
        mc = np.asarray(r["min_clearance"], float)
        parts["variant"].append(np.full(n, s.label, dtype=object))
        parts["run"].append(idx)
        parts["seed"].append(idx + s.seed if s.engine == "drake" else np.full(n, s.seed, np.int64))
        parts["termination"].append(np.array(TERMINATIONS, dtype=object)[term])
        parts["reached_goal"].append(goal)
        parts["arrival_time"].append(np.where(goal, np.asarray(r["t_end"], float), np.nan))
        parts["t_end"].append(np.asarray(r["t_end"], float))
        parts["energy"].append(np.asarray(r["energy"], float))
        parts["collided"].append(np.isfinite(mc) & (mc <= 0))
        parts["min_clearance"].append(mc)
        parts["domains_passed"].append(np.asarray(r["switches"], np.int64))
        parts["recoveries"].append(np.asarray(r["recoveries"], np.int64))
        parts["outer_exits"].append(np.asarray(r["run_outer"], np.int64))
    return {k: np.concatenate(v) if v else np.zeros(0) for k, v in parts.items()}


def write_table(path, columns: dict, field: str = "--table") -> Path:
    """Write ``columns`` (name -> 1-D array, equal lengths) to ``path``: CSV for ``.csv``, Parquet
    for ``.parquet`` (pyarrow; NaN written as an empty CSV cell / a Parquet null). Atomic."""
    import io

    import pyarrow as pa  # type: ignore[import-untyped]

    from srhc_drake.core.outputs import write_bytes

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in TABLE_SUFFIXES:
        raise InputError(field, f"the table is .csv or .parquet, got {path.name!r}")
    arrays = {}
    for k, v in columns.items():
        v = np.asarray(v)
        if v.dtype.kind == "f":
            arrays[k] = pa.array(v, mask=np.isnan(v))
        elif v.dtype.kind == "O":
            arrays[k] = pa.array([str(x) for x in v], pa.string())
        else:
            arrays[k] = pa.array(v)
    table = pa.table(arrays)
    buf = io.BytesIO()
    if suffix == ".csv":
        import pyarrow.csv as pcsv  # type: ignore[import-untyped]

        pcsv.write_csv(table, buf)
    else:
        import pyarrow.parquet as pq  # type: ignore[import-untyped]

        pq.write_table(table, buf)
    return write_bytes(path, buf.getvalue(), field)


# ------------------------------------------------------------------ the other studies' runs
def _columns(label: str, seeds, termination, t_end, energy, collided, min_clearance, domains,
             recoveries, outer, arrival=None) -> dict[str, np.ndarray]:  # fmt: skip
    """The :data:`COLUMNS` of one group of ``n`` runs (``seeds``: one per run); ``arrival``
    defaults to ``t_end`` where the termination is ``goal``."""
    termination = np.asarray(termination, dtype=object)
    n = termination.shape[0]
    goal = termination == "goal"
    t_end = np.asarray(t_end, float)
    mc = np.asarray(min_clearance, float)
    return {
        "variant": np.full(n, label, dtype=object),
        "run": np.arange(n, dtype=np.int64),
        "seed": np.broadcast_to(np.asarray(seeds, np.int64), (n,)).copy(),
        "termination": termination,
        "reached_goal": goal,
        "arrival_time": np.where(goal, t_end, np.nan) if arrival is None
        else np.where(goal, np.asarray(arrival, float), np.nan),
        "t_end": t_end,
        "energy": np.asarray(energy, float),
        "collided": np.asarray(collided, bool),
        "min_clearance": mc,
        "domains_passed": np.asarray(domains, np.int64),
        "recoveries": np.asarray(recoveries, np.int64),
        "outer_exits": np.asarray(outer, np.int64),
    }  # fmt: skip


def concat_columns(groups) -> dict[str, np.ndarray]:
    """The groups of :func:`batch_columns` & co. one after the other (None entries skipped)."""
    groups = [g for g in groups if g is not None]
    return {k: np.concatenate([g[k] for g in groups]) if groups else np.zeros(0) for k in COLUMNS}


def batch_columns(label: str, res, seed: int) -> dict[str, np.ndarray]:
    """The runs of a continuous-time batch (:class:`srhc_drake.engine.results.BatchResult`; path
    i of the stream ``seed``): an outer exit ends a batch run, so ``recoveries`` is 0 and
    ``outer_exits`` 0 or 1; ``domains_passed`` counts the segments that ended on their ε-sphere."""
    from srhc_drake.core.markov import TERMINATIONS as NAMES

    valid = res.valid()
    mc = np.asarray(res.min_clearance, float)
    return _columns(
        label, seed, np.array(NAMES, dtype=object)[np.asarray(res.termination, np.int64)],
        res.t_end, res.energy, np.isfinite(mc) & (mc <= 0), mc,
        np.where(valid, res.seg_exit == 0, False).sum(axis=1), np.zeros(res.n_paths, np.int64),
        np.where(valid, res.seg_exit == 1, False).sum(axis=1),
    )  # fmt: skip


def sampled_columns(label: str, res, seed: int) -> dict[str, np.ndarray]:
    """The runs of a sampled-data batch (:class:`srhc_drake.engine.sampled.SampledBatchResult`;
    path i of the stream ``seed``): ``collided`` is the engine's collision of the continuous path
    (Brownian bridge between samples), ``min_clearance`` the clearance at the samples,
    ``recoveries`` the entries into a recovery shell, ``outer_exits`` 1 where the path crossed an
    active outer sphere."""
    from srhc_drake.engine.sampled import TERMINATIONS as NAMES

    seg_ok = np.arange(res.seg_exit.shape[1])[None, :] < res.n_segments[:, None]
    return _columns(
        label, seed, np.array(NAMES, dtype=object)[np.asarray(res.termination, np.int64)],
        res.t_end, res.energy, res.collision, res.min_clearance,
        np.where(seg_ok, res.seg_exit == 0, False).sum(axis=1), res.recovery_episodes,
        np.asarray(res.outer_crossed, np.int64),
    )  # fmt: skip


def quadrotor_columns(label: str, b, seed: int) -> dict[str, np.ndarray]:
    """The runs of :func:`srhc_drake.engine.aerial.simulate_aerial_batch` (path i of the stream
    ``seed``): ``domains_passed`` counts the recorded inner switches (``events_kind`` 1; the
    first ``events_t.shape[1]`` events of a run are recorded), ``recoveries`` the outer exits
    after which the run went on."""
    from srhc_drake.engine.aerial import EV_INNER
    from srhc_drake.engine.aerial import TERMINATIONS as NAMES

    mc = np.asarray(b.min_clearance, float)
    return _columns(
        label, seed, np.array([NAMES[int(t)] for t in b.termination], dtype=object),
        b.t_end, b.energy, mc <= 0, mc, np.sum(b.events_kind == EV_INNER, axis=1),
        b.recoveries, b.outer_exits,
    )  # fmt: skip


def record_columns(label: str, records: list[dict], clearance: str = "min_clearance") -> dict:
    """Drake runs, one record each (``seed``, ``termination``, ``arrival_time``, ``t_end`` or
    ``sim_seconds``, ``energy``, ``switches``, ``recoveries``, and the clearance under the key
    ``clearance``; a missing count is 0)."""

    def col(key, default=np.nan):
        return [r.get(key, default) for r in records]

    mc = np.asarray(col(clearance), float)
    t_end = [r.get("t_end", r.get("sim_seconds", np.nan)) for r in records]
    return _columns(
        label, np.asarray(col("seed"), np.int64), col("termination"), t_end, col("energy"),
        mc <= 0, mc, col("switches", 0), col("recoveries", 0), col("outer_exits", 0),
        arrival=col("arrival_time"),
    )  # fmt: skip
