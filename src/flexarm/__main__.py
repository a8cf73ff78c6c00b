"""``python -m flexarm``: the ``flexarm`` command, for an environment whose scripts are not on the PATH."""
import sys

from flexarm.app.cli import main

sys.exit(main())
