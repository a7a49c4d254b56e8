"""DeltaParameters: physical bounds, the geometry the robot needs and the types it takes (the
table of bounds in docs/model.md is written from BOUNDS by scripts/tables.py)."""

from __future__ import annotations

import math
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hostile import log_uniform
from hypothesis import given, settings
from hypothesis import strategies as st

from delta_pin import kinematics as kin
from delta_pin.errors import InvalidParameterError
from delta_pin.robot.parameters import (
    BOUNDS,
    HOME_MIN_MEASURE,
    DeltaParameters,
    as_params,
    bound_text,
)

ROOT = Path(__file__).resolve().parents[2]
P = DeltaParameters.paper()


@pytest.mark.parametrize("name", list(BOUNDS))
def test_just_outside_the_bounds_is_refused_naming_the_field(name: str) -> None:
    lo, hi, unit = BOUNDS[name]
    for value in (lo - max(abs(lo), 1.0) * 1e-9, hi + max(abs(hi), 1.0) * 1e-9, 1e308, -1e308):
        with pytest.raises(InvalidParameterError) as info:
            DeltaParameters(**{name: value})
        assert info.value.name == name
        assert bound_text(name) in str(info.value) and unit in str(info.value)


@pytest.mark.parametrize(
    "value", [np.float32(0.3), np.float64(0.3), Fraction(3, 10), np.array(0.3), 0.3]
)
def test_numbers_of_every_real_type_are_taken(value: Any) -> None:
    p = DeltaParameters(L=value)
    assert type(p.L) is float and p.L == pytest.approx(0.3, rel=1e-7)
    assert DeltaParameters(g=np.int64(9)).g == 9.0
    assert DeltaParameters(m_p=np.float16(0.25)).m_p == 0.25


@pytest.mark.parametrize("value", ["0.3", 0.3 + 0j, np.complex128(0.3), True, None, [0.3]])
def test_what_is_not_a_real_number_is_refused(value: Any) -> None:
    with pytest.raises(InvalidParameterError) as info:
        DeltaParameters(L=value)
    assert info.value.name == "L"


def test_unknown_fields_name_the_valid_ones() -> None:
    for make in (lambda: DeltaParameters(Lc=0.1), lambda: P.replace(mass=1.0)):
        with pytest.raises(InvalidParameterError) as info:
            make()
        assert "Lc" in str(info.value) or "mass" in str(info.value)
        assert "L_c" in info.value.valid and "rod_spacing" in info.value.valid
    with pytest.raises(InvalidParameterError):
        DeltaParameters(*range(16))
    assert DeltaParameters(0.3, 0.624) == P


def test_the_home_pose_must_exist_and_be_away_from_singularities() -> None:
    reach = P.Rb + P.L - P.Rp
    with pytest.raises(InvalidParameterError, match=r"\|Rb \+ L - Rp\|") as info:
        DeltaParameters(Rp=P.Rb + P.L + 0.7)  # reach = -0.7, |reach| > l
    assert info.value.name == "l"
    with pytest.raises(InvalidParameterError, match="parallel") as info:
        DeltaParameters(Rp=P.Rb + P.L)  # forearms vertical at home: all parallel
    assert info.value.name == "l"
    with pytest.raises(InvalidParameterError, match="serial"):
        DeltaParameters(l=reach * (1.0 + 1e-6))  # forearms in line with the arms at home
    assert DeltaParameters(l=reach / math.sqrt(1.0 - 0.02**2)).home_measures[0] >= 0.0199


@settings(max_examples=200, deadline=None)
@given(
    L=log_uniform(1e-3, 100.0),
    Rb=log_uniform(1e-3, 100.0),
    Rp=log_uniform(1e-3, 100.0),
    stretch=st.floats(1.0, 30.0),
)
def test_home_measures_are_the_kinematics(L: float, Rb: float, Rp: float, stretch: float) -> None:
    """The closed form of the home pose's measures equals singularity_measures at q = 0, and
    DeltaParameters accepts exactly the robots whose home measures reach HOME_MIN_MEASURE."""
    l_rod = min(100.0, max(1e-3, abs(Rb + L - Rp) * stretch))
    kw = {"L": L, "Rb": Rb, "Rp": Rp, "l": l_rod, "L_c": 0.5 * L, "I_arm": 1e4}
    if not abs(Rb + L - Rp) < l_rod:
        with pytest.raises(InvalidParameterError):
            DeltaParameters(**kw)
        return
    try:
        p = DeltaParameters(**kw)
    except InvalidParameterError as exc:
        assert exc.name == "l" and "home pose" in str(exc)
        s = (Rb + L - Rp) / l_rod
        c = math.sqrt(1.0 - s * s)
        assert min(c, 1.5 * math.sqrt(3.0) * s * s * c) < HOME_MIN_MEASURE
        return
    m = kin.singularity_measures(np.zeros(3), p)
    serial, parallel = p.home_measures
    np.testing.assert_allclose(m.serial, serial, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(m.parallel, parallel, rtol=1e-9, atol=1e-12)
    assert min(serial, parallel) >= HOME_MIN_MEASURE
    x0 = kin.forward_kinematics(np.zeros(3), p)
    np.testing.assert_allclose(x0, [0.0, 0.0, p.home_height], atol=1e-12 * p.size)
    assert np.linalg.norm(x0) <= p.size


def test_as_params() -> None:
    assert as_params(None) == P and as_params(P) is P
    with pytest.raises(InvalidParameterError, match="params"):
        as_params({"L": 0.3})
