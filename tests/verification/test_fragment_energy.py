"""Energy balance once a region is broken into many fragments.

Reference: conservation of energy (work of the loads = stored energies + dissipation; a
brittle run is required to close its balance within 2%). A compressed plate has a 0.5 m x 0.5 m patch
cracked along every interior edge (81 single-element fragments) and is then loaded on.
The many coincident nodes and acute corners of such a patch are where node-to-face contact
is hardest: a node behind a face's line but outside the target (near an acute corner) must
feel nothing, or the contact energy jumps as it moves and the patch gains energy without
bound (it did, also without friction and at a quarter of the step, before the contact
kernel required the node to be inside the target).
"""

import dataclasses
import numpy as np
import pytest

from fragdem.fracture.size_laws import StrengthLaw
from fragdem.fracture.split import insert_cracks_into
from fragdem.kernels.enumerations import CRACK_SHEAR
from fragdem.solver import Solver
from tests.verification.test_fracture_criteria import driven_plate


def load_then_shatter(solver, elements, load_steps=300):
    """Load the plate for ``load_steps`` steps, then crack every interior edge of ``elements``
    at once (each becomes its own fragment) and rebuild the solver's lists; return the state."""
    solver.advance(load_steps)
    state, model = solver.state, solver.model
    for _ in range(6):
        for angle in (0.0, np.pi / 4, np.pi / 2, 3 * np.pi / 4):
            insert_cracks_into(solver.topology, elements, np.full(elements.size, CRACK_SHEAR, np.int8),
                               np.full(elements.size, angle), 0.0, state.x, state.v, state.reference_x,
                               state.mass, state.dof_kind, model.area, model.density)
    state.n_nodes = solver.topology.n_nodes
    solver.relabel()
    solver.rebuild_lists()
    return state


def test_fully_fragmented_patch_keeps_its_energy_balance(tmp_path):
    """81 single-element fragments under load for 1000 steps: energy balance within 8e-4.

    Measured 7.6e-5: the leapfrog energy is exact for linear forces only, and what remains
    comes from the penalty springs of the patch's many contacts opening, closing and sliding
    from face to face; the bound is about ten times the measured value (the 2% required of
    a whole brittle run is far looser than this patch needs)."""
    model = driven_plate(tmp_path, speed=0.05, mesh="crossed", size=0.1, sigma_c=1e6)
    model = dataclasses.replace(model, tensile_strength=StrengthLaw("constant", value=1e12))
    solver = Solver(model)
    centroids = model.reference_nodes[model.triangles].mean(axis=1)
    patch = np.flatnonzero((np.abs(centroids[:, 1] - 1.0) < 0.25)
                           & (np.abs(centroids[:, 0] - 0.5) < 0.25)).astype(np.int64)
    state = load_then_shatter(solver, patch)
    assert solver.n_fragments > 50
    snap = solver.snapshot_at(state.step + 1000)
    print(f"{solver.n_fragments} fragments, relative energy error {snap.relative_energy_error:.3g}")
    assert snap.relative_energy_error < 8e-4


@pytest.mark.parametrize("alpha, beta", [(200.0, 0.0), (0.0, 5e-7)])
def test_damping_dissipation_of_ringing_fragments_closes_the_balance(tmp_path, alpha, beta):
    """Reference: the discrete energy identity of central differences: a force F_n does the
    work F_n . (v_{n-1/2} + v_{n+1/2}) dt / 2 over step n. A stressed plate is cut into its 800
    single-element fragments at once (contact off, so only elasticity and damping act): every
    fragment rings near the highest mesh frequency, its velocity changing sign every step.
    Counting the damping dissipation with v_{n-1/2} alone overstated it there (a 14% error with
    mass damping); with the work above the balance closes to ~1e-6, what the leapfrog energy
    leaves for the corotational elements' rotations (it is exact for linear forces only)."""
    model = driven_plate(tmp_path, speed=0.2, mesh="crossed", size=0.1, sigma_c=1e6)
    model = dataclasses.replace(model, tensile_strength=StrengthLaw("constant", value=1e12), alpha=alpha, beta=beta)
    solver = Solver(model)
    state = load_then_shatter(solver, np.arange(model.n_elements, dtype=np.int64))
    solver.contact.bodies_touch = False
    assert solver.n_fragments == model.n_elements
    snap = solver.snapshot_at(state.step + 500)
    print(f"alpha {alpha}, beta {beta}: damping {snap.damping_energy:.2f} J of {snap.external_work:.2f} J, "
          f"relative energy error {snap.relative_energy_error:.2e}")
    assert snap.damping_energy > 0.01 * snap.external_work
    assert snap.relative_energy_error < 1e-5


@pytest.mark.slow
@pytest.mark.parametrize("friction", [0.0, 0.577])
def test_shattered_band_between_intact_blocks_keeps_its_energy_balance(tmp_path, friction):
    """Reference: conservation of energy (a brittle run is required to close its
    balance within 2%). The middle 1 m of a loaded 1 m x 2 m plate is cut into 400
    single-element fragments at once and the plate is then loaded on for 3000 steps: the
    fragments ring, collide, slide on each other and on the intact blocks above and below.
    Every kind of contact occurs here: flat faces, corners into faces, nodes in corners of the
    target, reflex vertices, nodes sliding off the end of a face. (The balance was off by 14%
    while damping was counted with the lagged velocity alone, and by 2.5% frictionless while
    vertex contacts were taken where the node was not beyond both faces.) Measured 2.3e-3
    frictionless and 2.8e-3 with friction: what the leapfrog energy leaves for 400 ringing,
    colliding fragments over 3000 steps; the 2% bound is about seven times that."""
    model = driven_plate(tmp_path, speed=0.2, mesh="crossed", size=0.1, sigma_c=1e6)
    model = dataclasses.replace(model, tensile_strength=StrengthLaw("constant", value=1e12), friction=friction)
    solver = Solver(model)
    centroids = model.reference_nodes[model.triangles].mean(axis=1)
    band = np.flatnonzero(np.abs(centroids[:, 1] - 1.0) < 0.5).astype(np.int64)
    state = load_then_shatter(solver, band)
    assert solver.n_fragments == band.size + 2
    snap = solver.snapshot_at(state.step + 3000)
    print(f"friction {friction}: {solver.n_fragments} fragments, relative energy error "
          f"{snap.relative_energy_error:.2e}, friction {snap.friction_energy:.1f} J, work {snap.external_work:.1f} J")
    if friction > 0.0:
        assert snap.friction_energy > 0.05 * snap.external_work
    assert snap.relative_energy_error < 0.02


@pytest.mark.slow
def test_insertion_energy_of_the_rows_near_each_change_is_that_of_all_rows(coarse_fig3_run):
    """Reference: ``ContactLists.rows_near`` docstring: an insertion leaves the contact data of
    the boundary rows beyond its reach (cutoff + skin + the longest edge at the changed nodes)
    as they were, so the contact energy difference booked as insertion energy, taken over
    the rows near the change, equals the difference over all rows up to round-off (the
    unchanged rows' sums are added in another order when face and body ids are renumbered).
    The shipped Fig. 3 case on a 0.2 m mesh for 30 ms (the session's ``coarse_fig3_run``):
    some 170 insertions, single-element fragments splitting off the layer and each other,
    each energy evaluated both ways. The tolerance, 1e-10 of the largest stored energy
    (4e-8 J/m), is round-off with room to spare (measured 1.2e-13 J/m; the differences reach
    25 J/m).

    That the comparison sees a row left out: taken over the changed nodes' own rows alone
    (a reach of zero), the change misses the energy of rows around them, by up to 25 J/m in
    about half of the insertions (measured 99 of 168), far beyond the tolerance. In this run
    no row farther than 1.7 mm from a changed node changes its energy, so a reach shrunk to a
    fraction of the cutoff still matches here: the test of the reach itself is
    ``test_the_rows_near_each_change_are_those_within_the_documented_reach``."""
    solver = coarse_fig3_run.solver
    local_change, full_change, near, everything, own_change = coarse_fig3_run.insertions.T
    error = np.abs(local_change - full_change)
    tolerance = 1e-10 * np.abs(coarse_fig3_run.energies).max()
    share = np.median(near / everything)
    missed = np.abs(own_change - full_change)
    print(f"{local_change.size} insertions, {solver.n_fragments} fragments; rows evaluated: median share "
          f"{share:.2f}; largest change {np.abs(full_change).max():.3g} J/m, largest error {error.max():.3g} J/m "
          f"(tolerance {tolerance:.3g}); over the changed nodes' rows alone: {np.sum(missed > tolerance)} "
          f"insertions off, by up to {missed.max():.3g} J/m")
    assert local_change.size >= 100 and solver.n_fragments >= 50
    assert np.abs(full_change).max() > 1.0
    assert error.max() <= tolerance
    assert share < 0.25
    assert np.sum(missed > tolerance) >= 0.2 * local_change.size and missed.max() > 1.0


@pytest.mark.slow
def test_the_rows_near_each_change_are_those_within_the_documented_reach(coarse_fig3_run):
    """Reference: ``ContactLists.rows_near`` docstring, by brute force: at every call in the
    coarse Fig. 3 run (the rows whose candidate lists an insertion refreshes, and those whose
    energy it compares before and after), the rows returned are exactly those whose node lies
    within cutoff + skin + L of a changed node, L the longest current edge of the elements at
    the changed nodes, measured here over every row and every element (``_rows_within`` in
    tests/conftest.py). A reach shrunk by any amount (the skin or L left out, a factor below
    one) leaves rows out and fails this at once; exact: both sides take the same distances."""
    returned, expected, equal = coarse_fig3_run.reach.T
    print(f"{returned.size} calls; rows returned per call: median {np.median(returned):.0f}, "
          f"largest {returned.max():.0f}; calls that differ from brute force: {np.sum(equal == 0)}")
    assert returned.size >= 200
    assert np.all(equal == 1), np.flatnonzero(equal == 0)
    assert np.array_equal(returned, expected)
