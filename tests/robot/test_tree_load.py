"""DeltaModel.load(..., geometry=False): the tree and closures built in memory
(reading.tree_description) are the full load's to the bit, without geometry or SRDF; and the
batch engine's and FullModel's models built that way give the same torques."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from delta_pin import DeltaParameters, InvalidParameterError, ModelFileError
from delta_pin.batch.prepare import _Cache
from delta_pin.batch.robot import robot_array_of
from delta_pin.dynamics.full_model import FullModel
from delta_pin.robot import reading
from delta_pin.robot.closures import closures_spec, closures_yaml, read_closures
from delta_pin.robot.model import DeltaModel
from delta_pin.robot.urdf import urdf_string

P = DeltaParameters.paper()
PERTURBED = [
    DeltaParameters(L=0.32, l=0.7),
    dataclasses.replace(P, I_act=1e-5 / 3, g=9.7, m_p=0.5),
    dataclasses.replace(P, Rb=0.13, Rp=0.05, m_fa=0.3, rod_radius=0.004, L_c=0.14, I_arm=0.02),
]
ROBOTS = [P, *PERTURBED]
MASS_MODELS = ("distributed", "lumped")


def _same(a: object, b: object) -> bool:
    return bool(np.array_equal(np.asarray(a), np.asarray(b)))


def assert_same_tree(full: DeltaModel, tree: DeltaModel) -> None:
    """Every number and name of the two models' trees and closures, bitwise."""
    a, b = full.model, tree.model
    assert (a.nq, a.nv, a.njoints, a.nframes) == (b.nq, b.nv, b.njoints, b.nframes)
    assert list(a.names) == list(b.names)
    assert list(a.parents) == list(b.parents)
    for j in range(a.njoints):
        ja, jb = a.joints[j], b.joints[j]
        assert (ja.shortname(), ja.idx_q, ja.idx_v) == (jb.shortname(), jb.idx_q, jb.idx_v)
        assert _same(a.jointPlacements[j].homogeneous, b.jointPlacements[j].homogeneous)
        ia, ib = a.inertias[j], b.inertias[j]
        assert ia.mass == ib.mass
        assert _same(ia.lever, ib.lever) and _same(ia.inertia, ib.inertia)
    for name in ("armature", "lowerPositionLimit", "upperPositionLimit", "velocityLimit",
                 "effortLimit", "damping", "friction"):  # fmt: skip
        assert _same(getattr(a, name), getattr(b, name)), name
    assert _same(a.gravity.vector, b.gravity.vector)
    for fa, fb in zip(a.frames, b.frames, strict=True):
        assert (fa.name, fa.parentJoint, fa.type) == (fb.name, fb.parentJoint, fb.type)
        assert _same(fa.placement.homogeneous, fb.placement.homogeneous)
    assert len(full.constraint_models) == len(tree.constraint_models) == 6
    for ca, cb in zip(full.constraint_models, tree.constraint_models, strict=True):
        assert (ca.name, ca.type, ca.reference_frame) == (cb.name, cb.type, cb.reference_frame)
        assert (ca.joint1_id, ca.joint2_id) == (cb.joint1_id, cb.joint2_id)
        assert _same(ca.joint1_placement.homogeneous, cb.joint1_placement.homogeneous)
        assert _same(ca.joint2_placement.homogeneous, cb.joint2_placement.homogeneous)
    assert (full.motor_joints, full.closure_pairs) == (tree.motor_joints, tree.closure_pairs)
    assert (full.params, full.mass_model) == (tree.params, tree.mass_model)
    # and Pinocchio's own (exact) comparison, once the SRDF's share is taken off the full one
    srdf_free = a.copy()
    srdf_free.referenceConfigurations = pin.StdMap_String_VectorXd()
    srdf_free.rotorInertia[:] = 0.0
    srdf_free.rotorGearRatio[:] = 1.0
    assert srdf_free == b


@pytest.mark.parametrize("mass_model", MASS_MODELS)
@pytest.mark.parametrize("params", ROBOTS, ids=["paper", "longer", "I_act", "sizes"])
def test_the_tree_is_the_full_loads(params: DeltaParameters, mass_model: str) -> None:
    full = DeltaModel.load(params, mass_model)  # type: ignore[arg-type]
    tree = DeltaModel.load(params, mass_model, geometry=False)  # type: ignore[arg-type]
    assert_same_tree(full, tree)
    assert tree.visual_model.ngeoms == tree.collision_model.ngeoms == 0
    assert len(tree.collision_model.collisionPairs) == 0
    assert len(tree.model.referenceConfigurations) == 0
    assert full.visual_model.ngeoms > 0 and len(full.model.referenceConfigurations) == 3


@st.composite
def model_errors(draw: st.DrawFn) -> DeltaParameters:
    """The paper's robot with relative errors of up to 20 % on its lengths, masses and
    inertias (what a controller's model with ``model_error`` is made of)."""
    fields = ("L", "l", "Rb", "Rp", "m_p", "m_a", "m_fa", "I_arm", "I_act", "L_c")
    changes = {k: getattr(P, k) * draw(st.floats(0.8, 1.2)) for k in fields}
    try:
        return dataclasses.replace(P, **changes)
    except InvalidParameterError:
        assume(False)
        raise


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(params=model_errors(), mass_model=st.sampled_from(MASS_MODELS))
def test_the_tree_is_the_full_loads_for_model_errors(
    params: DeltaParameters, mass_model: str
) -> None:
    full = DeltaModel.load(params, mass_model)  # type: ignore[arg-type]
    assert_same_tree(full, DeltaModel.load(params, mass_model, geometry=False))  # type: ignore[arg-type]


@pytest.mark.parametrize("params", ROBOTS, ids=["paper", "longer", "I_act", "sizes"])
def test_the_closures_dictionary_is_what_the_yaml_reads_back(
    tmp_path: Path, params: DeltaParameters
) -> None:
    path = tmp_path / "delta.yaml"
    path.write_text(closures_yaml(params), encoding="utf-8")
    assert read_closures(path) == closures_spec(params)


def test_a_bad_argument_is_the_same_error_as_the_full_loads() -> None:
    for args in (("paper",), (P, "lumpy"), (3.0,)):
        with pytest.raises(InvalidParameterError) as full:
            DeltaModel.load(*args)  # type: ignore[arg-type]
        with pytest.raises(InvalidParameterError) as tree:
            DeltaModel.load(*args, geometry=False)  # type: ignore[arg-type]
        assert str(tree.value) == str(full.value)
    with pytest.raises(InvalidParameterError, match="geometry"):
        DeltaModel.load(P, geometry="no")  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("damage", "reason"),
    [
        (lambda text: text.replace("robot", "bot"), "Pinocchio cannot read it"),
        (lambda text: text.replace('<mass value="0.29"', '<mass value="0.3"', 1), "total mass"),
    ],
    ids=["not-urdf", "mass"],
)
def test_a_bad_tree_is_the_same_model_file_error_as_from_files(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, damage, reason: str
) -> None:
    """The URDF text damaged the same way is refused by both readers for the same reason."""
    text = damage(urdf_string(P))
    urdf, yml = tmp_path / "delta.urdf", tmp_path / "delta.yaml"
    urdf.write_text(text, encoding="utf-8")
    yml.write_text(closures_yaml(P), encoding="utf-8")
    with pytest.raises(ModelFileError, match=reason) as full:
        DeltaModel.from_files(urdf, yml, P)
    monkeypatch.setattr(reading, "urdf_string", lambda p: text)
    with pytest.raises(ModelFileError, match=reason) as tree:
        DeltaModel.load(P, geometry=False)
    assert tree.value.reason.split(":")[0] == full.value.reason.split(":")[0]


STATES = [
    (np.array([0.1, -0.2, 0.3]), np.array([0.5, -1.0, 0.2]), np.array([3.0, 1.0, -2.0]), 0.0),
    (np.array([-0.3, 0.4, 0.0]), np.array([-2.0, 0.3, 1.0]), np.array([0.0, -4.0, 5.0]), 0.7),
]


@pytest.mark.parametrize("mass_model", MASS_MODELS)
@pytest.mark.parametrize("params", [P, PERTURBED[1]], ids=["paper", "I_act"])
def test_full_model_and_batch_cache_give_the_full_loads_torques(
    params: DeltaParameters, mass_model: str
) -> None:
    """FullModel's default load and the batch engine's cached model (geometry-free) give the
    torques and the robot array of the full load's model, to the bit."""
    full = DeltaModel.load(params, mass_model)  # type: ignore[arg-type]
    cached = _Cache().delta(params, mass_model)
    assert cached.visual_model.ngeoms == 0
    before = FullModel(full)
    for after in (FullModel(params=params, mass_model=mass_model), FullModel(cached)):  # type: ignore[arg-type]
        assert after.delta.visual_model.ngeoms == 0
        for q, dq, ddq, load in STATES:
            assert _same(after.inverse_dynamics(q, dq, ddq, load),
                         before.inverse_dynamics(q, dq, ddq, load))  # fmt: skip
            assert _same(after.mass_matrix(q, load), before.mass_matrix(q, load))
            assert _same(after.coriolis_matrix(q, dq, load), before.coriolis_matrix(q, dq, load))
            assert _same(after.gravity(q, load), before.gravity(q, load))
    assert _same(_Cache().robot(params, mass_model, None), robot_array_of(full))
