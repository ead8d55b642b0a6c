"""``python -m allocsvc`` — the same as the ``allocsvc`` command."""

import sys

from .cli import main

sys.exit(main())
