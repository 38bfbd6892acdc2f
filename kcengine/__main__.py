"""``python -m kcengine`` runs the kcrig command line (see kcengine.cli)."""

import sys

from .cli import main

sys.exit(main())
