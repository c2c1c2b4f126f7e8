"""The cushion springs of a disc's jaws (fragdem.kernels.cushion): forces are minus the gradient
of the stored energy, compression only, and the upper jaw's total is what the step records."""

import numpy as np
import pytest

from fragdem.kernels.cushion import cushion_forces
from fragdem.kernels.enumerations import CU_NX, CU_NY, CU_OFFSET, CU_STIFFNESS, CU_UPPER, N_CUSHION


def springs(seed=3):
    """Six nodes on a unit circle about (0.5, 0.5): three near the top (upper jaw), three near
    the bottom, their reference positions and cushion data; stiffnesses ~1e9 N/m per m."""
    rng = np.random.default_rng(seed)
    angle = np.concatenate([0.5 * np.pi + np.array([-0.1, 0.0, 0.1]), -0.5 * np.pi + np.array([-0.1, 0.0, 0.1])])
    reference = 0.5 + 0.5 * np.column_stack([np.cos(angle), np.sin(angle)])
    data = np.zeros((6, N_CUSHION))
    data[:, CU_STIFFNESS] = 1e9 * rng.uniform(0.5, 1.5, 6)
    data[:, CU_NX], data[:, CU_NY] = np.cos(angle), np.sin(angle)
    data[:, CU_OFFSET] = np.einsum("ij,ij->i", reference, data[:, [CU_NX, CU_NY]])
    data[:3, CU_UPPER] = 1.0
    # two extra free nodes that no spring touches
    return np.vstack([reference, [[0.5, 0.5], [0.2, 0.6]]]), np.arange(6, dtype=np.int64), data


def energy_and_force(x, nodes, data, travel):
    force = np.zeros_like(x)
    fx, fy, stored = cushion_forces(x, nodes, data, travel, force)
    return stored, force, (fx, fy)


@pytest.mark.parametrize("travel", [0.0, 1.3e-3])
def test_forces_are_minus_the_gradient_of_the_energy(travel):
    """Central differences of the stored energy against every node coordinate, with some springs
    squeezed and some open (closure < 0: no force, no energy)."""
    reference, nodes, data = springs()
    rng = np.random.default_rng(7)
    x = reference + rng.normal(0.0, 1e-3, reference.shape)
    stored, force, _ = energy_and_force(x, nodes, data, travel)
    closure = (np.einsum("ij,ij->i", x[nodes], data[:, [CU_NX, CU_NY]]) - data[:, CU_OFFSET]
               + data[:, CU_UPPER] * travel * data[:, CU_NY])
    assert (closure > 0).any() and (closure < 0).any()
    assert stored == pytest.approx(np.sum(0.5 * data[:, CU_STIFFNESS] * np.maximum(closure, 0) ** 2), rel=1e-12)
    h = 1e-7
    for i in range(x.shape[0]):
        for d in range(2):
            plus, minus = x.copy(), x.copy()
            plus[i, d] += h
            minus[i, d] -= h
            gradient = (energy_and_force(plus, nodes, data, travel)[0]
                        - energy_and_force(minus, nodes, data, travel)[0]) / (2 * h)
            assert force[i, d] == pytest.approx(-gradient, rel=1e-6, abs=1e-6 * np.abs(force).max())
    assert np.all(force[6:] == 0.0)
    np.testing.assert_array_equal(force[nodes[closure <= 0]], 0.0)


def test_jaw_travel_squeezes_the_upper_springs_and_their_sum_is_the_jaw_force():
    """At the reference positions, a travel t closes each upper spring by t |n_y| (the jaw
    moves down, u_jaw = (0, -t)) and leaves the lower ones unloaded; the returned (fx, fy) is
    the total force of the upper springs on the disc, -sum k_i t |n_y| n_i (downward); the
    force on the jaw is its opposite, and d(energy)/d(travel) = -fy (the jaw's power per speed)."""
    reference, nodes, data = springs()
    travel = 2e-3
    stored, force, (fx, fy) = energy_and_force(reference, nodes, data, travel)
    k, n = data[:3, CU_STIFFNESS], data[:3, [CU_NX, CU_NY]]
    expected = -(k * travel * n[:, 1])[:, None] * n
    np.testing.assert_allclose(force[:3], expected, rtol=1e-12)
    np.testing.assert_array_equal(force[3:], 0.0)
    assert (fx, fy) == (pytest.approx(expected[:, 0].sum(), abs=1e-9 * abs(fy)), pytest.approx(expected[:, 1].sum()))
    assert fy < 0
    h = 1e-8
    rate = (energy_and_force(reference, nodes, data, travel + h)[0]
            - energy_and_force(reference, nodes, data, travel - h)[0]) / (2 * h)
    assert rate == pytest.approx(-fy, rel=1e-6)
