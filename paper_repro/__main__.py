"""``python -m paper_repro``: the command line (:mod:`paper_repro.cli`)."""

import sys

from .cli import main

sys.exit(main())
