"""Run the command line: ``python -m hrpstop.cli``."""

import sys

from hrpstop.cli import main

sys.exit(main())
