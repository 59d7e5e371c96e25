"""`python -m rolldrake` is the `rolldrake` command."""

import sys

from rolldrake.cli import main

sys.exit(main())
