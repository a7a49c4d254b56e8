"""What every study's report shares: the rows of one or more sweep folders, controller
labels, the worst end-of-rest error, a Markdown table and a matplotlib figure writer."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from delta_pin.files import atomic_write  # noqa: E402
from delta_pin.sweep import load_results  # noqa: E402

Row = dict[str, Any]

#: Labels of the controllers in tables and figures, in their order.
LABELS = {
    ("pd", "paper"): "PD",
    ("pd-bsnn", "paper"): "PD + BSNN",
    ("pid", "paper"): "PID",
    ("pd-gravity", "paper"): "PD + gravity",
    ("computed-torque", "paper"): "CT-paper",
    ("computed-torque", "full"): "CT-full",
}
ORDER = list(LABELS.values())


def load_rows(folders: Iterable[str | Path]) -> list[Row]:
    """Every row of the sweep folders, one per case id (the first folder's wins)."""
    rows: dict[str, Row] = {}
    for folder in folders:
        for row in load_results(folder).to_pylist():
            rows.setdefault(row["case_id"], row)
    if not rows:
        raise SystemExit(f"no rows in {list(folders)}")
    return list(rows.values())


def label(row: Mapping[str, Any]) -> str:
    """The controller's label; model-free controllers ignore ``controller_model``."""
    name = row["controller"]
    model = row.get("controller_model") or "paper"
    if name not in ("computed-torque", "pd-gravity"):
        model = "paper"
    return LABELS.get((name, model), f"{name} ({model})")


def ok(row: Mapping[str, Any]) -> bool:
    return row["status"] == "ok"


def worst_rest_error(row: Mapping[str, Any]) -> float | None:
    """The largest end-of-rest joint error of a run [deg] (None without one)."""
    values = [v for k, v in row.items() if k.startswith("rest_") and k.endswith("_joint_error_deg")]
    values = [v for v in values if v is not None]
    return max(values) if values else None


def max_joint_error(row: Mapping[str, Any]) -> float | None:
    values = [row.get(f"max_joint_error_{i}_deg") for i in (1, 2, 3)]
    return None if any(v is None for v in values) else max(values)  # type: ignore[type-var]


def tau_max(row: Mapping[str, Any]) -> float | None:
    values = [row.get(f"torque_max_{i}_N_m") for i in (1, 2, 3)]
    return None if any(v is None for v in values) else max(values)  # type: ignore[type-var]


def improvement(base: float | None, value: float | None) -> float | None:
    """1 - value / base in percent (None when either is missing)."""
    if base is None or value is None or not base > 0.0:
        return None
    return 100.0 * (1.0 - value / base)


def fmt(value: Any, digits: int = 4, unit: str = "") -> str:
    """A table cell: None as an em dash, floats with ``digits`` significant figures."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if isinstance(value, float):
        if value != 0.0 and (abs(value) >= 1e5 or abs(value) < 1e-3):
            return f"{value:.{max(1, digits - 1)}e}{unit}"
        return f"{value:.{digits}g}{unit}"
    return f"{value}{unit}"


def table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """A Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def save(fig: Any, path: Path) -> Path:
    """Write a figure (PNG, 120 dpi) atomically and close it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(path, "wb") as fh:
        fig.savefig(fh, format="png", dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path


def write_text(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(path, "w") as fh:
        fh.write(text)
    return path


def figure(nrows: int = 1, ncols: int = 1, size: tuple[float, float] = (7.0, 4.0)) -> Any:
    return plt.subplots(nrows, ncols, figsize=size, squeeze=False, layout="constrained")


def provenance(rows: Sequence[Row], folders: Sequence[str | Path]) -> str:
    """One paragraph: the cases, their statuses and their compute."""
    n = len(rows)
    status = {s: sum(1 for r in rows if r["status"] == s) for s in ("ok", "diverged", "error")}
    wall = sum(float(r["wall_time_s"] or 0.0) for r in rows)
    robot = sum(float(r["simulated_s"] or 0.0) for r in rows)
    versions = sorted({str(r.get("delta_pin_version")) for r in rows})
    ran = {e: sum(1 for r in rows if r.get("engine") == e) for e in ("batch", "single")}
    return (
        f"{n} cases ({status['ok']} ok, {status['diverged']} diverged, {status['error']} "
        f"error), {robot:.0f} s of robot time in {wall:.0f} s of worker time ({ran['batch']} "
        f"on the batch engine, {ran['single']} on the single-case path); delta-pin "
        f"{', '.join(versions)}; results: {', '.join(str(f) for f in folders)}.\n"
    )
