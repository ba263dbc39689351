"""``python -m arm_async.cli``: the ``arm-async`` command."""

import sys

from . import main

sys.exit(main())
