"""One schema for every table the package writes: a sweep's rows and Parquet copy,
``reproduce``'s metrics (:meth:`~delta_pin.paper.reproduce.Reproduction.rows`), one run's
metrics (:func:`metric_columns`).

Column names are lower-case words joined by ``_``, without dots, ending in their unit as
the documentation spells units: ``_s``, ``_m``, ``_cm``, ``_deg``, ``_rad``, ``_rad_per_s``,
``_N_m``, ``_N_m_s_per_rad``, ``_Hz``, ``_kg``; counts and names have none. A sweep's knob
keeps its spec key (``encoder.bits``, ``friction.coulomb_Nm``: the input format, on which
the case ids depend); its column is :func:`column_name` of it (``encoder_bits``,
``friction_coulomb_N_m``). Every column has an Arrow type (:func:`column_type`), so a
column with no value in one folder keeps its type and folders read as one
``pyarrow.dataset``. pyarrow is imported only by :func:`arrow_table`.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from .errors import InvalidParameterError

__all__ = [
    "SCHEMA_VERSION",
    "METRIC_COLUMNS",
    "column_name",
    "column_type",
    "knob_columns",
    "metric_columns",
    "arrow_table",
]

#: The version of the column names and types (2: units spelt out, no dots, typed columns).
SCHEMA_VERSION = 2

#: Unit spellings of the spec keys and the column spelling of each, tried in this order on
#: the end of a key.
_UNITS = (("_Nms_rad", "_N_m_s_per_rad"), ("_Nm", "_N_m"), ("_rad_s", "_rad_per_s"), ("_hz", "_Hz"))

#: The metric columns of a run, in order (a sweep's row has them after its status).
METRIC_COLUMNS: tuple[str, ...] = (
    "rmse_cartesian_cm",
    "rmse_joint_deg",
    "max_cartesian_error_cm",
    "max_joint_error_1_deg",
    "max_joint_error_2_deg",
    "max_joint_error_3_deg",
    "torque_rms_1_N_m",
    "torque_rms_2_N_m",
    "torque_rms_3_N_m",
    "torque_max_1_N_m",
    "torque_max_2_N_m",
    "torque_max_3_N_m",
)

_STRING = (
    "case_id status error_type error engine run_file config_json delta_pin_version host "
    "finished_utc cycle_sha256 plant controller controller_model mass_model integrator "
    "payload_schedule cycle label"
).split()
_INT = "case_index n_samples pid scenario seed payload_seed encoder_seed encoder_bits".split()
_TYPES: dict[str, str] = {
    **dict.fromkeys(_STRING, "string"),
    **dict.fromkeys(_INT, "int64"),
    "diverged": "bool",
}
#: Name endings of float columns (units), and prefixes of float groups.
_FLOAT_ENDINGS = (
    "_s", "_m", "_cm", "_deg", "_rad", "_rad_per_s", "_N_m", "_N_m_s_per_rad", "_Hz", "_kg",
    "_percent", "_scale",
)  # fmt: skip
_FLOAT_PREFIXES = ("model_error_",)


def column_name(key: str) -> str:
    """The column of a row key: dots to ``_`` and the unit spelt as the documentation does
    (``encoder.velocity_noise_rad_s`` -> ``encoder_velocity_noise_rad_per_s``,
    ``torque_limit_Nm`` -> ``torque_limit_N_m``, ``control_rate_hz`` -> ``control_rate_Hz``);
    a name already in that form is returned as it is."""
    name = key.replace(".", "_")
    for old, new in _UNITS:
        if name.endswith(old):
            return name[: -len(old)] + new
    return name


def knob_columns(config: Mapping[str, Any]) -> dict[str, Any]:
    """A case's knobs {spec key: value} as columns {:func:`column_name`: value}.

    Raises:
        InvalidParameterError: two keys that give one column (``a.b`` and ``a_b``).
    """
    out: dict[str, Any] = {}
    keys: dict[str, str] = {}
    for key, value in config.items():
        name = column_name(key)
        if name in keys:
            raise InvalidParameterError(
                key, value, f"a knob whose column is not {keys[name]!r}'s too ({name!r})"
            )
        keys[name] = key
        out[name] = value
    return out


def column_type(name: str) -> str | None:
    """The Arrow type alias (``"float64"``, ``"int64"``, ``"string"``, ``"bool"``) of a
    column, from its name; ``None`` for a column whose type its values decide (a
    controller option)."""
    if name in _TYPES:
        return _TYPES[name]
    if name.endswith(_FLOAT_ENDINGS) or name.startswith(_FLOAT_PREFIXES):
        return "float64"
    return None


def metric_columns(metrics: Any) -> dict[str, Any]:
    """The columns of one run's :class:`~delta_pin.sim.metrics.Metrics`: the
    :data:`METRIC_COLUMNS` (torques ``None`` for a run without them) and, per rest,
    ``rest_<name>_joint_error_deg`` and ``rest_<name>_cartesian_error_cm`` (``None`` for a
    rest with no sample in its window)."""
    m = metrics
    row: dict[str, Any] = {
        "rmse_cartesian_cm": m.rmse_cartesian_cm,
        "rmse_joint_deg": m.rmse_joint_deg,
        "max_cartesian_error_cm": m.max_cartesian_error_cm,
    }
    for i in range(3):
        row[f"max_joint_error_{i + 1}_deg"] = float(m.max_joint_error_deg[i])
    for i in range(3):
        row[f"torque_rms_{i + 1}_N_m"] = None if m.torque_rms is None else float(m.torque_rms[i])
    for i in range(3):
        row[f"torque_max_{i + 1}_N_m"] = None if m.torque_max is None else float(m.torque_max[i])
    for rest in m.steady_state:
        label = rest.name or f"segment{rest.index}"
        ok = rest.n_samples > 0
        row[f"rest_{label}_joint_error_deg"] = rest.joint_error_deg if ok else None
        row[f"rest_{label}_cartesian_error_cm"] = rest.cartesian_error_cm if ok else None
    return row


def arrow_table(rows: Sequence[Mapping[str, Any]], first: Iterable[str] = ()) -> Any:
    """A ``pyarrow.Table`` of ``rows``: the columns ``first``, then the others in order of
    first appearance, each of its :func:`column_type` (a missing value is null; a column
    of no declared type takes its values' type, ``string`` when all are null). A column
    whose values do not fit one type (a controller option that is a number here and a
    string there) is stored as JSON text. The schema's metadata records
    :data:`SCHEMA_VERSION`."""
    import pyarrow as pa

    names = list(dict.fromkeys(first))
    known = set(names)
    for row in rows:
        for key in row:
            if key not in known:
                known.add(key)
                names.append(key)
    arrays, fields = [], []
    for name in names:
        values = [row.get(name) for row in rows]
        alias = column_type(name)
        try:
            array = pa.array(values, type=None if alias is None else pa.type_for_alias(alias))
        except (pa.ArrowInvalid, pa.ArrowTypeError):
            array = pa.array([None if v is None else json.dumps(v) for v in values], pa.string())
        if pa.types.is_null(array.type):
            array = array.cast(pa.string())
        arrays.append(array)
        fields.append(pa.field(name, array.type))
    schema = pa.schema(fields, metadata={"delta_pin.schema": str(SCHEMA_VERSION)})
    return pa.Table.from_arrays(arrays, schema=schema)
