"""Local refresh of the contact candidate lists after crack insertions (fragdem.contact.refresh)."""

import numpy as np
import pytest

from fragdem.contact.refresh import faces_near
from fragdem.kernels.enumerations import CONTACT_ENERGY, FRICTION_ENERGY, INSERTION_ENERGY
from tests.conftest import coarse_fig3_solver


@pytest.mark.slow
def test_refreshed_lists_give_the_trajectory_of_lists_built_afresh(coarse_fig3_run):
    """Reference: ``fragdem.contact.refresh`` docstring: the rows kept after an insertion hold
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


def test_faces_near_takes_every_face_within_reach_of_the_box():
    """Reference: ``faces_near`` docstring, against brute force: every face whose segment comes
    within the reach of one of the points is taken."""
    rng = np.random.default_rng(5)
    x = rng.uniform(0.0, 10.0, size=(3000, 2))
    faces = rng.integers(0, 3000, size=(2000, 2))
    faces = faces[faces[:, 0] != faces[:, 1]]
    points = rng.uniform(4.0, 5.0, size=(7, 2))
    reach = 0.3
    taken = set(faces_near(x, faces, points, reach))
    a, b = x[faces[:, 0]], x[faces[:, 1]]
    for p in points:
        d = b - a
        t = np.clip(np.einsum("ij,ij->i", p - a, d) / np.einsum("ij,ij->i", d, d), 0.0, 1.0)
        close = np.linalg.norm(a + t[:, None] * d - p, axis=1) <= reach
        assert set(np.flatnonzero(close)) <= taken
