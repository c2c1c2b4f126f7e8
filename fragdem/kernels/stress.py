"""Derived stress measures (numpy, vectorised). Tension positive.

stress arrays are (m, 4) float64 (xx, yy, zz, xy) [Pa].
"""

import numpy as np


def principal_stresses(stress: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """In-plane principal stresses s_max >= s_min, each (m,) [Pa]:
    s = (sxx + syy)/2 +- sqrt(((sxx - syy)/2)^2 + sxy^2)."""
    centre = 0.5 * (stress[:, 0] + stress[:, 1])
    radius = np.hypot(0.5 * (stress[:, 0] - stress[:, 1]), stress[:, 3])
    return centre + radius, centre - radius


def von_mises(stress: np.ndarray) -> np.ndarray:
    """Von Mises stress with the out-of-plane component, (m,) [Pa]:
    sqrt(((sxx-syy)^2 + (syy-szz)^2 + (szz-sxx)^2)/2 + 3 sxy^2)."""
    sxx, syy, szz, sxy = stress.T
    return np.sqrt(0.5 * ((sxx - syy) ** 2 + (syy - szz) ** 2 + (szz - sxx) ** 2) + 3.0 * sxy ** 2)


def stress_tensor(stress: np.ndarray) -> np.ndarray:
    """(m, 9) row-major 3x3 tensors for VTK/ParaView."""
    tensor = np.zeros((stress.shape[0], 9))
    tensor[:, 0] = stress[:, 0]
    tensor[:, 4] = stress[:, 1]
    tensor[:, 8] = stress[:, 2]
    tensor[:, 1] = tensor[:, 3] = stress[:, 3]
    return tensor


def element_rotations(x: np.ndarray, triangles: np.ndarray, grad_n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(cos, sin) of the polar rotation R of each element's F = sum_a x_a (x) g_a, each (m,),
    as the corotational element computes it (fragdem.kernels.elements)."""
    f = np.einsum("eai,eaj->eij", x[triangles], grad_n)
    p = f[:, 0, 0] + f[:, 1, 1]
    q = f[:, 1, 0] - f[:, 0, 1]
    r = np.hypot(p, q)
    return p / r, q / r
