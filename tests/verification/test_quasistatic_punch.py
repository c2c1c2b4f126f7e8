"""Quasi-static bonded punch against an independent static FE solve, and mesh convergence.

Reference: the static linear plane-strain FE solution on the same mesh (tests/verification/
static_fe.py, scipy sparse). The dynamic run drives the bonded indenter to a small travel,
holds it, and lets heavy mass-proportional damping remove the kinetic energy; the indenter
force must match the static reaction within 1% (DESIGN.md section 7).
"""

import numpy as np
import pytest

from fragdem.kernels.enumerations import DRIVEN, FIXED
from fragdem.solver import Solver
from tests.conftest import SMALL_DECK, load_model
from tests.verification.static_fe import driven_supports, solve_prescribed, stiffness_matrix

TRAVEL = 1e-4  # m, small against the 2 m layer: linear response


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
    """Indenter force within 1% of the static FE reaction on the same mesh."""
    _, model = load_model(SMALL_DECK, tmp_path, punch_overrides(0.25))
    reference = static_force(model)
    assert reference > 0
    force = dynamic_force(model)
    print(f"dynamic {force:.6g} N/m, static {reference:.6g} N/m, ratio {force / reference:.5f}")
    assert force == pytest.approx(reference, rel=0.01)


def test_punch_force_converges_with_mesh_refinement(tmp_path):
    """Mesh convergence of the quasi-static punch force with a fitted rate.

    Successive differences |F(h) - F(h/2)| fall as h^p; the fit over h = 1, 0.5, 0.25, 0.125 m
    (crossed meshes). The punch is 2 m wide so that its edges fall on nodes of every mesh and
    only the discretisation changes. The rigid bonded punch has stress singularities at its
    corners, so the force converges more slowly than the O(h^2) of a smooth energy norm; the
    test accepts rates 0.6 to 2.2 and requires each refinement to shrink the change."""
    sizes = [1.0, 0.5, 0.25, 0.125]
    forces = [dynamic_force(load_model(SMALL_DECK, tmp_path, punch_overrides(h, width=2.0))[1]) for h in sizes]
    differences = np.abs(np.diff(forces))
    assert np.all(differences[1:] < differences[:-1])
    rate = np.polyfit(np.log(sizes[:-1]), np.log(differences), 1)[0]
    print(f"punch forces {forces}, fitted rate {rate:.2f}")
    assert 0.6 < rate < 2.2
