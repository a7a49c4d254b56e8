"""The paper's numbers: Tables IV (scenario 1) and V (scenario 2), and display names."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "PaperRow",
    "paper_row_dict",
    "PAPER_TABLES",
    "TABLE_NAMES",
    "CONTROLLER_LABELS",
    "label",
]


@dataclass(frozen=True)
class PaperRow:
    """One row of the paper's Tables IV-V: RMSE_C [cm], its improvement over PD [%],
    RMSE_J [deg], its improvement [%]."""

    rmse_c_cm: float
    improvement_c: float
    rmse_j_deg: float
    improvement_j: float


#: The paper's Tables IV (scenario 1) and V (scenario 2).
PAPER_TABLES: dict[int, dict[str, PaperRow]] = {
    1: {
        "pd": PaperRow(0.0239, 0.0, 0.0614, 0.0),
        "pd-bsnn": PaperRow(0.0067, 71.81, 0.0138, 77.61),
    },
    2: {
        "pd": PaperRow(0.0343, 0.0, 0.0674, 0.0),
        "pd-bsnn": PaperRow(0.0214, 37.67, 0.0450, 33.16),
    },
}
#: The paper's table of each scenario.
TABLE_NAMES: dict[int, str] = {1: "Table IV", 2: "Table V"}
#: Display names of the controllers.
CONTROLLER_LABELS: dict[str, str] = {
    "pd": "PD",
    "pd-bsnn": "PD BSNN",
    "pid": "PID",
    "pd-gravity": "PD + gravity",
    "computed-torque": "Computed torque",
}


def label(controller: str) -> str:
    """The display name of a controller (its name when it has none)."""
    return CONTROLLER_LABELS.get(controller, controller)


def paper_row_dict(row: PaperRow) -> dict[str, float]:
    """A row of the paper's tables as ``results.json`` holds it: each name says its unit."""
    return {
        "rmse_c_cm": row.rmse_c_cm,
        "improvement_c_percent": row.improvement_c,
        "rmse_j_deg": row.rmse_j_deg,
        "improvement_j_percent": row.improvement_j,
    }
