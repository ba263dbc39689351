"""``python -m arm_async.bench [--quick] [--json FILE] [--no-camera]``."""

import sys

from .cli import main

sys.exit(main())
