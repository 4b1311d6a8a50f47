"""``python -m toptrack`` — the same as the ``toptrack`` command."""

import sys

from .cli import main

sys.exit(main())
