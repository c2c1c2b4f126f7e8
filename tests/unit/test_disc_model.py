"""The model build of a disc: the jaws' nodes and supports, the cushions' springs, and the jaw
polygon (numpy only)."""

import numpy as np
import pytest

from fragdem.kernels.enumerations import CU_NX, CU_NY, CU_OFFSET, CU_STIFFNESS, CU_UPPER, DRIVEN, FIXED, FREE
from fragdem.disc import disc_cushion, disc_jaw_nodes
from fragdem.model_summary import describe
from tests.conftest import DISC_DECK, load_model
from tests.verification.static_fe import element_frequencies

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


# --- cushioned jaws ------------------------------------------------------------------------

CUSHIONED = (DISC_DECK.replace('contact = "bonded"', 'contact = "cushioned"\ncushion_stiffness = "1e10 Pa/m"')
             + '[boundary]\nbase = "{base}"\n')


def test_cushioned_arcs_are_free_and_their_weights_integrate_the_profile(tmp_path):
    """Both jaws cushioned: no dof is constrained; the springs sit on exactly the arc nodes of
    ``disc_jaw_nodes``; k_i = k_c w_i with sum_i w_i = integral of 1 - (s/a)^2 over the chord,
    4a/3, on each arc; the normals are the outward radial unit vectors of the reference
    positions; the two arcs mirror each other."""
    _, model = load_model(CUSHIONED.format(base="cushioned"), tmp_path)
    assert np.all(model.dof_kind == FREE)
    assert model.indenter.cushioned and not model.indenter.bonded
    cushion = model.cushion
    nodes, data = cushion.node_arrays(model.triangles, model.reference_nodes)
    top, bottom = disc_jaw_nodes(model.reference_nodes, model.mesh.groups["boundary"], 0.1)
    np.testing.assert_array_equal(nodes, np.union1d(top, bottom))
    upper = data[:, CU_UPPER] > 0
    np.testing.assert_array_equal(nodes[upper], top)
    a = 0.05
    for side in (upper, ~upper):
        assert data[side, CU_STIFFNESS].sum() / 1e10 == pytest.approx(4 * a / 3, rel=1e-12)
    assert np.all(data[:, CU_STIFFNESS] > 0)
    radial = model.reference_nodes[nodes] - 0.5
    normal = data[:, [CU_NX, CU_NY]]
    np.testing.assert_allclose(normal, radial / np.linalg.norm(radial, axis=1)[:, None], atol=1e-15)
    np.testing.assert_allclose(data[:, CU_OFFSET], np.einsum("ij,ij->i", model.reference_nodes[nodes], normal),
                               rtol=1e-15)
    # mirrored arcs carry mirrored weights (the profile is even, the mesh mirrors the arc ends)
    x = model.reference_nodes[nodes, 0]
    np.testing.assert_allclose(data[upper, CU_STIFFNESS][np.argsort(x[upper])],
                               data[~upper, CU_STIFFNESS][np.argsort(x[~upper])], rtol=1e-9)
    # the weights peak at the middle of the arc and are smallest at its ends
    k_top = data[upper, CU_STIFFNESS][np.argsort(x[upper])]
    assert np.argmax(k_top) == k_top.size // 2 and np.argmin(k_top) in (0, k_top.size - 1)
    assert k_top[0] == pytest.approx(k_top[-1], rel=1e-12)
    assert "the upper, cushioned (3 nodes), moves 0.01 m/s down, the lower, cushioned (3 nodes), holds" in \
        describe(model)


def test_weights_are_the_exact_profile_integral_over_each_edge():
    """An arc of two edges with ends at s = -a, 0.4 a, a (so the hats are asymmetric): each
    end's weight is the integral of (1 - (s/a)^2) N_i(s) ds, done here by fine quadrature."""
    a = 0.05
    r = 0.5
    s = np.array([-a, 0.4 * a, a])
    boundary_pts = np.column_stack([0.5 + s, 0.5 + np.sqrt(r * r - s * s)])
    # a fan of three triangles from the centre: two of them have an arc edge (CCW: arc runs right to left)
    nodes = np.vstack([[0.5, 0.5], boundary_pts, [[0.5, 0.0]]])
    triangles = np.array([[0, 3, 2], [0, 2, 1], [0, 1, 4], [0, 4, 3]])
    cushion = disc_cushion(nodes, triangles, np.array([1, 2, 3, 4]), 2 * a, 1.0, upper=True, lower=False)
    k = cushion.node_stiffness(triangles, nodes.shape[0])
    fine = np.linspace(-a, a, 200001)
    profile = 1 - (fine / a) ** 2
    hats = [np.interp(fine, s, np.eye(3)[i]) for i in range(3)]
    expected = [np.trapezoid(profile * hat, fine) for hat in hats]
    np.testing.assert_allclose(k[1:4], expected, rtol=1e-8)
    assert k[0] == 0 and k[4] == 0


def test_split_arc_node_partitions_its_spring(tmp_path):
    """A crack through the middle node of the upper arc: the copy holding one of its arc edges
    takes that edge's share, the original keeps the other's, the sum (and so the spring
    energy at any common displacement) is unchanged; the copy's normal is the original's."""
    _, model = load_model(CUSHIONED.format(base="cushioned"), tmp_path)
    cushion = model.cushion
    nodes, data = cushion.node_arrays(model.triangles, model.reference_nodes)
    middle = nodes[np.argmax(np.where(data[:, CU_UPPER] > 0, data[:, CU_STIFFNESS], 0))]
    # the arc edge of the middle node on its right-hand side, and the element holding it
    ends = model.triangles[cushion.element[:, None], cushion.corners]
    edge = next(j for j in range(ends.shape[0]) if middle in ends[j]
                and model.reference_nodes[ends[j][ends[j] != middle][0], 0] > 0.5)
    element, corner = cushion.element[edge], cushion.corners[edge][ends[edge] == middle][0]
    triangles = model.triangles.copy()
    copy = model.n_nodes
    triangles[element, corner] = copy
    reference = np.vstack([model.reference_nodes, model.reference_nodes[middle]])
    split_nodes, split_data = cushion.node_arrays(triangles, reference)
    assert copy in split_nodes
    k_before = data[nodes == middle, CU_STIFFNESS][0]
    k_mid = split_data[split_nodes == middle, CU_STIFFNESS][0]
    k_copy = split_data[split_nodes == copy, CU_STIFFNESS][0]
    assert k_mid + k_copy == pytest.approx(k_before, rel=1e-14)
    assert k_copy == pytest.approx(cushion.edge_stiffness[edge][ends[edge] == middle][0], rel=1e-14)
    np.testing.assert_array_equal(split_data[split_nodes == copy, 1:], split_data[split_nodes == middle, 1:])


def test_time_step_includes_the_cushion_springs(tmp_path):
    """The cushion adds omega_c^2 = max k_i / m_i to the element frequency (the contact limit):
    undamped, 2 / sqrt(omega_e^2 + omega_c^2), with omega_e the largest element frequency of
    K_e and lumped masses assembled independently (tests/verification/static_fe.py)."""
    _, model = load_model(CUSHIONED.format(base="cushioned"), tmp_path)
    _, bonded = load_model(DISC.format(base="bonded"), tmp_path, name="bonded.toml")
    k = model.cushion.node_stiffness(model.triangles, model.n_nodes)
    omega_sq = float(np.max(k / model.mass))
    omega = element_frequencies(model.reference_nodes, model.triangles, model.youngs_modulus, model.poissons_ratio,
                                model.density).max()
    assert model.alpha == 0.0 and model.beta == 0.0
    assert "contact" not in load_model(DISC_DECK, tmp_path, name="plain.toml")[1].dt_limits
    assert model.dt_limits["contact"] == pytest.approx(2.0 / np.sqrt(omega ** 2 + omega_sq), rel=1e-12)
    assert model.dt_limits["contact"] < model.dt_limits["eq26"]
    assert bonded.cushion is None
