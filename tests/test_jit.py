"""The numba cache directory follows every kernel source (srhc_drake.core.jit)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numba
import numpy as np

from srhc_drake.core import jit

REPO = Path(__file__).resolve().parents[1]


def test_digest_changes_when_an_inlined_helper_changes(tmp_path):
    caller = tmp_path / "caller.py"
    helper = tmp_path / "helper.py"
    caller.write_text("from helper import h\n@kernel\ndef f(x):\n    return h(x)\n")
    helper.write_text("@kernel(inline=True)\ndef h(x):\n    return x + 1.0\n")
    before = jit.source_digest(jit.kernel_sources([tmp_path]), relative_to=tmp_path)
    helper.write_text("@kernel(inline=True)\ndef h(x):\n    return x + 2.0\n")
    after = jit.source_digest(jit.kernel_sources([tmp_path]), relative_to=tmp_path)
    assert before != after


def test_only_kernel_modules_count(tmp_path):
    (tmp_path / "plain.py").write_text("def f(x):\n    return x\n")
    (tmp_path / "k.py").write_text("@kernel\ndef f(x):\n    return x\n")
    assert [p.name for p in jit.kernel_sources([tmp_path])] == ["k.py"]
    before = jit.source_digest(jit.kernel_sources([tmp_path]), relative_to=tmp_path)
    (tmp_path / "plain.py").write_text("def f(x):\n    return 2 * x\n")
    assert jit.source_digest(jit.kernel_sources([tmp_path]), relative_to=tmp_path) == before


def test_numba_caches_under_the_digest_directory(tmp_path):
    """The kernels cache under the digest directory of $NUMBA_CACHE_DIR (or the package's), and
    importing every module of the package changes no numba setting (numba.config.CACHE_DIR
    stays what numba made of the environment)."""
    code = (
        "import numpy as np, numba, pkgutil, importlib\n"
        "before = numba.config.CACHE_DIR\n"
        "import srhc_drake\n"
        "for m in pkgutil.walk_packages(srhc_drake.__path__, 'srhc_drake.'):\n"
        "    if '.cli' not in m.name and '.analysis' not in m.name:\n"
        "        importlib.import_module(m.name)\n"
        "assert numba.config.CACHE_DIR == before, (before, numba.config.CACHE_DIR)\n"
        "from srhc_drake.core import jit\nfrom srhc_drake.core import geometry\n"
        "geometry.ball_clearance(np.zeros(2), np.zeros((1, 2)) + 3.0, np.ones(1), np.zeros(2), 9.0)\n"
        "print(jit.CACHE_DIR)\n"
    )
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path), PYTHONPATH=str(REPO))
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, cwd=REPO, capture_output=True, text=True, check=True
    )
    cache_dir = Path(out.stdout.strip())
    assert cache_dir.parent == tmp_path
    assert cache_dir.name == Path(jit.CACHE_DIR).name
    assert list(cache_dir.rglob("*.nbi")), "no numba index written under the digest directory"


def test_read_only_points_reuse_the_kernels_specialization():
    """A read-only point array (a Domain's centre) goes through kernel_array: the wrappers hand
    the kernels the same array type as for a writable one, so no second specialization is
    compiled at its first use (the first replan after a newly sensed obstacle compiled two)."""
    import numpy as np

    from srhc_drake.core import geometry
    from srhc_drake.core.geometry import Domain
    from srhc_drake.planning import navigation
    from srhc_drake.planning.navigation import NavigationFunction, SphereWorld
    from srhc_drake.scenario import load_scenario

    world = SphereWorld.from_scenario(load_scenario("paper_fig2"))
    nav = NavigationFunction(world, 3.0)
    x = np.array([0.5, 0.5])
    nav.log_value(x[None, :])
    world.clearance(x[None, :])
    kernels = (navigation.nav_batch, geometry._clearance_rows)
    before = [len(k.signatures) for k in kernels]
    ro = Domain(center=x, R=1.0, eps=0.1).center
    assert not ro.flags.writeable
    assert jit.kernel_array(ro).flags.writeable and np.array_equal(jit.kernel_array(ro), x)
    nav.log_value(ro[None, :])
    world.clearance(ro[None, :])
    assert [len(k.signatures) for k in kernels] == before


def _fresh(dispatcher):
    """``dispatcher``'s function compiled anew with its own options and compiler, without the
    cache (numba keeps a compilation's parfor diagnostics only in memory, not in its cache)."""
    options = {k: v for k, v in dispatcher.targetoptions.items() if k != "nopython"}
    pipeline = dispatcher._compiler.pipeline_class
    return numba.njit(cache=False, pipeline_class=pipeline, **options)(dispatcher.py_func)


def _parfors(dispatcher, sig) -> int:
    """The number of loops numba's parallel pipeline made into parfors (code that runs on
    threads) in the compilation of ``dispatcher`` for ``sig``."""
    return len(dispatcher.get_metadata(sig)["parfor_diagnostics"].initial_parfors)


def _array_code(x, y):
    """Each of the constructs numba's ParforPass turns into a parfor: allocation + setitem, an
    array expression, a comprehension, a prange loop with a reduction, an in-place operator, a
    NumPy reduction."""
    a = np.empty(x.shape[0])
    a[:] = 0.0
    z = x * y + 1.0
    b = np.array([x[i] for i in range(x.shape[0])])
    s = 0.0
    for i in numba.prange(x.shape[0]):
        s += x[i]
    a += z
    return np.sum(x * y) + s + a[0] + b[0]


def test_the_parfor_count_sees_numbas_parallel_conversions():
    """The check below can fail: plain ``parallel=True`` makes parfors of ``_array_code``, whose
    summation order then depends on the number of threads; ``propagate=True`` makes none, also
    in a second specialization (numba's ParallelOptions empties a dict it is given, which would
    turn every conversion on from the second compilation on), and agrees with plain code."""
    x = np.arange(7.0)
    parallel = numba.njit(parallel=True)(_array_code)
    parallel(x, x)
    assert _parfors(parallel, parallel.signatures[0]) > 0
    propagate = _fresh(jit.kernel(propagate=True)(_array_code))
    assert propagate(x, x) == _array_code(x, x)
    propagate(x.astype(np.float32), x)
    propagate(x[::2], x[::2])
    assert len(propagate.signatures) == 3
    assert [_parfors(propagate, s) for s in propagate.signatures] == [0, 0, 0]


def test_the_no_transformation_warning_is_ignored_only_for_propagate_kernels():
    """numba warns that nothing was parallelised for a ``parallel=True`` kernel without parfors;
    the warning is ignored while a ``propagate`` kernel compiles, and only then."""
    import warnings

    x = np.arange(3.0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        _fresh(jit.kernel(propagate=True)(_first))(x)
        numba.njit(parallel=True)(_first)(x)
    found = [w for w in caught if "no transformation" in str(w.message)]
    assert len(found) == 1 and "parallel=True" in str(found[0].message)


def _first(x):
    return x[0] + 1.0


def _propagate_kernels():
    """Every ``@kernel(propagate=True)`` dispatcher of the srhc_drake modules."""
    import importlib
    import pkgutil

    import srhc_drake

    found = {}
    for info in pkgutil.walk_packages(srhc_drake.__path__, "srhc_drake."):
        if info.ispkg or info.name.startswith(("srhc_drake.cli", "srhc_drake.analysis")):
            continue
        module = importlib.import_module(info.name)
        for name, obj in vars(module).items():
            compiler = getattr(getattr(obj, "_compiler", None), "pipeline_class", None)
            if compiler is jit.PropagateCompiler and obj.__module__ == module.__name__:
                found[f"{info.name.rsplit('.', 1)[-1]}.{name}"] = obj
    return found


def test_propagate_kernels_run_nothing_on_threads():
    """No ``propagate`` kernel can contain a parfor: every one has numba's parallel options all
    off, and the planning ones, compiled anew for the argument types of a paper_fig2 plan, have
    a parfor count of 0 (an edit adding e.g. ``np.sum(x * y)`` to a planning kernel under plain
    ``parallel=True`` would run it on threads, the summation order following the host's thread
    count). The engines' propagate kernels are left uncompiled here (their compilation is long)."""
    from srhc_drake.planning.plan_selection import plan_scenario
    from srhc_drake.scenario import load_scenario

    kernels = _propagate_kernels()
    assert {
        "planner.plan_step",
        "domains._sphere_bounds_kernel",
        "navigation.nav_batch",
        "navigation.segment_clearance_batch",
        "geometry._clearance_rows",
        "kernels._run_path",
        "sampled._run_path",
    } <= set(kernels)
    off = numba.core.cpu_options.ParallelOptions(dict(jit.PROPAGATE_ONLY))
    assert all(k.targetoptions["parallel"] == off for k in kernels.values())
    plan_scenario(load_scenario("paper_fig2"))
    for name, k in kernels.items():
        if not name.startswith(("planner.", "domains.", "navigation.", "geometry.")):
            continue
        assert k.signatures, f"{name} not called by the plan"
        fresh = _fresh(k)
        for sig in k.signatures:
            fresh.compile(sig)
            assert _parfors(fresh, sig) == 0, name


CACHE_SCRIPT = """
import numpy as np
from srhc_drake.core.geometry import dist
print(repr(dist(np.array([3.0, 4.0]), np.zeros(2))))
"""


def _run_cached(cache_dir):
    env = {
        **os.environ,
        "NUMBA_CACHE_DIR": str(cache_dir),
        "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]),
    }
    return subprocess.run(
        [sys.executable, "-c", CACHE_SCRIPT], env=env, capture_output=True, text=True, timeout=300
    )


def _flip_bits(path: Path) -> None:
    data = bytearray(path.read_bytes())
    for i in range(len(data) // 3, len(data), max(1, len(data) // 7)):
        data[i] ^= 0x10
    path.write_bytes(bytes(data))


def test_a_damaged_numba_cache_is_cleared_and_rebuilt(tmp_path):
    """Issue 25, item 10: flipped bits in the ``*.nbc`` files and garbage in the ``*.nbi``
    files (a UnicodeDecodeError, an UnpicklingError or an LLVM abort before) are detected before
    numba loads them: one warning line, the kernels compiled again, the same result; the run
    after that is silent again."""
    from srhc_drake.core import jit_cache

    first = _run_cached(tmp_path)
    assert first.returncode == 0 and first.stdout.strip() == "5.0", first.stderr
    nbc = sorted(tmp_path.rglob("*.nbc"))
    nbi = sorted(tmp_path.rglob("*.nbi"))
    assert nbc and nbi and list(tmp_path.rglob(jit_cache.MANIFEST))
    for damage in ("nbc", "nbi"):
        if damage == "nbc":
            for p in sorted(tmp_path.rglob("*.nbc")):
                _flip_bits(p)
        else:
            for p in sorted(tmp_path.rglob("*.nbi")):
                p.write_bytes(b"garbage" * 10)
        r = _run_cached(tmp_path)
        assert r.returncode == 0 and r.stdout.strip() == "5.0", r.stderr
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and "numba cache" in lines[0] and "damaged" in lines[0], r.stderr
        again = _run_cached(tmp_path)  # rebuilt and recorded: silent
        assert again.returncode == 0 and again.stderr.strip() == "", again.stderr
