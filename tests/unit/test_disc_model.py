"""The model build of a disc: the jaws' nodes and supports, and the jaw polygon (numpy only)."""

import numpy as np
import pytest

from fragdem.kernels.enumerations import DRIVEN, FIXED, FREE
from fragdem.model import describe
from tests.conftest import DISC_DECK, load_model

# the shared disc with jaws of chord 0.2 m and a chosen lower support
DISC = DISC_DECK.replace('width = "10 cm"', 'width = "0.2 m"') + '[boundary]\nbase = "{base}"\n'


@pytest.mark.parametrize("base", ["bonded", "roller"])
def test_jaws_hold_the_mirror_arcs_of_the_indenter_width(tmp_path, base):
    _, model = load_model(DISC.format(base=base), tmp_path)
    x = model.reference_nodes - 0.5
    on_circle = np.isin(np.arange(model.n_nodes), model.mesh.groups["boundary"])
    upper = np.flatnonzero((model.dof_kind == DRIVEN).all(axis=1))
    lower = np.flatnonzero(model.dof_kind[:, 1] == FIXED)
    arc = on_circle & (np.abs(x[:, 0]) <= 0.1 + 1e-9)
    # exactly the boundary nodes of each arc, its ends included (the mesh puts vertices there)
    np.testing.assert_array_equal(upper, np.flatnonzero(arc & (x[:, 1] > 0)))
    np.testing.assert_array_equal(lower, np.flatnonzero(arc & (x[:, 1] < 0)))
    assert np.isclose(np.abs(x[upper, 0]).max(), 0.1) and np.isclose(np.abs(x[lower, 0]).max(), 0.1)
    np.testing.assert_allclose(np.sort(x[upper, 0]), np.sort(x[lower, 0]), atol=1e-12)
    expected_x = FIXED if base == "bonded" else FREE
    assert np.all(model.dof_kind[lower, 0] == expected_x)
    others = np.setdiff1d(np.arange(model.n_nodes), np.concatenate([upper, lower]))
    assert np.all(model.dof_kind[others] == FREE)
    assert model.indenter.bonded and model.indenter.centre_x == pytest.approx(0.5)
    assert "Jaws:       bonded to arcs of 2 alpha = 23.07 deg (chord 0.2 m)" in describe(model)


def test_jaw_polygon_follows_the_arc_as_it_moves(tmp_path):
    _, model = load_model(DISC.format(base="bonded"), tmp_path)
    jaw = model.indenter
    polygon = jaw.polygon(0.002)
    face = polygon[:-2]
    # the face is the loaded arc, moved down by the travel; the top is `height` above the disc
    np.testing.assert_allclose(np.hypot(face[:, 0] - 0.5, face[:, 1] + 0.002 - 0.5), 0.5, rtol=1e-12)
    assert face[0, 0] == pytest.approx(0.4) and face[-1, 0] == pytest.approx(0.6)
    assert polygon[-1, 1] == pytest.approx(1.0 - 0.002 + jaw.height)
    # counter-clockwise
    shoelace = 0.5 * np.sum(polygon[:, 0] * np.roll(polygon[:, 1], -1) - np.roll(polygon[:, 0], -1) * polygon[:, 1])
    assert shoelace > 0
