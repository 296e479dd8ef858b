"""Run the command line: ``python -m hrpstop``."""

import sys

from hrpstop.cli import main

sys.exit(main())
