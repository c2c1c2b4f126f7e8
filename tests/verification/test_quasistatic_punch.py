"""Quasi-static bonded punch against an independent static FE solve, and mesh convergence.

Reference: the static linear plane-strain FE solution on the same mesh (tests/verification/
static_fe.py, scipy sparse). The dynamic run drives the bonded indenter to a small travel,
holds it, and lets heavy mass-proportional damping remove the kinetic energy. What separates
the two is the corotational element's geometric nonlinearity, of the order of the strain
under the punch (TRAVEL / thickness = 5e-5), and the kinetic energy left (below 1e-8 of the
strain energy): measured ratios differ from 1 by 3e-5 at most, so the bound is 3e-4.
"""

import numpy as np
import pytest

from fragdem.kernels.enumerations import DRIVEN, FIXED
from fragdem.solver import Solver
from tests.conftest import SMALL_DECK, load_model
from tests.verification.static_fe import driven_supports, solve_prescribed, stiffness_matrix

TRAVEL = 1e-4  # m, small against the 2 m layer: linear response
BOUND = 3e-4   # relative, from the measured 3e-5 (module docstring)


def punch_overrides(size, width=2.4):
    return [f"mesh.size={size}", f"indenter.width={width}", "indenter.contact='bonded'", f"indenter.stop_displacement={TRAVEL}",
            "damping.mass_proportional=1500.0", "solver.end_time=0.05"]


def static_force(model):
    k = stiffness_matrix(model.reference_nodes, model.triangles, model.youngs_modulus, model.poissons_ratio)
    prescribed, driven = driven_supports(model.dof_kind, FIXED, DRIVEN, TRAVEL)
    _, reaction = solve_prescribed(k, prescribed)
    return -reaction[2 * driven + 1].sum()


def dynamic_force(model):
    snap = Solver(model).snapshot_at(model.n_steps)
    assert snap.indenter_travel == pytest.approx(TRAVEL, rel=1e-12)
    assert snap.kinetic_energy < 1e-8 * snap.strain_energy
    return snap.indenter_force


def test_damped_dynamic_punch_matches_static_solve(tmp_path):
    """Indenter force within 3e-4 of the static FE reaction on the same mesh (measured 3e-5)."""
    _, model = load_model(SMALL_DECK, tmp_path, punch_overrides(0.25))
    reference = static_force(model)
    assert reference > 0
    force = dynamic_force(model)
    print(f"dynamic {force:.6g} N/m, static {reference:.6g} N/m, ratio {force / reference:.6f}")
    assert force == pytest.approx(reference, rel=BOUND)


@pytest.mark.slow
def test_punch_force_matches_the_static_solve_on_every_mesh(tmp_path):
    """Mesh refinement h = 1, 0.5, 0.25, 0.125 m (crossed meshes, a 2 m punch whose edges fall
    on nodes of every mesh): on each mesh the dynamic force equals the independent static
    solve on that mesh within 3e-4 (module docstring; measured 1.9e-5 to 2.8e-5), and the force changes by more than
    fifty times that bound from one mesh to the next (the comparison is sharp enough to
    see a mesh's discretisation error). The static forces decrease towards the limit with
    shrinking changes (the rigid bonded punch's corner singularities set the rate, measured
    1.1 in the change of the force)."""
    sizes = [1.0, 0.5, 0.25, 0.125]
    forces, references = [], []
    for h in sizes:
        _, model = load_model(SMALL_DECK, tmp_path, punch_overrides(h, width=2.0))
        references.append(static_force(model))
        forces.append(dynamic_force(model))
    forces, references = np.array(forces), np.array(references)
    ratios = forces / references
    print(f"static {references}, dynamic / static - 1: {ratios - 1}")
    np.testing.assert_allclose(ratios, 1.0, rtol=0, atol=BOUND)
    changes = np.abs(np.diff(references))
    assert np.all(changes > 50 * BOUND * references[1:])
    assert np.all(np.diff(references) < 0) and np.all(changes[1:] < changes[:-1])
