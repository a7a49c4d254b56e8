"""One loader: ``DeltaModel.load`` and ``delta_pin.load`` give the same Pinocchio objects (the
SRDF's reference configurations and collision pairs included), the SRDF leaves the dynamics
bit for bit as the URDF and closures file give them, and for other parameters each file is
written once and read once, never into the package's own ``urdf/`` folder."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

import delta_pin
import delta_pin.robot.model as robot_model
from delta_pin import DeltaModel, DeltaParameters, FullPlant, ModelFileError
from delta_pin.robot.closures import closures_yaml
from delta_pin.robot.files import model_dir, model_files
from delta_pin.robot.reading import read_description, read_srdf
from delta_pin.robot.srdf import disabled_collision_pairs
from delta_pin.robot.urdf import urdf_string
from delta_pin.robot.write import write_description

#: Another robot; its I_act has more digits than the SRDF writes (15), the closures file all.
OTHER = DeltaParameters(L=0.32, l=0.7, I_act=1e-5 / 3)

CASES = [(None, "distributed"), (None, "lumped"), (OTHER, "distributed")]


def _pairs(geom: pin.GeometryModel) -> set[tuple[str, str]]:
    names = [g.name for g in geom.geometryObjects]
    return {(names[cp.first], names[cp.second]) for cp in geom.collisionPairs}


def _configs(model: pin.Model) -> dict[str, np.ndarray]:
    return {e.key(): np.array(e.data()) for e in model.referenceConfigurations}


def assert_same(a: DeltaModel, b: DeltaModel) -> None:
    """Every field of the two models and their geometry and closures, to the bit."""
    ma, mb = a.model, b.model
    assert (ma.nq, ma.nv, ma.njoints, ma.nframes) == (mb.nq, mb.nv, mb.njoints, mb.nframes)
    assert list(ma.names) == list(mb.names)
    for j in range(ma.njoints):
        ja, jb = ma.joints[j], mb.joints[j]
        assert (ja.shortname(), ja.idx_q, ja.idx_v) == (jb.shortname(), jb.idx_q, jb.idx_v)
        assert ma.parents[j] == mb.parents[j]
        np.testing.assert_array_equal(
            ma.jointPlacements[j].homogeneous, mb.jointPlacements[j].homogeneous
        )
        np.testing.assert_array_equal(
            ma.inertias[j].toDynamicParameters(), mb.inertias[j].toDynamicParameters()
        )
    for fa, fb in zip(ma.frames, mb.frames, strict=True):
        assert (fa.name, fa.parentJoint, fa.parentFrame, fa.type) == (
            fb.name,
            fb.parentJoint,
            fb.parentFrame,
            fb.type,
        )
        np.testing.assert_array_equal(fa.placement.homogeneous, fb.placement.homogeneous)
        np.testing.assert_array_equal(
            fa.inertia.toDynamicParameters(), fb.inertia.toDynamicParameters()
        )
    for field in (
        "armature",
        "rotorInertia",
        "rotorGearRatio",
        "lowerPositionLimit",
        "upperPositionLimit",
        "velocityLimit",
        "effortLimit",
        "damping",
        "friction",
    ):
        np.testing.assert_array_equal(getattr(ma, field), getattr(mb, field), err_msg=field)
    np.testing.assert_array_equal(ma.gravity.vector, mb.gravity.vector)
    ca, cb = _configs(ma), _configs(mb)
    assert sorted(ca) == sorted(cb)
    for name in ca:
        np.testing.assert_array_equal(ca[name], cb[name], err_msg=name)
    for ga, gb in ((a.collision_model, b.collision_model), (a.visual_model, b.visual_model)):
        assert [g.name for g in ga.geometryObjects] == [g.name for g in gb.geometryObjects]
        assert [g.parentJoint for g in ga.geometryObjects] == [
            g.parentJoint for g in gb.geometryObjects
        ]
        assert len(ga.collisionPairs) == len(gb.collisionPairs)
        assert _pairs(ga) == _pairs(gb)
    for cma, cmb in zip(a.constraint_models, b.constraint_models, strict=True):
        assert (cma.name, cma.type, cma.joint1_id, cma.joint2_id) == (
            cmb.name,
            cmb.type,
            cmb.joint1_id,
            cmb.joint2_id,
        )
        np.testing.assert_array_equal(
            cma.joint1_placement.homogeneous, cmb.joint1_placement.homogeneous
        )
        np.testing.assert_array_equal(
            cma.joint2_placement.homogeneous, cmb.joint2_placement.homogeneous
        )
    assert (a.params, a.mass_model, a.motor_joints, a.closure_pairs) == (
        b.params,
        b.mass_model,
        b.motor_joints,
        b.closure_pairs,
    )


def _bare(params: DeltaParameters | None, mass_model: Any, folder: Path) -> DeltaModel:
    """The URDF and closures file without the SRDF (what DeltaModel.load gave before)."""
    if params is None:
        f = model_files()
        return DeltaModel.from_files(f["urdf"], f["yaml"], None, mass_model)
    urdf, yml = folder / "delta.urdf", folder / "delta.yaml"
    urdf.write_text(urdf_string(params))
    yml.write_text(closures_yaml(params))
    return DeltaModel.from_files(urdf, yml, params, mass_model)


@pytest.mark.parametrize(("params", "mass_model"), CASES)
def test_both_loaders_give_the_same_model(params: Any, mass_model: Any) -> None:
    a = DeltaModel.load(params, mass_model)
    robot = delta_pin.load(params, mass_model)
    b = robot.delta
    assert b.model is robot.model and b.collision_model is robot.collision_model
    assert a.model is not b.model
    assert_same(a, b)
    p = a.params
    assert sorted(_configs(a.model)) == ["home", "pick", "place"]
    for q in _configs(a.model).values():
        assert a.check_closed(q, 1e-12) <= 1e-12
    motors = np.zeros(a.model.nv)
    motors[a.motor_v] = p.I_act
    np.testing.assert_array_equal(a.model.armature, motors)  # the closures file's, exact
    np.testing.assert_allclose(a.model.rotorInertia, motors, rtol=1e-14, atol=0.0)
    np.testing.assert_array_equal(np.array(a.model.rotorGearRatio)[a.motor_v], 1.0)


def test_the_srdf_removes_its_pairs_and_nothing_else(tmp_path: Path) -> None:
    """37 of the tree's 55 pairs stay: those not between two links the SRDF names."""
    bare, dm = _bare(None, "distributed", tmp_path), DeltaModel.load()
    assert (len(bare.collision_model.collisionPairs), len(dm.collision_model.collisionPairs)) == (
        55,
        37,
    )
    links = {
        g.name: dm.model.frames[g.parentFrame].name for g in dm.collision_model.geometryObjects
    }
    disabled = {frozenset((a, b)) for a, b, _ in disabled_collision_pairs()}
    kept = {(a, b) for a, b in _pairs(bare.collision_model)
            if frozenset((links[a], links[b])) not in disabled}  # fmt: skip
    assert _pairs(dm.collision_model) == kept


def test_the_default_robot_is_pinocchios_reading_of_the_shipped_files() -> None:
    f = model_files()
    model = pin.buildModelFromUrdf(str(f["urdf"]))
    geom = pin.buildGeomFromUrdf(model, str(f["urdf"]), pin.GeometryType.COLLISION)
    geom.addAllCollisionPairs()
    pin.removeCollisionPairs(model, geom, str(f["srdf"]))
    pin.loadReferenceConfigurations(model, str(f["srdf"]), False)
    dm = DeltaModel.load()
    assert _pairs(geom) == _pairs(dm.collision_model)
    ours = _configs(dm.model)
    theirs = _configs(model)
    assert sorted(ours) == sorted(theirs)
    for name in ours:
        np.testing.assert_array_equal(ours[name], theirs[name])


def _plant_bits(dm: DeltaModel) -> bytes:
    plant = FullPlant(dm)
    for _ in range(200):
        plant.step(np.array([0.3, -0.2, 0.1]))
    q = np.array([0.1, 0.2, -0.1])
    return b"".join(
        np.ascontiguousarray(x).tobytes()
        for x in (
            plant.q,
            plant.v,
            plant.reduced_mass_matrix(q),
            plant.forward_dynamics(q, np.array([0.5, -0.3, 0.2]), np.array([1.0, -1.5, 2.0])),
        )
    )


@pytest.mark.parametrize(("params", "mass_model"), CASES)
def test_the_srdf_changes_no_dynamics(params: Any, mass_model: Any, tmp_path: Path) -> None:
    """The plant on either loader's model steps to the same bits as on the URDF and closures
    file alone; M(q) and the constrained dynamics of the trees agree bit for bit."""
    bare = _bare(params, mass_model, tmp_path)
    a, b = DeltaModel.load(params, mass_model), delta_pin.load(params, mass_model).delta
    assert len(_configs(bare.model)) == 0
    expected = _plant_bits(bare)
    assert _plant_bits(a) == expected
    assert _plant_bits(b) == expected
    rng = np.random.default_rng(3)
    q = a.assemble(np.array([0.2, -0.1, 0.4]))
    v, tau = rng.uniform(-1, 1, 21), rng.uniform(-1, 1, 21)
    results = []
    for dm in (bare, a, b):
        m, d = dm.model, dm.model.createData()
        datas = dm.create_constraint_datas()
        pin.initConstraintDynamics(m, d, dm.constraint_models, datas)
        acc = pin.constraintDynamics(m, d, q, v, tau, dm.constraint_models, datas)
        results.append((pin.crba(m, m.createData(), q).tobytes(), acc.tobytes()))
    assert results[0] == results[1] == results[2]


class _Counts:
    """Calls of the writer, the generators and the readers the loader uses."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.written: list[Path] = []
        self.calls: dict[str, int] = {}
        self.read_urdf: list[str] = []
        for name in ("write_text_atomic", "_write_plain"):  # a user's folder; a private one
            monkeypatch.setattr(robot_model, name, self._writer(getattr(robot_model, name)))
        for name in (
            "urdf_string",
            "closures_yaml",
            "srdf_string",
            "read_description",
            "read_srdf",
        ):
            monkeypatch.setattr(robot_model, name, self._counted(name, getattr(robot_model, name)))
        build = pin.buildModelFromUrdf

        def build_model(path: str, *args: Any) -> pin.Model:
            self.read_urdf.append(path)
            return build(path, *args)

        monkeypatch.setattr(pin, "buildModelFromUrdf", build_model)

    def _writer(self, write: Any) -> Any:
        def writer(path: Any, text: str) -> Path:
            self.written.append(Path(path))
            return Path(write(path, text))

        return writer

    def _counted(self, name: str, function: Any) -> Any:
        def counted(*args: Any, **kwargs: Any) -> Any:
            self.calls[name] = self.calls.get(name, 0) + 1
            return function(*args, **kwargs)

        return counted


@pytest.mark.parametrize(
    "loader", [DeltaModel.load, delta_pin.load], ids=["DeltaModel", "delta_pin"]
)
def test_other_parameters_write_each_file_once_and_read_it_once(
    loader: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    counts = _Counts(monkeypatch)
    loader(OTHER)
    assert sorted(p.name for p in counts.written) == ["delta.srdf", "delta.urdf", "delta.yaml"]
    folder = counts.written[0].parent
    assert all(p.parent == folder for p in counts.written)  # one folder, removed after
    assert not folder.exists()
    assert folder.resolve() != model_dir().resolve()
    assert counts.calls == {
        "urdf_string": 1,
        "closures_yaml": 1,
        "read_description": 1,
        "srdf_string": 1,
        "read_srdf": 1,
    }
    assert counts.read_urdf == [str(folder / "delta.urdf")]


@pytest.mark.parametrize(
    "loader", [DeltaModel.load, delta_pin.load], ids=["DeltaModel", "delta_pin"]
)
def test_the_paper_robot_reads_the_shipped_files_once(
    loader: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    counts = _Counts(monkeypatch)
    loader()
    assert counts.written == []
    assert counts.calls == {"read_description": 1}  # read_srdf is called inside it
    assert counts.read_urdf == [str(model_files()["urdf"])]


def _snapshot(folder: Path) -> dict[str, tuple[int, str]]:
    return {
        p.name: (p.stat().st_mtime_ns, hashlib.sha256(p.read_bytes()).hexdigest())
        for p in sorted(folder.iterdir())
    }


def test_nothing_is_written_into_the_packages_model_folder(tmp_path: Path) -> None:
    before = _snapshot(model_dir())
    DeltaModel.load(OTHER)
    delta_pin.load(OTHER, "lumped")
    DeltaModel.load()
    write_description(tmp_path / "out", OTHER)
    assert _snapshot(model_dir()) == before
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        "delta.srdf",
        "delta.urdf",
        "delta.yaml",
    ]


def test_generated_files_read_back_as_the_loaded_model(tmp_path: Path) -> None:
    """write_description's files, read by from_files, are the model DeltaModel.load gives."""
    paths = write_description(tmp_path, OTHER)
    back = DeltaModel.from_files(
        paths["delta.urdf"], paths["delta.yaml"], OTHER, "distributed", paths["delta.srdf"]
    )
    assert_same(back, DeltaModel.load(OTHER))


def test_a_refused_srdf_leaves_the_armature(tmp_path: Path) -> None:
    paths = write_description(tmp_path)
    text = paths["delta.srdf"].read_text()
    paths["delta.srdf"].write_text(text.replace('mass="3.8e-06"', 'mass="4e-06"', 1))
    d = read_description(paths["delta.urdf"], paths["delta.yaml"], DeltaParameters.paper())
    armature = np.array(d.model.armature).copy()
    with pytest.raises(ModelFileError, match="armature"):
        read_srdf(d.model, d.collision_model, paths["delta.srdf"])
    np.testing.assert_array_equal(d.model.armature, armature)
    with pytest.raises(ModelFileError, match="no such file"):
        read_srdf(d.model, d.collision_model, tmp_path / "none.srdf")
