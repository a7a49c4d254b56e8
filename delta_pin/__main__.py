"""``python -m delta_pin`` runs the command line, like the ``delta-pin`` script."""

from .cli import run

run()
