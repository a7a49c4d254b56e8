"""Figures the pages state about the two dynamics models, computed here from the models.

Each test reads the sentence from its page (docs/reproducing.md, docs/dynamics.md) and
recomputes the figure it states, so that neither can change without the other.
"""

from __future__ import annotations

import re

import numpy as np
from pages import flat, page

from delta_pin import PaperModel, default_cycle
from delta_pin import kinematics as kin
from delta_pin.dynamics import FullPlant

REPRODUCING = page("reproducing.md")
DYNAMICS = page("dynamics.md")


def test_gravity_load_on_the_default_cycle_is_as_stated() -> None:
    m = re.search(r"gravity needs ([\d.]+) to ([\d.]+) N m per motor", flat(REPRODUCING))
    assert m, "docs/reproducing.md no longer states the gravity load"
    traj = default_cycle()
    x, _, _ = traj.sample(np.arange(0.0, traj.duration, 1e-3))
    g = np.abs(PaperModel().gravity(kin.inverse_kinematics(x), 0.0))
    assert (f"{g.min():.2f}", f"{g.max():.2f}") == m.groups()


def test_distributed_mass_matrix_is_smaller_than_the_papers_by_the_stated_range() -> None:
    text = flat(DYNAMICS)
    assert "the distributed M(q) is *smaller* than the paper's everywhere" in text
    m = re.search(r"\*smaller\*.*? by (\d+) to (\d+) % \(relative Frobenius", text)
    assert m, "docs/dynamics.md no longer states the range"
    q = kin.inverse_kinematics(kin.sample_workspace(300, seed=0))
    paper = PaperModel().mass_matrix(q, 0.0)
    plant = FullPlant(mass_model="distributed")
    full = np.array([plant.reduced_mass_matrix(qq) for qq in q])
    assert np.linalg.eigvalsh(paper - full).min() > 0.0
    rel = np.linalg.norm(full - paper, axis=(1, 2)) / np.linalg.norm(paper, axis=(1, 2))
    assert (f"{100 * rel.min():.0f}", f"{100 * rel.max():.0f}") == m.groups()
