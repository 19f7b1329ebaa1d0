"""``python -m acsflow`` runs the command line."""

import sys

from acsflow.cli import main

sys.exit(main())
