"""The plant registry: one error policy for every factory, names from one place."""

from __future__ import annotations

import inspect
import sys
from pathlib import Path

import pytest
from pages import flat, section

import delta_pin
from delta_pin.dynamics import FullPlant, SimplifiedPlant
from delta_pin.dynamics.mujoco_plant import MujocoPlant
from delta_pin.dynamics.registry import (
    PAPER_PLANTS,
    PLANT_NAMES,
    PLANTS,
    default_plant_dt,
    make_plant,
    plant_config,
    plant_entry,
    plant_name,
)
from delta_pin.errors import InvalidParameterError, OptionalDependencyError
from delta_pin.sim.runner import DEFAULT_MAX_ERROR

ROOT = Path(__file__).resolve().parents[2]


def test_a_misspelt_option_names_the_valid_ones() -> None:
    with pytest.raises(InvalidParameterError) as info:
        make_plant("simplified", frictoin=1)
    err = info.value
    assert err.value == "frictoin"
    assert "friction" in err.valid and "torque_limit" in err.valid
    assert "frictoin" in str(err) and "friction" in str(err)
    with pytest.raises(InvalidParameterError, match="projection_every"):
        make_plant("full", projection_evry=2)
    with pytest.raises(InvalidParameterError) as info:
        make_plant("full", a=1, b=2)
    assert info.value.value == ["a", "b"]


def test_an_unknown_plant_lists_the_registry() -> None:
    for bad in ("rigid", "", None, 3):
        with pytest.raises(InvalidParameterError) as info:
            make_plant(bad)  # type: ignore[arg-type]
        for name in PLANT_NAMES:
            assert name in str(info.value)
    assert plant_entry(" Full ") is PLANTS["full"]
    assert set(PAPER_PLANTS) <= set(PLANT_NAMES)


def test_options_are_the_constructors_keywords() -> None:
    for entry in PLANTS.values():
        params = inspect.signature(entry.build).parameters
        keywords = {n for n, p in params.items() if p.kind is not p.VAR_KEYWORD}
        assert set(entry.options) == keywords, entry.name
        assert entry.description and "\n" not in entry.description


def test_make_plant_passes_what_it_is_given() -> None:
    simple = make_plant("simplified", dt=5e-4, integrator="midpoint", torque_limit=2.0)
    assert isinstance(simple, SimplifiedPlant)
    assert (simple.dt, simple.integrator, simple.torque_limit) == (5e-4, "midpoint", 2.0)
    assert make_plant("simplified").dt == 1e-3  # the plant's own default
    full = make_plant("full", mass_model="lumped", check_every=7)
    assert isinstance(full, FullPlant)
    assert (full.mass_model, full.check_every, full.integrator) == ("lumped", 7, "rk4")
    # The simplified plant has no mass model: ignored, but a wrong value is still refused.
    assert isinstance(make_plant("simplified", mass_model="lumped"), SimplifiedPlant)
    with pytest.raises(InvalidParameterError, match="mass_model"):
        make_plant("simplified", mass_model="lumpy")
    with pytest.raises(InvalidParameterError, match="dt"):
        make_plant("full", dt=-1.0)
    assert delta_pin.make_plant is make_plant and delta_pin.sim.make_plant is make_plant


def test_mujoco_entry_says_what_to_install(monkeypatch: pytest.MonkeyPatch) -> None:
    entry = PLANTS["mujoco"]
    assert entry.requires == "mujoco" and "delta-pin[mujoco]" in str(entry.install)
    assert "delta-pin[mujoco]" in entry.help
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco raises ImportError
    with pytest.raises(OptionalDependencyError) as info:
        make_plant("mujoco")
    assert "delta-pin[mujoco]" in str(info.value)


def test_mujoco_plant_from_the_registry() -> None:
    pytest.importorskip("mujoco")
    assert PLANTS["mujoco"].available
    plant = make_plant("mujoco", dt=1e-3)
    assert isinstance(plant, MujocoPlant) and plant.dt == 1e-3
    assert plant_name(plant) == "mujoco"
    assert plant_config(plant)["kind"] == "mujoco"


def test_plant_names_and_configs() -> None:
    assert plant_name(make_plant("simplified")) == "simplified"
    assert plant_name(make_plant("full")) == "full"
    assert plant_name(object()) == "object"
    plant = make_plant("full", torque_limit=3.0)
    cfg = plant_config(plant)
    assert cfg["kind"] == "full" and cfg["class"] == "FullPlant"
    assert cfg["torque_limit_N_m"] == 3.0 and cfg["dt_s"] == 1e-3
    assert (cfg["baumgarte_kp_per_s2"], cfg["baumgarte_kd_per_s"]) == tuple(plant.baumgarte)


def test_default_plant_dt_divides_the_period() -> None:
    for period in (1e-3, 5e-4, 2e-3, 1 / 300, 0.0123):
        dt = default_plant_dt(period)
        n = round(period / dt)
        assert dt <= 1e-3 * (1 + 1e-12) and abs(n * dt - period) < 1e-15
        assert n == 1 or period / (n - 1) > 1e-3  # the largest such step
    with pytest.raises(InvalidParameterError, match="control_dt"):
        default_plant_dt(0.0)


def test_the_page_states_the_loops_divergence_threshold() -> None:
    text = flat(section("reproducing.md", "One case: the plants and the loop"))
    assert f"`max_error` ({DEFAULT_MAX_ERROR:g} rad" in text
