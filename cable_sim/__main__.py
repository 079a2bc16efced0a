"""``python -m cable_sim``: the ``cable-sim`` command."""

import sys

from cable_sim.cli import main

sys.exit(main())
