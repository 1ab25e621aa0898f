"""`python -m scorbot_drake.cli COMMAND ...`, the same as `scorbot-drake COMMAND ...`."""

import sys

from . import main

sys.exit(main())
