"""The check that :func:`~delta_pin.sim.runner.run_closed_loop` makes of its plant and
controller before anything runs: objects with the methods it calls (the protocols
:class:`~delta_pin.dynamics.base.Plant` and :class:`~delta_pin.sim.runner.ControllerLike`),
not a name (those go to :func:`~delta_pin.sim.runner.simulate`) nor a class."""

from __future__ import annotations

from typing import Any

from ..errors import InvalidParameterError

__all__ = ["check_parts"]

_PLANT: tuple[str, ...] = ("reset", "step", "measure", "set_payload")
_PLANT += ("actuated_position", "actuated_velocity", "platform_position")
_CONTROLLER = ("reset", "step")

_VALID_PLANT = (
    "a plant object (FullPlant(), SimplifiedPlant(), delta_pin.make_plant(name)); "
    "simulate(plant=name) takes a name"
)
_VALID_CONTROLLER = (
    "a controller object (controllers.make_controller(name), controllers.PD(), ...) with "
    "reset(), step(t, q, dq, q_d, dq_d, ddq_d) and terms; simulate(controller=name) takes a name"
)


def _missing(obj: Any, methods: tuple[str, ...], attributes: tuple[str, ...]) -> list[str]:
    lacks = [f"{m}()" for m in methods if not callable(getattr(obj, m, None))]
    return lacks + [a for a in attributes if not hasattr(obj, a)]


def _check(
    name: str, obj: Any, methods: tuple[str, ...], attrs: tuple[str, ...], valid: str
) -> None:
    if isinstance(obj, type):
        raise InvalidParameterError(
            name, obj, f"an instance, not the class {obj.__name__}: {valid}"
        )
    lacks = _missing(obj, methods, attrs)
    if lacks:
        what = type(obj).__name__
        raise InvalidParameterError(name, obj, f"a {what} has no {', '.join(lacks)}: {valid}")


def check_parts(plant: Any, controller: Any) -> None:
    """Refuse a ``plant`` or ``controller`` that cannot run (a name, a number, ``None``, a
    class instead of an instance, the two swapped).

    Raises:
        InvalidParameterError: naming the argument, its value and type, what it lacks and
            what is valid.
    """
    _check("plant", plant, _PLANT, ("dt",), _VALID_PLANT)
    _check("controller", controller, _CONTROLLER, ("terms",), _VALID_CONTROLLER)
