"""``python -m cable_sim.cli``: the ``cable-sim`` command."""

import sys

from cable_sim.cli import main

sys.exit(main())
