"""``python -m sim_vehicles.world``: the radio-world relay (``radio-world``)."""

import sys

from .cli import main

sys.exit(main())
