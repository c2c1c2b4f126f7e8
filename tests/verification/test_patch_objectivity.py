"""Element-level verification of the corotational CST.

References: the patch test (Irons & Razzaque 1972; any linear displacement field must be
reproduced exactly by constant-strain elements, with zero net force at interior nodes), and
objectivity of the corotational formulation (a rigid rotation leaves stress unchanged in the
body frame). The expected stress is computed independently with scipy's polar decomposition.
"""

import numpy as np
import pytest
from scipy.linalg import polar

from fragdem.kernels.elements import element_forces, gather_node_forces
from fragdem.mesh import layer_mesh
from fragdem.mesh import node_element_incidence
from fragdem.model import shape_gradients

E, NU = 3500e6, 0.35
LAM = E * NU / ((1 + NU) * (1 - 2 * NU))
MU = E / (2 * (1 + NU))


def corotational_stress(deformation_gradient):
    """R S R^T with S = lam tr(U - I) I + 2 mu (U - I), F = R U; returns (xx, yy, zz, xy)."""
    rotation, stretch = polar(deformation_gradient, side="right")
    strain = stretch - np.eye(2)
    s = LAM * np.trace(strain) * np.eye(2) + 2 * MU * strain
    sigma = rotation @ s @ rotation.T
    return np.array([sigma[0, 0], sigma[1, 1], LAM * np.trace(strain), sigma[0, 1]])


def evaluate(mesh, positions):
    area, grad = shape_gradients(mesh.nodes, mesh.triangles)
    m = mesh.triangles.shape[0]
    stress = np.zeros((m, 4))
    elem_force = np.zeros((m, 3, 2))
    element_forces(positions, np.zeros_like(positions), mesh.triangles, grad, area, LAM, MU, 0.0, 1e-6,
                   stress, elem_force, np.zeros(m), np.zeros((m, 5)))
    ptr, eid, corner = node_element_incidence(mesh.triangles, mesh.nodes.shape[0])
    node_force = np.zeros_like(positions)
    gather_node_forces(np.stack([ptr[:-1], ptr[1:]], axis=1), eid, corner, elem_force, node_force)
    return stress, node_force


@pytest.fixture(scope="module")
def mesh():
    return layer_mesh(1.0, 1.0, 0.15, "unstructured")


def test_patch_linear_field_gives_exact_uniform_stress(mesh):
    """Linear field x = F X + b: every element has the stress of F (round-off), interior
    nodes carry no net force."""
    f = np.array([[1.0 + 1e-3, 2e-4], [-5e-4, 1.0 + 3e-4]])
    positions = np.ascontiguousarray(mesh.nodes @ f.T + np.array([0.3, -0.2]))
    stress, node_force = evaluate(mesh, positions)
    expected = corotational_stress(f)
    scale = np.abs(expected).max()
    assert np.abs(stress - expected).max() < 1e-9 * scale
    boundary = np.unique(np.concatenate(list(mesh.groups.values())))
    interior = np.setdiff1d(np.arange(mesh.nodes.shape[0]), boundary)
    assert interior.size > 10
    typical_force = scale * 0.15
    assert np.abs(node_force[interior]).max() < 1e-9 * typical_force


@pytest.mark.parametrize("angle_deg", [90.0, 37.0, 180.0, -135.0])
def test_rigid_rotation_is_stress_free(mesh, angle_deg):
    """A block rotated rigidly keeps stresses below 1e-8 E."""
    t = np.radians(angle_deg)
    r = np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])
    positions = np.ascontiguousarray(mesh.nodes @ r.T + np.array([5.0, 1.0]))
    stress, node_force = evaluate(mesh, positions)
    assert np.abs(stress).max() < 1e-8 * E
    assert np.abs(node_force).max() < 1e-8 * E * 0.15


def test_rotation_of_strained_block_rotates_stress(mesh):
    """Objectivity: stress(R F) = R stress(F) R^T."""
    f = np.array([[1.002, 5e-4], [1e-4, 0.999]])
    t = np.radians(90.0)
    r = np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])
    stress0, _ = evaluate(mesh, np.ascontiguousarray(mesh.nodes @ f.T))
    stress1, _ = evaluate(mesh, np.ascontiguousarray(mesh.nodes @ (r @ f).T))
    sigma0 = np.array([[stress0[0, 0], stress0[0, 3]], [stress0[0, 3], stress0[0, 1]]])
    rotated = r @ sigma0 @ r.T
    expected = np.array([rotated[0, 0], rotated[1, 1], stress0[0, 2], rotated[0, 1]])
    assert np.abs(stress1 - expected).max() < 1e-9 * np.abs(stress0).max()
