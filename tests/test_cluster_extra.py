"""The cluster mode's packages are an optional extra: without dask/distributed a cluster flag is
answered with one line naming the flag and the extra (exit status 2), and nothing else needs them."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from srhc_drake.analysis.studies import executors
from srhc_drake.core.errors import InputError

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize(
    ("scheduler", "workers", "flag"), [("local", None, "--scheduler"), (None, 2, "--workers")]
)
def test_a_cluster_flag_without_the_extra_names_it(monkeypatch, scheduler, workers, flag):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    with pytest.raises(InputError) as err:
        executors.make_executor(scheduler, workers)
    assert err.value.field == flag
    assert "pip install 'srhc-drake[cluster]'" in str(err.value)
    assert "\n" not in str(err.value)


def test_the_library_imports_without_the_cluster_packages():
    """Importing the package and the study modules never imports dask, distributed or psutil."""
    code = (
        "import sys\n"
        "import srhc_drake, srhc_drake.analysis.studies.montecarlo, srhc_drake.analysis.studies.durable\n"
        "import srhc_drake.analysis.studies.executors, srhc_drake.core.limits\n"
        "bad = sorted(m for m in ('dask', 'distributed', 'psutil') if m in sys.modules)\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], cwd=REPO, check=True)
