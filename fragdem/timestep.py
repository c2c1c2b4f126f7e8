"""Stable explicit time step (paper eqs 26 and 27, plus the contact-stiffness limit).

Numpy only: ``fragdem validate`` reports the step without compiling any kernel.

- ``eq27``: dt <= eta L sqrt(rho (1+nu)(1-2nu) / (E (1-nu))) = eta L / c_p, with L the
  smallest element altitude.
- ``eq26``: dt <= 2 (sqrt(1 + D^2) - D) / omega_max, D = alpha/(2 omega) + beta omega/2 the
  fraction of critical damping at omega_max. omega_max is bounded from above by the largest
  element eigenfrequency of M_e^-1 K_e with the element's lumped mass (element eigenvalue
  inequality), so the bound is rigorous for the assembled mesh.
- ``contact``: the same formula with omega^2 = omega_max^2 + omega_c^2. Against the rigid
  indenter omega_c^2 = max_i k_n l_i / m_i over boundary nodes (tributary length l_i, mass
  m_i); between bodies (fragmenting schemes, meshes of several bodies) the worst case of two
  element corners of mass rho A / 3 joined over one edge length, 2 k_n l_max / m_corner
  (fragdem.model). A node pressed by a penalty spring sees both stiffnesses.
- ``eq21``: explicit viscoplasticity (Omega < 1/2), Cormeau's limit
  dt <= 4 (1+nu)(1-2nu) F0 / (gamma (1 - 2nu + sin^2 phi) E), F0 = c cos phi. (The paper
  prints nu where the fluidity gamma belongs.) The limit is derived for the linear flow
  function Phi = F/F0; for the others it is divided by the slope F0 Phi'(F) at F = F0 (N for
  the power law, M e^M for the exponential; never by less than 1), so it holds up to an
  overstress equal to F0.
"""

from __future__ import annotations

import math

import numpy as np


def p_wave_speed(youngs_modulus: float, poissons_ratio: float, density: float) -> float:
    """Plane-strain P-wave speed c_p = sqrt(E (1-nu) / (rho (1+nu) (1-2nu))) [m/s]."""
    nu = poissons_ratio
    return float(np.sqrt(youngs_modulus * (1.0 - nu) / (density * (1.0 + nu) * (1.0 - 2.0 * nu))))


def rayleigh_wave_speed(youngs_modulus: float, poissons_ratio: float, density: float) -> float:
    """Rayleigh wave speed c_R [m/s] by Viktorov's approximation
    c_R = c_s (0.862 + 1.14 nu) / (1 + nu), c_s = sqrt(mu / rho) (within 0.5% for 0 <= nu <= 0.5)."""
    nu = poissons_ratio
    c_s = math.sqrt(youngs_modulus / (2.0 * (1.0 + nu) * density))
    return c_s * (0.862 + 1.14 * nu) / (1.0 + nu)


def max_element_frequency(grad_n: np.ndarray, area: np.ndarray, lam: float, mu: float,
                          density: float) -> float:
    """Largest eigenfrequency omega [rad/s] over elements of (rho A/3)^-1 K_e.

    grad_n: (m, 3, 2) float64 shape-function gradients [1/m]; area: (m,) [m^2].
    """
    m = grad_n.shape[0]
    b = np.zeros((m, 3, 6))
    b[:, 0, 0::2] = grad_n[:, :, 0]
    b[:, 1, 1::2] = grad_n[:, :, 1]
    b[:, 2, 0::2] = grad_n[:, :, 1]
    b[:, 2, 1::2] = grad_n[:, :, 0]
    d = np.array([[lam + 2 * mu, lam, 0.0], [lam, lam + 2 * mu, 0.0], [0.0, 0.0, mu]])
    # K_e / m_node = B^T D B * A / (rho A / 3) = 3 B^T D B / rho
    k_over_m = 3.0 / density * np.einsum("eki,kl,elj->eij", b, d, b)
    # eigvalsh on chunks keeps memory modest on large meshes
    omega_sq = 0.0
    for start in range(0, m, 65536):
        omega_sq = max(omega_sq, float(np.linalg.eigvalsh(k_over_m[start:start + 65536])[:, -1].max()))
    return float(np.sqrt(omega_sq))


def damped_limit(omega: float, alpha: float, beta: float) -> float:
    """Eq 26: 2 (sqrt(1 + D^2) - D) / omega with D = alpha/(2 omega) + beta omega / 2."""
    damping_fraction = alpha / (2.0 * omega) + beta * omega / 2.0
    return float(2.0 * (np.sqrt(1.0 + damping_fraction ** 2) - damping_fraction) / omega)


def time_step_limits(*, min_altitude: float, eta: float, c_p: float, omega_elements: float,
                     alpha: float, beta: float, contact_omega_sq: float) -> dict[str, float]:
    """All stability limits [s], keyed by name ('eq27', 'eq26' and, with contact, 'contact')."""
    limits = {
        "eq27": eta * min_altitude / c_p,
        "eq26": damped_limit(omega_elements, alpha, beta),
    }
    if contact_omega_sq > 0.0:
        limits["contact"] = damped_limit(float(np.sqrt(omega_elements ** 2 + contact_omega_sq)), alpha, beta)
    return limits


def viscoplastic_limit(youngs_modulus: float, poissons_ratio: float, cohesion: float, friction_angle: float,
                       fluidity: float, flow_function: str, exponent: float) -> float:
    """Eq 21 (Cormeau) for explicit Perzyna viscoplasticity [s], see the module docstring."""
    nu, phi = poissons_ratio, friction_angle
    f0 = cohesion * math.cos(phi)
    linear = 4.0 * (1.0 + nu) * (1.0 - 2.0 * nu) * f0 / (
        fluidity * (1.0 - 2.0 * nu + math.sin(phi) ** 2) * youngs_modulus)
    slope = exponent if flow_function == "power" else exponent * math.exp(exponent)
    return linear / max(1.0, slope)
