"""The initial state of a model, from the deck's [initial] section (fragdem.deck.initial has
the fields): the nodes' velocity field and the elements' in-situ stress.

What holds, and why:
- The in-situ stress sigma0 is linear in y (uniform without gravity or gradient). An element
  starts with sigma0 at its centroid, and its stress is S = S0 + C : eps in the corotated frame
  (fragdem.kernels.elements.prestressed_element_forces): at zero displacement the stress is
  sigma0, and a rigid rotation carries it along. For a linear field the CST's internal forces
  of the centroid value are the exact integral of B^T sigma0, which the lumped gravity forces
  (the consistent load of a uniform body force on linear elements, A rho g / 3 per corner) and
  the consistent loads of ``initial_traction`` conditions balance exactly: the model starts in
  equilibrium to round-off and stays at rest.
- Strain energy. The snapshot's strain energy is 1/2 sigma : C^-1 : sigma of the element
  stress, which with sigma = sigma0 + C eps is E0 + sigma0 : eps + 1/2 eps : C : eps, E0 the
  energy of the initial stress. So the balance books E0 as energy given at t = 0 (in
  external_work, as the initial kinetic energy is); the work of the tractions that hold the
  stress then pays for sigma0 : eps. The element forces are the exact derivative of that
  energy (R S plus a skew part, since S0 need not commute with U:
  fragdem.kernels.elements.prestressed_element_forces), so the balance closes as it does
  without an initial stress.
- The fracture criteria see the total stress: an in-situ stress beyond the strength breaks
  the elements in the first step.
- The velocity field is set on the free degrees of freedom; fixed ones stay at rest, driven
  and prescribed ones keep their drive's velocity (fragdem.state.State.initial).
"""

from __future__ import annotations

import numpy as np

from fragdem.kernels.enumerations import FREE


def stress_field(spec, density: float, gravity: float, poissons_ratio: float):
    """sigma0 as a function of points (k, 2) [m] -> (k, 4) (xx, yy, zz, xy) [Pa], from the
    deck's initial.stress ``spec`` (module docstring of fragdem.deck.initial); gravity [m/s^2]
    the magnitude of the vertical gravity."""
    rho_g = density * gravity
    gradient_xx = (spec.lateral_ratio * rho_g if spec.lateral_ratio is not None
                   else spec.gradient_xx if spec.gradient_xx is not None else 0.0)
    datum = spec.datum_y if spec.datum_y is not None else 0.0

    def at(points: np.ndarray) -> np.ndarray:
        height = points[:, 1] - datum
        stress = np.empty((points.shape[0], 4))
        stress[:, 0] = spec.xx + gradient_xx * height
        stress[:, 1] = spec.yy + rho_g * height
        stress[:, 2] = poissons_ratio * (stress[:, 0] + stress[:, 1])
        stress[:, 3] = spec.xy
        return stress

    return at


def element_initial_stress(stress_at, nodes: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(m, 4) sigma0 at each element's centroid."""
    return np.ascontiguousarray(stress_at(nodes[triangles].mean(axis=1)))


def initial_strain_energy(stress: np.ndarray, area: np.ndarray, youngs_modulus: float, poissons_ratio: float) -> float:
    """E0 = sum_e A_e sigma0 : C^-1 : sigma0 / 2 [J/m] (the form of
    fragdem.kernels.elements.strain_energy, in numpy)."""
    sxx, syy, szz, sxy = stress.T
    nu, inv_e = poissons_ratio, 1.0 / youngs_modulus
    exx = (sxx - nu * (syy + szz)) * inv_e
    eyy = (syy - nu * (sxx + szz)) * inv_e
    ezz = (szz - nu * (sxx + syy)) * inv_e
    gxy = 2.0 * (1.0 + nu) * sxy * inv_e
    return float(np.sum(0.5 * area * (sxx * exx + syy * eyy + szz * ezz + sxy * gxy)))


def velocity_field(spec, nodes: np.ndarray, dof_kind: np.ndarray) -> np.ndarray:
    """(n, 2) initial velocity v = uniform + L (x - centre) on the FREE dofs, zero elsewhere."""
    v = np.zeros(nodes.shape)
    if spec.uniform is not None:
        v += np.asarray(spec.uniform, dtype=np.float64)
    lxx, lyy, lxy = spec.rate_tensor()
    if spec.centre is not None:
        r = nodes - np.asarray(spec.centre, dtype=np.float64)
        v[:, 0] += lxx * r[:, 0] + lxy * r[:, 1]
        v[:, 1] += lxy * r[:, 0] + lyy * r[:, 1]
    return np.where(dof_kind == FREE, v, 0.0)


def describe_initial(deck) -> list[str]:
    """Lines of ``fragdem validate`` for the initial state."""
    initial = deck.initial
    if initial is None:
        return []
    lines = []
    if initial.velocity is not None:
        spec = initial.velocity
        parts = [f"uniform ({spec.uniform[0]:g}, {spec.uniform[1]:g}) m/s"] if spec.uniform is not None else []
        if spec.centre is not None:
            lxx, lyy, lxy = spec.rate_tensor()
            parts.append(f"strain rate (xx {lxx:g}, yy {lyy:g}, xy {lxy:g}) 1/s about ({spec.centre[0]:g}, "
                         f"{spec.centre[1]:g}) m")
        lines.append("Initial:    velocity " + " + ".join(parts) + " on the free degrees of freedom")
    if initial.stress is not None:
        s = initial.stress
        text = f"stress xx {s.xx:g}, yy {s.yy:g}, xy {s.xy:g} Pa"
        if s.datum_y is not None:
            rho_g = deck.material.density * deck.solver.gravity
            gradient_xx = s.lateral_ratio * rho_g if s.lateral_ratio is not None else s.gradient_xx or 0.0
            text += f" at y = {s.datum_y:g} m, d/dy: xx {gradient_xx:g}, yy {rho_g:g} Pa/m"
        lines.append(f"Initial:    {text}; zz = nu (xx + yy)")
    return lines
