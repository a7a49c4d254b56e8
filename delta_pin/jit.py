"""numba builds of the single-case path's small kernels (the scheme stages of the full plant,
the control instant of the runner), made on first use: importing a module that has kernels
does not import numba.

A kernel module writes its functions in the subset of Python numba compiles; they stay
callable as plain Python (the twins the tests compare the builds with, to the last bit).
:func:`compile_module` builds the named functions of a module, each from a copy of itself
whose globals see the compiled builds (so a kernel may call the helpers before it), with
``cache=True`` (numba's ``__pycache__`` beside the module, or ``NUMBA_CACHE_DIR``) and
``error_model="numpy"`` as the batch kernels. A process that misses the cache says so once
on stderr (:data:`COMPILE_MESSAGE`).
"""

from __future__ import annotations

import types
from collections.abc import Sequence
from typing import Any

from .progress import say

__all__ = ["COMPILE_MESSAGE", "compile_module"]

#: Written on stderr, once a process, when a single-path kernel compiles (a cache miss).
COMPILE_MESSAGE = "delta-pin: compiling the single-run kernels (first use, cached on disk)..."

_built: dict[tuple[str, tuple[str, ...]], dict[str, Any]] = {}
_ours: set[int] = set()
_listening = False


def compile_module(module: Any, names: Sequence[str], extra: dict[str, Any] | None = None) -> Any:
    """The compiled builds of ``module``'s functions ``names`` (in order: each may call the
    ones before, and the dispatchers of ``extra``), as a namespace; built once a process."""
    key = (module.__name__, tuple(names))
    if key not in _built:
        import numba

        _listen()
        space: dict[str, Any] = {**vars(module), **(extra or {})}
        digest = _digest(module, extra or {})
        for name in names:
            f = getattr(module, name)
            g = types.FunctionType(f.__code__, space, f.__name__, f.__defaults__, f.__closure__)
            g.__qualname__, g.__module__ = f"{f.__qualname__}_{digest}", f.__module__
            dispatcher = numba.njit(cache=True, error_model="numpy")(g)
            space[name] = dispatcher
            _ours.add(id(dispatcher))
        _built[key] = {name: space[name] for name in names}
    return types.SimpleNamespace(**_built[key])


def _digest(module: Any, extra: dict[str, Any]) -> str:
    """A digest of the module's source and of the sources of the compiled functions it
    calls (``extra``'s dispatchers). numba keys a cached function on its own file only: a
    caller cached before an edit of its callee's file would keep the callee's old code
    (the batch kernels' names carry such a digest too, docs/batch.md)."""
    import hashlib
    import sys
    from pathlib import Path

    files = {str(module.__file__)}
    for f in extra.values():
        origin = getattr(getattr(f, "py_func", None), "__module__", None)
        mod = sys.modules.get(origin) if origin else None
        if mod is not None and getattr(mod, "__file__", None):
            files.add(str(mod.__file__))
    h = hashlib.sha256()
    for path in sorted(files):
        h.update(Path(path).read_bytes())
    return h.hexdigest()[:12]


def _listen() -> None:
    """Announce the first compile of one of these kernels (not a cache load) on stderr."""
    global _listening
    if _listening:
        return
    from numba.core import event

    class _Announce(event.Listener):
        announced = False

        def on_start(self, ev: event.Event) -> None:
            if not self.announced and id(ev.data.get("dispatcher")) in _ours:
                self.announced = True
                say(COMPILE_MESSAGE)

        def on_end(self, ev: event.Event) -> None:
            pass

    event.register("numba:compile", _Announce())  # type: ignore[no-untyped-call]
    _listening = True
