"""The numba cache directory follows every kernel source (srhc_drake.jit)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numba

from srhc_drake import jit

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
    assert numba.config.CACHE_DIR == jit.CACHE_DIR
    code = (
        "import numpy as np\n"
        "from srhc_drake import jit, geometry\n"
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

    from srhc_drake import geometry, navigation
    from srhc_drake.geometry import Domain
    from srhc_drake.navigation import NavigationFunction, SphereWorld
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
