"""``python -m delta_pin.cli``: the ``delta-pin`` command."""

import sys

from .main import main

sys.exit(main())
