"""The one decorator for the project's numba kernels: ``@kernel``, ``@kernel(inline=True)``,
``@kernel(parallel=True)``, ``@kernel(propagate=True)``, and the place their compiled code is
cached.

Every kernel is compiled ahead of its first call with the same flags: ``cache=True`` (the machine
code is kept on disk, keyed by the host CPU), ``error_model="numpy"`` (a float division by zero
gives ±inf or NaN as in NumPy, without a Python exception check in the loop); ``inline=True``
inlines the function into its numba callers at the IR level (``inline="always"``: the small helpers
of the hot loops), ``parallel=True`` enables ``prange``.

**Inlined helpers and reference counts.** Numba inlines a helper by assigning each argument to a
new variable, and every assignment of an array costs an ``NRT_incref``/``NRT_decref`` pair (an
atomic operation each) at every call, which numba's reference-count pruning mostly leaves in
place: in a kernel that calls array helpers at every step of a loop they can take more time than
the arithmetic. ``propagate=True`` compiles the kernel through numba's parallel pipeline
(``parallel=True``) although it has no ``prange``: that pipeline's copy propagation replaces the
argument copies by the caller's arrays, and the pairs disappear (``planner.plan_step``: 5.5·10⁵
increfs in one new-world ``paper_fig2`` plan before, 1.3·10³ after, 2.5 times faster, the same
results bit for bit). The pipeline runs with every conversion into a parfor turned off
(:data:`PROPAGATE_ONLY`: array expressions, NumPy calls and reductions, allocations with setitem,
comprehensions, in-place operators, stencils, ``prange``), so nothing in such a kernel can run on
threads, whatever it is edited to contain (under plain ``parallel=True`` an added ``np.sum(x * y)``
would, its summation order following the host's thread count), and no thread is started; the copy
propagation is the same (``plan_step``: 1288 increfs over the 92 calls of that plan with either).
Numba's warning that nothing could be parallelised is ignored while such a kernel compiles, and
only then (:class:`PropagateCompiler`). ``tests/test_jit.py`` compiles every propagate kernel anew
and checks that it has no parfor.

The parallel pipeline's dead-code removal tracks aliases of arrays through views and variables
but not through tuples (``build_tuple``, ``exhaust_iter``): in the engine's general kernel
(``engine_kernels._run_path``), whose ``_close_segment`` wrote into arrays unpacked from a tuple
of the output arrays, it dropped those writes under ``propagate=True`` (the segment exit times,
exits, energies came back unwritten); ``_close_segment`` now takes the arrays one by one. Give a
propagate kernel and its inlined helpers their arrays as arguments, never packed in a tuple, and
check a new one with ``scripts/path_digests.py``.

**Cache directory.** Numba keys a kernel's cached machine code on the hash of the kernel's *own*
source file only, so an edit of a helper inlined from another module would leave callers running
stale code. Every kernel of this module's decorator is therefore cached in a directory named
after :func:`source_digest` of every project module that defines kernels (:data:`CACHE_DIR`):
any edit of any kernel source gives a fresh directory and a recompilation. The base is
``$NUMBA_CACHE_DIR`` when set, else ``srhc_drake/__pycache__/numba``. The directory is given to
each kernel's own cache (:class:`ProjectCacheLocator`, numba's locator of a user-provided
directory with this one in place of ``numba.config.CACHE_DIR``): importing the package changes
no numba setting, and other numba code in the process keeps its own caching.
"""

from __future__ import annotations

import hashlib
import os
import warnings
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from numba import njit
from numba.core import caching
from numba.core.compiler import Compiler
from numba.core.cpu_options import ParallelOptions
from numba.core.errors import NumbaPerformanceWarning

__all__ = [
    "CACHE_DIR",
    "ProjectCacheLocator",
    "ProjectFunctionCache",
    "kernel",
    "kernel_array",
    "kernel_sources",
    "source_digest",
]

_MARK = b"@kernel"


def kernel_sources(roots: Iterable[str | os.PathLike]) -> list[Path]:
    """The ``.py`` files below ``roots`` whose text contains ``@kernel`` (the modules that
    define numba kernels), sorted by path."""
    files: list[Path] = []
    for root in roots:
        root = Path(root)
        if root.is_dir():
            files.extend(p.resolve() for p in root.rglob("*.py") if _MARK in p.read_bytes())
    return sorted(set(files))


def source_digest(paths: Iterable[Path], relative_to: Path | None = None) -> str:
    """SHA-256 (hex, first 16 digits) over the names (relative to ``relative_to``) and contents
    of ``paths`` in the given order: it changes whenever any of the files changes."""
    h = hashlib.sha256()
    for p in paths:
        p = Path(p)
        name = p.relative_to(relative_to) if relative_to is not None else p
        h.update(str(name).encode())
        h.update(b"\0")
        h.update(p.read_bytes())
        h.update(b"\0")
    return h.hexdigest()[:16]


def _cache_dir() -> str:
    package = Path(__file__).resolve().parents[1]
    top = package.parent
    roots = [package] + [
        top / d for d in ("analysis", "diagrams", "cli") if (top / d / "__init__.py").exists()
    ]
    digest = source_digest(kernel_sources(roots), relative_to=top)
    base = os.environ.get("NUMBA_CACHE_DIR") or str(package / "__pycache__" / "numba")
    return os.path.join(base, digest)


CACHE_DIR = _cache_dir()


class ProjectCacheLocator(caching.UserProvidedCacheLocator):
    """numba's locator of a user-provided cache directory, with :data:`CACHE_DIR` (the digest
    directory) instead of ``numba.config.CACHE_DIR``: the same layout below it."""

    def __init__(self, py_func: Callable, py_file: str) -> None:
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        self._cache_path = os.path.join(CACHE_DIR, self.get_suitable_cache_subpath(py_file))

    @classmethod
    def from_function(cls, py_func: Callable, py_file: str) -> ProjectCacheLocator | None:
        # the source-file locator's (numba's UserProvidedCacheLocator returns None unless
        # numba.config.CACHE_DIR is set)
        return super(caching.UserProvidedCacheLocator, cls).from_function(py_func, py_file)


class _ProjectCacheImpl(caching.CompileResultCacheImpl):
    _locator_classes = [ProjectCacheLocator, *caching.CompileResultCacheImpl._locator_classes]


class ProjectFunctionCache(caching.FunctionCache):
    """numba's cache of a compiled function, located by :class:`ProjectCacheLocator`."""

    _impl_class = _ProjectCacheImpl


def _check_cache() -> None:
    """A damaged cache is cleared before numba reads it, and the manifest of the files is written
    at exit (:mod:`srhc_drake.core.jit_cache`; issue 25, item 10)."""
    import atexit

    from srhc_drake.core import jit_cache

    jit_cache.verify(CACHE_DIR)
    atexit.register(jit_cache.record, CACHE_DIR)


_check_cache()


#: numba's ``ParallelOptions`` for ``propagate``: the parallel pipeline with every conversion into a
#: parfor turned off (array expressions, NumPy calls and reductions, setitem, comprehensions,
#: in-place operators, stencils, prange): nothing in such a kernel can run on threads
PROPAGATE_ONLY = {
    "comprehension": False,
    "reduction": False,
    "inplace_binop": False,
    "setitem": False,
    "numpy": False,
    "stencil": False,
    "fusion": False,
    "prange": False,
}


#: the start of numba's warning for a ``parallel=True`` kernel with nothing parallelised
NO_TRANSFORMATION = r"\s*The keyword argument 'parallel=True' was specified but no transformation"


class PropagateCompiler(Compiler):
    """numba's compiler with its warning that nothing could be parallelised ignored while it
    compiles a ``propagate`` kernel (and nothing else: the filter is only in place during that
    compilation, and pytest's per-test reset of the filters cannot undo it)."""

    def compile_extra(self, func: Callable) -> Any:
        with warnings.catch_warnings():
            warnings.filterwarnings(
                "ignore", message=NO_TRANSFORMATION, category=NumbaPerformanceWarning
            )
            return super().compile_extra(func)


def kernel(
    fn: Callable | None = None,
    *,
    inline: bool = False,
    parallel: bool = False,
    propagate: bool = False,
) -> Any:
    """``njit(cache=True, error_model="numpy")`` with ``inline="always"`` and ``parallel=True``
    when asked (``propagate``: the parallel pipeline with no parfor conversion,
    :data:`PROPAGATE_ONLY`, for its copy propagation, compiled by :class:`PropagateCompiler`;
    module docstring); usable bare (``@kernel``) or with options (``@kernel(inline=True)``)."""
    opts: dict[str, Any] = {"cache": True, "error_model": "numpy"}
    if inline:
        opts["inline"] = "always"
    if parallel:
        opts["parallel"] = True
    elif propagate:
        # an instance: numba's ParallelOptions(dict) empties the dict it is given, and the next
        # specialization compiled from the emptied dict would get every conversion turned on
        opts["parallel"] = ParallelOptions(dict(PROPAGATE_ONLY))
        opts["pipeline_class"] = PropagateCompiler
    # numba's own cache=True would locate the cache through numba.config.CACHE_DIR; the kernel's
    # cache is set here instead (what Dispatcher.enable_caching does, with the project's locator)
    opts["cache"] = False

    def compile_lazily(f: Callable) -> Any:
        dispatcher = njit(**opts)(f)
        dispatcher._cache = ProjectFunctionCache(dispatcher.py_func)
        return dispatcher

    if fn is None:
        return compile_lazily
    return compile_lazily(fn)


def kernel_array(a: npt.ArrayLike) -> np.ndarray:
    """``a`` as a C-contiguous, writable float64 array, copied only when it is not one.

    Numba compiles a kernel once per argument type, and a read-only array (a ``Domain``'s centre,
    a ``broadcast_to`` view) is another type than a writable one: handed to a kernel it makes a
    second specialization, compiled (or loaded from the cache) at its first use. The first replan
    after a newly sensed obstacle passed a domain centre this way and compiled ``nav_batch`` and
    ``_clearance_rows`` inside the replan (1.4 s). The Python wrappers of the kernels pass their
    point arrays through this function.
    """
    a = np.ascontiguousarray(a, dtype=np.float64)
    return a if a.flags.writeable else a.copy()
