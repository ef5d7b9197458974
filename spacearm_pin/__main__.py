"""``python -m spacearm_pin``: the same as the ``spacearm`` command."""

import sys

from .cli import main

sys.exit(main())
