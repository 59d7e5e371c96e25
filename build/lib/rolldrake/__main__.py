"""`python -m rolldrake` is the `rolldrake` command."""

import sys

from .cli import main

sys.exit(main())
