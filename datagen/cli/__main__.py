"""`python -m datagen.cli`: the same as the `datagen` command."""

import sys

from datagen.cli import main

sys.exit(main())
