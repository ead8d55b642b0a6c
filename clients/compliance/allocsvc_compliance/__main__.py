"""``python -m allocsvc_compliance`` = ``allocsvc-compliance``."""

import sys

from .cli import main

sys.exit(main())
