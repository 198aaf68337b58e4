"""``python -m pinuam`` is the ``pinuam`` command."""

import sys

from .cli import main

sys.exit(main())
