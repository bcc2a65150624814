"""``python -m prlle_pin``: the same as the ``prlle`` command."""

import sys

from .app.cli import main

sys.exit(main())
