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

__all__ = ["COLUMNS", "TABLE_SUFFIXES", "study_columns", "write_table"]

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
