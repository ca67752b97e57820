"""`python -m swarmctl` is the `swarmctl` command."""

import sys

from .cli import main

sys.exit(main())
