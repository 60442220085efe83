"""``python -m soccer_casadi`` runs the ``soccer`` command."""

import sys

from .cli import main

sys.exit(main())
