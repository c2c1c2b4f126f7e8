"""Local refresh of the contact candidate lists after crack insertions (fragdem.contact.candidates)."""

import numpy as np
import pytest

from fragdem.contact.rowgrid import RowGrid
from fragdem.kernels.enumerations import CONTACT_ENERGY, FRICTION_ENERGY, INSERTION_ENERGY
from tests.conftest import coarse_fig3_solver


@pytest.mark.slow
def test_refreshed_lists_give_the_trajectory_of_lists_built_afresh(coarse_fig3_run):
    """Reference: ``fragdem.contact.candidates`` docstring: the rows kept after an insertion hold
    every face and element that can reach their node before the next full build, and the
    rebuilt rows hold them with a longer cutoff, so the narrow phase decides every contact as
    with lists built afresh and the forces are the same to the bit. 30 ms of the Fig. 3 case on
    a 0.2 m mesh (some 170 insertions; the session's ``coarse_fig3_run``, whose lists are
    refreshed as the solver does, against the same run with lists built afresh after every
    insertion): positions and velocities equal to the bit; the
    contact, friction and insertion energies equal to round-off (rows and bodies may be
    visited in another order, the sums then rounded otherwise)."""
    refreshed = coarse_fig3_run.solver
    afresh = coarse_fig3_solver()
    afresh.contact.candidates.refresh = lambda *args: None
    afresh.advance(afresh.model.n_steps)
    assert refreshed.contact.candidates.n_refreshes >= 100
    # the full builds left: the Verlet rule's, and those the entry growth limit forces while
    # the coarse mesh fragments (``candidates.ENTRY_GROWTH``; about one in six here)
    assert refreshed.contact.candidates.n_refreshes > 3 * refreshed.contact.candidates.n_builds
    assert afresh.contact.candidates.n_refreshes == 0
    a, b = refreshed.state, afresh.state
    assert a.n_nodes == b.n_nodes and refreshed.n_fragments == afresh.n_fragments >= 50
    np.testing.assert_array_equal(a.x[: a.n_nodes], b.x[: b.n_nodes])
    np.testing.assert_array_equal(a.v[: a.n_nodes], b.v[: b.n_nodes])
    for index in (CONTACT_ENERGY, FRICTION_ENERGY, INSERTION_ENERGY):
        assert a.scalars[index] == pytest.approx(b.scalars[index], rel=1e-9, abs=1e-9)


def test_the_row_grid_finds_every_row_within_reach():
    """Reference: ``fragdem.contact.rowgrid`` docstring, against brute force: rows built at
    reference positions, then moved by up to the slack, and rows added later (some beyond the
    grid's box): every row whose node now lies within the reach of a center is among those
    ``near`` returns, each once, ascending."""
    rng = np.random.default_rng(11)
    capacity, slack = 3000, 0.02
    x = rng.uniform(0.0, 4.0, size=(capacity, 2))
    grid = RowGrid(capacity, slack)
    built = np.arange(2000, dtype=np.int64)
    nodes = rng.permutation(capacity)[:2500].astype(np.int64)   # row k is node nodes[k]
    grid.build(x, nodes[:2000], 0.3)
    x[nodes[2000:]] = rng.uniform(-2.0, 6.0, size=(500, 2))      # later rows, some outside the box
    grid.add(x, np.arange(2000, 2500, dtype=np.int64), nodes[2000:])
    angle = rng.uniform(0.0, 2.0 * np.pi, 2000)
    x[nodes[built]] += 0.999 * slack * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    for n_centers, reach in ((1, 0.1), (20, 0.05), (3, 1.0), (5, 0.0)):
        centers = rng.uniform(-1.0, 5.0, size=(n_centers, 2))
        distance = np.linalg.norm(x[nodes][:, None, :] - centers[None, :, :], axis=2).min(axis=1)
        found = grid.near(centers, reach)
        assert np.all(np.diff(found) > 0)
        assert set(np.flatnonzero(distance <= reach)) <= set(found)
    assert not grid.seen.any()
