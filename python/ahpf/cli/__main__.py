"""``python -m ahpf.cli ...`` is the ``ahpf`` command, as ``python -m ahpf``."""

import sys

from . import main

sys.exit(main())
