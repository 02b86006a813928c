"""`python -m ancf`: the `ancf` command (ancf.cli)."""

import sys

from ancf.cli import main

sys.exit(main())
