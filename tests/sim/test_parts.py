"""run_closed_loop and simulate refuse a plant or controller of the wrong type before
anything runs, with a typed error naming the argument and its value (issue 20, item 7)."""

from __future__ import annotations

from typing import Any

import pytest

import controllers
from delta_pin import FullPlant, SimplifiedPlant, default_cycle, run_closed_loop, simulate
from delta_pin.errors import InvalidParameterError, InvalidValueError


@pytest.fixture(scope="module")
def plant() -> SimplifiedPlant:
    return SimplifiedPlant()


@pytest.mark.parametrize("bad", ["pd", 3, None, controllers.PD, [1.0, 2.0, 3.0]])
def test_run_closed_loop_refuses_a_controller_that_is_not_one(plant: Any, bad: Any) -> None:
    with pytest.raises(InvalidParameterError) as info:
        run_closed_loop(plant, bad, default_cycle(), duration=0.1)
    assert info.value.name == "controller" and info.value.value is bad
    assert "controllers.make_controller" in str(info.value)
    if bad is controllers.PD:
        assert "not the class PD" in str(info.value)


@pytest.mark.parametrize("bad", ["full", 1.0, None, FullPlant])
def test_run_closed_loop_refuses_a_plant_that_is_not_one(bad: Any) -> None:
    with pytest.raises(InvalidParameterError) as info:
        run_closed_loop(bad, controllers.make_controller("pd"), default_cycle(), duration=0.1)
    assert info.value.name == "plant" and info.value.value is bad
    assert "make_plant" in str(info.value)


def test_the_two_swapped_are_refused_naming_the_plant_first(plant: Any) -> None:
    pd = controllers.make_controller("pd")
    with pytest.raises(InvalidParameterError, match=r"a PD has no measure\(\)"):
        run_closed_loop(pd, plant, default_cycle(), duration=0.1)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"controller": controllers.make_controller("pd")}, "controller"),
        ({"controller": 3}, "controller"),
        ({"plant": SimplifiedPlant()}, "plant"),
        ({"plant": None}, "plant"),
    ],
)
def test_simulate_takes_names_and_refuses_objects(kwargs: dict[str, Any], name: str) -> None:
    with pytest.raises(InvalidValueError) as info:
        simulate(duration=0.1, **kwargs)
    assert info.value.name == name and info.value.value is kwargs[name]
