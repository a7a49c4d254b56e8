"""reproduce's progress shows its last stage: after the runs' steps the bar reads "figures and
playbacks k/N" until the last file is written (it sat at 100 % while they were drawn)."""

from __future__ import annotations

import io
import re
from pathlib import Path

import pytest

from delta_pin import load_cycle
from delta_pin.paper.reproduce import reproduce

CYCLE = """start = [0.0, 0.0, -0.62]
[[segments]]
type = "move"
to = [0.03, 0.0, -0.64]
duration = 0.3
[[segments]]
type = "rest"
duration = 0.2
payload = true
"""


@pytest.mark.slow
@pytest.mark.parametrize("workers", [1, 2])
def test_the_bar_counts_the_figures_and_playbacks(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], workers: int
) -> None:
    (tmp_path / "c.toml").write_text(CYCLE)
    cycle = load_cycle(tmp_path / "c.toml")
    reproduce(
        tmp_path / "out", plants=("simplified",), scenarios=(1,), trajectory=cycle,
        stream=io.StringIO(), workers=workers,
    )  # fmt: skip
    err = capsys.readouterr().err
    n = 2 + 2 + 2  # figs 4 and 5, the scenario's errors and torques, a playback per run
    shown = [int(k) for k in re.findall(rf"figures and playbacks (\d+)/{n}", err)]
    assert shown and shown[-1] == n and shown == sorted(shown), err[-2000:]
    assert len(list((tmp_path / "out").glob("*.png"))) == 4
    assert len(list((tmp_path / "out" / "runs").glob("*.html"))) == 2
