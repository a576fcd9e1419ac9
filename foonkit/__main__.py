"""``python -m foonkit ...`` runs the command line (also under ``torchrun -m foonkit``)."""

import sys

from .cli import main

sys.exit(main())
