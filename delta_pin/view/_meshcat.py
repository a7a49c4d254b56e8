"""The one import of meshcat (and of the zmq / msgpack pieces the viewer talks through)."""

from __future__ import annotations

import warnings

try:
    with warnings.catch_warnings():
        # meshcat 0.3.2 imports zmq.eventloop.ioloop, deprecated since pyzmq 17.
        warnings.filterwarnings("ignore", category=DeprecationWarning, message=".*ioloop")
        import meshcat
        import meshcat.geometry as mg
        import umsgpack
        import zmq
        from meshcat.animation import Animation, AnimationClip, AnimationTrack
        from meshcat.servers import zmqserver
        from meshcat.visualizer import ViewerWindow
except ImportError as _exc:  # pragma: no cover - meshcat is a hard dependency
    from ..errors import OptionalDependencyError

    raise OptionalDependencyError("meshcat", "the viewer (delta_pin.view)") from _exc

__all__ = [
    "meshcat",
    "mg",
    "umsgpack",
    "zmq",
    "Animation",
    "AnimationClip",
    "AnimationTrack",
    "zmqserver",
    "ViewerWindow",
]
