"""``running_as_notebook``: whether the code runs in an interactive Jupyter kernel, the idiom of
the Drake course (``manipulation.running_as_notebook``; pydrake's own ``pydrake.systems.drawing``
keeps a private one of the same form).

True in a Jupyter kernel (IPython with a ``kernel``); False in plain Python and under the test
runner, which executes the notebooks in a kernel with ``SRHC_NOTEBOOK_SMALL=1`` set (as the
course's tests set ``COLAB_TESTING``): ``tests/notebook_runs.py``, ``docs/conf.py``. The notebooks
read it once, in their parameters cell, to choose full or small sizes.
"""

from __future__ import annotations

import os

__all__ = ["TESTING_VARIABLE", "running_as_notebook"]

#: set (to anything but "" or "0") by the test runner and the docs build
TESTING_VARIABLE = "SRHC_NOTEBOOK_SMALL"


def _in_jupyter_kernel() -> bool:
    try:
        from IPython import get_ipython
    except ImportError:
        return False
    shell = get_ipython()
    return shell is not None and hasattr(shell, "kernel")


#: True in an interactive Jupyter kernel, False in plain Python and under the test runner
running_as_notebook: bool = (
    os.environ.get(TESTING_VARIABLE, "") in ("", "0") and _in_jupyter_kernel()
)
