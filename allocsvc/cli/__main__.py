"""``python -m allocsvc.cli`` — the same as the ``allocsvc`` command."""

import sys

from . import main

sys.exit(main())
