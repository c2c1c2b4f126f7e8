"""Shared fixtures: small decks written as TOML text, the way users write them."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

# Hypothesis profiles: "ci" (the default, and what .ci/run selects) is derandomized, so a run
# of the suite draws the same examples every time; "dev" draws ten times more, at random, for
# a developer hunting for new failures: HYPOTHESIS_PROFILE=dev python3 -m pytest tests/cli/test_deck_fuzz.py
_HEALTH = [HealthCheck.function_scoped_fixture, HealthCheck.too_slow]
settings.register_profile("ci", derandomize=True, database=None, max_examples=80, deadline=None,
                          suppress_health_check=_HEALTH, print_blob=True)
settings.register_profile("dev", max_examples=800, deadline=None, suppress_health_check=_HEALTH)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

REPOSITORY = Path(__file__).resolve().parents[1]
CASES = REPOSITORY / "cases"
"""The shipped decks; every test that runs one takes its path from here."""
CASE_DECKS = sorted(CASES.glob("*.toml"))
INDENTATION_CASE = CASES / "indentation.toml"
"""The paper's Fig. 3 case (brittle indentation)."""

# The suite runs on small meshes; keep numba's on-disk cache inside the checkout unless told.
os.environ.setdefault("NUMBA_CACHE_DIR", str(REPOSITORY / ".numba_cache"))

SMALL_DECK = """\
[meta]
title = "small elastic indentation"
seed = 1
[geometry]
kind = "layer"
length = "12 m"
thickness = "2 m"
[mesh]
kind = "crossed"
size = "0.5 m"
[material]
density = "2000 kg/m^3"
youngs_modulus = "3500 MPa"
poissons_ratio = 0.35
[fracture]
scheme = "elastic"
[interface]
normal_stiffness = "1e10 Pa/m"
shear_stiffness = "1e10 Pa/m"
friction = 0.577
adhesion = "0 Pa"
[indenter]
width = "2.4 m"
velocity = "0.1 m/s"
contact = "frictional"
[boundary]
base = "bonded"
sides = "roller"
[solver]
end_time = "0.004 s"
[output]
frames = 4
history_points = 50
"""


@pytest.fixture
def small_deck(tmp_path: Path) -> Path:
    """A valid elastic indentation deck on a coarse mesh (a few hundred elements)."""
    path = tmp_path / "small.toml"
    path.write_text(SMALL_DECK, encoding="utf-8")
    return path


# A 1 m Brazilian disc between bonded jaws of chord 0.1 m (deck and model tests)
DISC_DECK = """\
[geometry]
kind = "disc"
diameter = "1 m"
[mesh]
kind = "unstructured"
size = "0.05 m"
[material]
density = "2000 kg/m^3"
youngs_modulus = "3500 MPa"
poissons_ratio = 0.35
[indenter]
width = "10 cm"
velocity = "0.01 m/s"
contact = "bonded"
[solver]
end_time = "0.01 s"
"""


def load_model(text: str, tmp_path: Path, overrides=(), name: str = "deck.toml"):
    """Write ``text`` to a deck file, load and build it; return (deck, model)."""
    from fragdem.deck import load_deck
    from fragdem.model import build_model

    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    deck = load_deck(path, list(overrides))
    return deck, build_model(deck, deck_path=path)


COARSE_FIG3 = ("mesh.size=0.2", "solver.end_time=0.03 s")
"""The Fig. 3 case coarsened for tests: a 0.2 m mesh, 30 ms (some 170 crack insertions)."""


def coarse_fig3_solver():
    """A Solver of the coarse Fig. 3 case (``COARSE_FIG3``), not yet stepped."""
    from fragdem.deck import load_deck
    from fragdem.model import build_model
    from fragdem.solver import Solver

    deck = load_deck(INDENTATION_CASE, list(COARSE_FIG3))
    return Solver(build_model(deck, deck_path=INDENTATION_CASE))


def _rows_within(lists, x, changed, triangles, n_rows):
    """The rows (of the first ``n_rows``) whose node lies within cutoff + skin + L of a node of
    ``changed``, L the longest current edge of the elements with a corner in ``changed``, and
    each row's distance to the nearest changed node: the reach of
    ``ContactLists.rows_near``'s docstring, by brute force over every row and element."""
    nodes = lists.row_node_buffer[:n_rows]
    at = np.isin(triangles, changed).any(axis=1)
    corners = x[triangles[at]]
    longest = np.linalg.norm(corners - np.roll(corners, 1, axis=1), axis=2).max()
    reach = lists.candidates.cutoff + lists.law.skin + longest
    distance = np.linalg.norm(x[nodes][:, None, :] - x[changed][None, :, :], axis=2).min(axis=1)
    return np.flatnonzero(distance <= reach), distance


@pytest.fixture(scope="session")
def coarse_fig3_run():
    """The coarse Fig. 3 case run to its end once per test session, shared by the tests that
    look at it (it takes a while): ``.solver`` at the end (do not step it further);
    ``.insertions``, one row per crack insertion: (insertion energy over the rows near the
    change, the same over all rows, rows near, all rows, the same over the changed nodes' own
    rows alone), from the contact energy evaluated before and after each insertion in those
    ways (the run itself uses the first); ``.energies`` the contact energies evaluated
    (near, all); ``.reach``, one row per call of ``rows_near``: (rows it returned, rows
    within its documented reach by brute force (``_rows_within``), whether the two sets are
    equal)."""
    from types import SimpleNamespace

    solver = coarse_fig3_solver()
    lists = solver.contact
    local_energy, rows_near = lists.energy, lists.rows_near
    evaluations, reach, distances = [], [], {}

    def near_and_brute_force(x, changed, triangles, node_elem_range, node_elem_id, n_rows=None):
        rows = rows_near(x, changed, triangles, node_elem_range, node_elem_id, n_rows)
        expected, distance = _rows_within(lists, x, changed, triangles, lists.n_rows if n_rows is None else n_rows)
        reach.append((rows.size, expected.size, np.array_equal(rows, expected)))
        distances[id(rows)] = (rows, distance[rows])    # rows kept alive: the id is not reused
        return rows

    def local_and_full(contact, x, travel, loading, rows=None, platen_state=None):
        local = local_energy(contact, x, travel, loading, rows, platen_state)
        everything = contact.boundary_nodes.size
        kept, distance = distances.pop(id(rows))
        assert kept is rows
        own = rows[distance == 0.0]        # rows at a changed node (or a copy of one)
        evaluations.append((local, local_energy(contact, x, travel, loading, None, platen_state), rows.size, everything,
                            local_energy(contact, x, travel, loading, own, platen_state) if own.size else 0.0))
        return local

    lists.energy, lists.rows_near = local_and_full, near_and_brute_force
    solver.advance(solver.model.n_steps)
    del lists.energy, lists.rows_near
    record = np.array(evaluations)
    before, after = record[0::2], record[1::2]
    insertions = np.column_stack([before[:, 0] - after[:, 0], before[:, 1] - after[:, 1], before[:, 2], before[:, 3],
                                  before[:, 4] - after[:, 4]])
    return SimpleNamespace(solver=solver, insertions=insertions, energies=record[:, :2], reach=np.array(reach))
