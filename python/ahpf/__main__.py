"""``python -m ahpf ...`` is the ``ahpf`` command."""

import sys

from .cli import main

sys.exit(main())
