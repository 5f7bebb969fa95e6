"""``python -m activeshell``: the command line."""

import sys

from activeshell.cli import main

sys.exit(main())
