"""``python -m srhc_drake.cli``: the ``srhc`` command line."""

import sys

from srhc_drake.cli.main import main

sys.exit(main())
