"""`python -m scorbot_drake COMMAND ...`: the command line (scorbot_drake/cli)."""

import sys

from .cli import main

sys.exit(main())
