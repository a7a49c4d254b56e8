"""``python -m delta_pin.cli``: the ``delta-pin`` command."""

from .main import run

run()
