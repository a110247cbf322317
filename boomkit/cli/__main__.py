"""``python -m boomkit.cli``: the ``boomkit`` command."""

import sys

from boomkit.cli import main

sys.exit(main())
