"""The ``delta-pin`` command line.

Each sub-command is a pair ``add_<name>(subparsers)`` / ``_run_<name>(args)`` in the module
of its kind (:mod:`.model`, :mod:`.reproduce`, :mod:`.simulate`, :mod:`.play`); the
choices of the options come from the registries (plants, controllers, integrators, mass
models, training rules, scenarios), their values are checked by the option types of
:mod:`.options`, a run is checked up front by :mod:`.checks`, and :mod:`.main` handles the
edges (one-line errors, exit statuses, interrupts, a closed stdout). Heavy modules are
imported inside the ``_run`` functions, so that an optional dependency is only needed by
the command that uses it.
"""

from .main import build_parser, main, run

__all__ = ["main", "run", "build_parser"]
