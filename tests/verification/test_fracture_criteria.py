"""Fracture initiation in uniform stress states (verification against the criteria in closed form).

References: the tensile criterion of eq 10 (first crack when s_max = sigma_T(A), plane normal
to the load, eq 11) and the compressive Mohr-Coulomb criterion of eq 7 with its conjugate
planes at (pi/4 - phi/2) to the most compressive direction (eq 9). A plate (1 m x 2 m, base
on rollers, free sides) is pulled or pushed at its top slowly enough to stay quasi-static
(light mass damping), so the stress is uniaxial, uniform and known from the top force.
"""

import dataclasses

import meshio
import numpy as np
import pytest

from fragdem.kernels.enumerations import CRACK_SHEAR, CRACK_TENSILE, DRIVEN, INTACT
from fragdem.model import Indenter
from fragdem.solver import Solver
from fragdem.kernels.enumerations import INDENTER_FY, TIME
from tests.conftest import load_model

PLATE = """\
[meta]
seed = {seed}
[geometry]
length = "1 m"
thickness = "2 m"
[mesh]
kind = "{mesh}"
size = "{size} m"
[material]
density = "2000 kg/m^3"
youngs_modulus = "3500 MPa"
poissons_ratio = 0.35
cohesion = "1.5 MPa"
friction_angle = "30 deg"
[fracture]
scheme = "brittle"
tensile_strength = {{ law = "constant", value = "0.5 MPa" }}
compressive_strength = {{ law = "constant", value = "{sigma_c} MPa" }}
[boundary]
base = "roller"
sides = "free"
[damping]
mass_proportional = "200 1/s"
[solver]
end_time = "0.2 s"
"""

WIDTH, HEIGHT = 1.0, 2.0
CRACKS_PER_SEED = 10


def driven_plate(tmp_path, speed, seed=1, mesh="crossed", size=0.1, sigma_c=1.5, pin_x=None, extra=""):
    """Plate whose top nodes move at ``speed`` downwards (negative: pulled up). One base node is
    pinned horizontally so that the plate cannot drift sideways: the first of the base group,
    or with ``pin_x`` the base node nearest x = pin_x [m]. ``extra``: deck text appended."""
    _, model = load_model(PLATE.format(seed=seed, mesh=mesh, size=size, sigma_c=sigma_c) + extra, tmp_path)
    dof_kind = model.dof_kind.copy()
    dof_kind[model.mesh.groups["top"], 1] = DRIVEN
    base = model.mesh.groups["base"]
    pin = base[0] if pin_x is None else base[np.argmin(np.abs(model.reference_nodes[base, 0] - pin_x))]
    dof_kind[pin, 0] = 1
    indenter = Indenter(centre_x=0.5, width=WIDTH, height=0.1, bottom_y=HEIGHT, speed=speed, bonded=True,
                        stop_travel=np.inf)
    return dataclasses.replace(model, dof_kind=dof_kind, indenter=indenter)


def march_to_first_crack(solver, max_steps):
    """Step until a step reports failing elements; return the top force of that step [N/m]."""
    for _ in range(max_steps):
        solver.advance(1)
        if solver.pending_failures:
            force = -solver.state.scalars[INDENTER_FY]
            solver.insert_pending()
            return force
    raise AssertionError("no crack within the run")


def cracked_edge_angles(solver):
    """Angles in [0, pi) of the cracked edges (reference configuration) and their modes."""
    topo = solver.topology
    cracked = np.flatnonzero(topo.edge_state != INTACT)
    ends = solver.model.reference_nodes[topo.edges[cracked]]
    d = ends[:, 1] - ends[:, 0]
    return np.mod(np.arctan2(d[:, 1], d[:, 0]), np.pi), topo.edge_state[cracked], topo.edge_misfit[cracked]


FIRST_CRACK_BOUND = 5e-3
"""Relative bound on the top force at the first crack against sigma W (measured -0.02% in
tension and +0.05% in compression, see ``first_crack_force``)."""


def first_crack_force(tmp_path, speed, sigma_c):
    """Top force [N/m] of the step whose stress first meets a criterion, and the solver.

    The plate is pinned horizontally at mid-base. With the pin at a base corner (x = 0) the
    first crack came systematically early, at -1.8% of sigma W: the plate's lateral Poisson
    contraction moves every node towards the pin at a speed proportional to its distance
    from it, the mass damping alpha m v_x of that motion (about alpha rho nu/(1-nu) (v/H) W^2 H / 2
    = 540 N/m in tension) is reacted by the single pinned node, and that point load raised
    the stress in the corner element beside it by ~2% of sigma_T, so the corner element
    failed first, at a lower mean stress (the bias is proportional to alpha v: halving the
    speed halved it). Pinned at mid-base, the contraction is symmetric and the pin reacts
    almost nothing; the first element to fail is then under the driven top, where the stress
    is the top force over the width (the mass damping of the vertical motion lowers the stress
    towards the base by alpha rho v H / 2 = 0.4% of sigma_T there). What remains is the
    stress increment of one step (below 1e-4 of sigma) and the decaying ringing of the
    suddenly started loading."""
    model = driven_plate(tmp_path, speed=speed, mesh="unstructured", size=0.05, sigma_c=sigma_c, pin_x=0.5 * WIDTH)
    solver = Solver(model)
    for _ in range(model.n_steps):
        solver.advance(1)
        if solver.pending_failures:
            return -solver.state.scalars[INDENTER_FY], solver
    raise AssertionError("no crack within the run")


@pytest.mark.slow
def test_tension_first_crack_at_tensile_strength_normal_to_load(tmp_path):
    """First crack when the top force reaches sigma_T * width (within FIRST_CRACK_BOUND; the
    reference and its bias are in ``first_crack_force``); its ideal plane is normal to the
    load (within 1 deg) and the cracked edge is, of the element's uncracked interior edges,
    the one closest to that plane: its tilt from horizontal is the recorded misfit."""
    # sigma_c well above 3 sigma_T, so that shear (which ties with tension in uniaxial tension
    # when sigma_c = K_p sigma_T, as in the paper's laws) stays out of the way
    force, solver = first_crack_force(tmp_path, speed=-0.005, sigma_c=15.0)
    model = solver.model
    predicted = 0.5e6 * WIDTH
    print(f"first crack at {force:.6g} N/m, predicted {-predicted:.6g} N/m, ratio {-force / predicted:.5f}")
    assert force == pytest.approx(-predicted, rel=FIRST_CRACK_BOUND)
    failing = np.flatnonzero(solver.fracture.mode != 0)
    ideal = solver.fracture.plane_angle[failing].copy()
    assert np.all(solver.fracture.mode[failing] == CRACK_TENSILE)
    assert np.degrees(np.minimum(ideal, np.pi - ideal)).max() < 1.0
    topo = solver.topology
    candidates_before = [topo.element_edges[e][(topo.edge_state[topo.element_edges[e]] == INTACT)
                                               & (topo.edge_elements[topo.element_edges[e], 1] >= 0)]
                         for e in failing]
    solver.insert_pending()
    angles, modes, misfit = cracked_edge_angles(solver)
    assert np.all(modes == CRACK_TENSILE)
    assert np.allclose(np.minimum(angles, np.pi - angles), misfit, atol=np.radians(1.0))
    # no available edge of the first failing element was better aligned than the chosen one
    ends = model.reference_nodes[topo.edges[candidates_before[0]]]
    d = ends[:, 1] - ends[:, 0]
    tilt = np.mod(np.arctan2(d[:, 1], d[:, 0]), np.pi)
    assert misfit.min() <= np.minimum(tilt, np.pi - tilt).min() + np.radians(1.0)


@pytest.mark.slow
def test_compression_first_crack_at_compressive_strength(tmp_path):
    """Uniaxial compression: the first (shear) crack when the top force reaches sigma_c * width
    (eq 7 with sigma_3 = 0), within FIRST_CRACK_BOUND (reference and bias: ``first_crack_force``)."""
    force, solver = first_crack_force(tmp_path, speed=0.015, sigma_c=1.5)
    print(f"first crack at {force:.6g} N/m, predicted {1.5e6 * WIDTH:.6g} N/m, ratio {force / 1.5e6 / WIDTH:.5f}")
    assert force == pytest.approx(1.5e6 * WIDTH, rel=FIRST_CRACK_BOUND)
    solver.insert_pending()
    assert np.all(solver.topology.edge_state[solver.topology.edge_state != INTACT] == CRACK_SHEAR)


def equilateral_lattice_deck(tmp_path, seed, spacing=0.1):
    """A plate meshed with equilateral triangles, edges at 0, 60 and 120 deg: every element
    has edges along both conjugate shear planes of phi = 30 deg (30 deg from the vertical)."""
    from scipy.spatial import Delaunay

    h = spacing * np.sqrt(3.0) / 2
    rows = int(round(HEIGHT / h))
    cols = int(round(WIDTH / spacing))
    points = np.array([[i * spacing + (j % 2) * spacing / 2, j * h] for j in range(rows + 1)
                       for i in range(cols + 1)])
    triangles = Delaunay(points).simplices
    meshio.write(tmp_path / "lattice.vtu",
                 meshio.Mesh(np.column_stack([points, np.zeros(len(points))]), [("triangle", triangles)]))
    text = PLATE.format(seed=seed, mesh="file", size=spacing, sigma_c=1.5).replace(
        'kind = "file"\nsize = "0.1 m"', 'kind = "file"\nfile = "lattice.vtu"')
    _, model = load_model(text, tmp_path)
    return model, rows * h


@pytest.mark.slow
def test_compression_shear_planes_at_mohr_coulomb_angle(tmp_path):
    """Shear cracks at pi/4 - phi/2 = 30 deg to the loading axis, averaged over 20 seeds
    (within 5 deg), both conjugate signs drawn about equally; every seed cracks.

    The cracked edges are checked on an equilateral mesh whose edges lie along both conjugate
    planes, so a free element can follow the drawn plane exactly (eq 9 itself, in an exactly
    uniform stress, is checked in tests/unit/test_criteria.py)."""
    expected = 30.0
    deviations, signs, ideal = [], [], []
    for seed in range(20):
        lattice, top = equilateral_lattice_deck(tmp_path, seed)
        dof_kind = lattice.dof_kind.copy()
        dof_kind[lattice.mesh.groups["top"], 1] = DRIVEN
        dof_kind[lattice.mesh.groups["base"][0], 0] = 1
        model = dataclasses.replace(lattice, dof_kind=dof_kind, indenter=Indenter(
            centre_x=0.5, width=WIDTH, height=0.1, bottom_y=top, speed=0.015, bonded=True, stop_travel=np.inf))
        solver = Solver(model)
        for _ in range(model.n_steps):
            solver.advance(1)
            if solver.pending_failures:
                break
        failing = np.flatnonzero(solver.fracture.mode != 0)
        # every seed must crack: a seed that never reached the criterion would otherwise
        # leave the averages below to the others
        assert solver.pending_failures and failing.size > 0, f"seed {seed}: no crack within the run"
        assert np.all(solver.fracture.mode[failing] == CRACK_SHEAR)
        ideal.append(np.degrees(solver.fracture.plane_angle[failing]) - 90.0)
        solver.insert_pending()
        angles, modes, misfit = cracked_edge_angles(solver)
        assert angles.size > 0, f"seed {seed}: no edge cracked"
        from_axis = np.degrees(angles) - 90.0          # signed angle from the vertical load axis
        deviations.append(np.abs(from_axis))
        signs.append(np.sign(ideal[-1]))
    ideal = np.concatenate(ideal)
    deviations = np.concatenate(deviations)
    signs = np.concatenate(signs)
    print(f"eq 9 planes: mean |angle| {np.abs(ideal).mean():.2f} deg; cracked edges: mean angle from the "
          f"load axis {deviations.mean():.2f} deg (expected {expected:.2f}) over {deviations.size} cracks; "
          f"{np.mean(signs > 0):.2f} of the planes positive")
    assert np.abs(ideal).mean() == pytest.approx(expected, abs=5.0)
    assert deviations.mean() == pytest.approx(expected, abs=5.0)
    # both signs about equally: binomial, 4 standard deviations
    n = signs.size
    assert abs(np.sum(signs > 0) - n / 2) < 4 * np.sqrt(n / 4)


def test_cracked_element_and_neighbours_wait_for_the_crack_to_cross_them(tmp_path):
    """Reference: a crack may not outrun the stress redistribution it causes (the stress of a
    neighbour is not yet relieved when it is evaluated one step later), hence the deck's
    fracture.max_crack_speed: after the first crack, the two elements beside it and
    their edge neighbours may not crack before t + (longest edge) / c_R, c_R the Rayleigh
    speed (Viktorov), so no crack runs faster than c_R; every other element may crack at once."""
    model = driven_plate(tmp_path, speed=-0.5)
    solver = Solver(model)
    march_to_first_crack(solver, 20000)
    t = float(solver.state.scalars[TIME])
    topo = solver.topology
    cracked = np.flatnonzero(topo.edge_state != INTACT)
    sides = topo.edge_elements[cracked].ravel()
    sides = sides[sides >= 0]
    around = topo.edge_elements[topo.element_edges[sides].ravel()].ravel()
    waiting = np.unique(np.concatenate([sides, around[around >= 0]]))
    nu, e_mod, rho = model.poissons_ratio, model.youngs_modulus, model.density
    c_r = np.sqrt(e_mod / (2 * (1 + nu) * rho)) * (0.862 + 1.14 * nu) / (1 + nu)
    assert model.max_crack_speed == pytest.approx(c_r, rel=1e-12)
    longest = np.max(np.linalg.norm(model.reference_nodes[model.triangles]
                                    - model.reference_nodes[np.roll(model.triangles, -1, axis=1)], axis=2), axis=1)
    crackable = np.isfinite(solver.fracture.crack_after)
    np.testing.assert_allclose(solver.fracture.crack_after[waiting][crackable[waiting]],
                               t + longest[waiting][crackable[waiting]] / c_r, rtol=1e-12)
    others = np.setdiff1d(np.arange(model.n_elements), waiting)
    assert np.all(solver.fracture.crack_after[others] == 0.0)
