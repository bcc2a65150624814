"""``python -m prlle_pin``: the same as the ``prlle`` command."""

import sys

try:
    from .app.cli import main
except KeyboardInterrupt:  # Ctrl-C while the libraries load: one line, like any other time
    print("prlle: interrupted (Ctrl-C); nothing was written", file=sys.stderr)
    sys.exit(130)

sys.exit(main())
