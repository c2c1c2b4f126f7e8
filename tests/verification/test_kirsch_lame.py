"""A circular hole in a plate (geometry.kind = "plate") against the closed forms of linear
elasticity, quasi-static by damped dynamic relaxation.

References:
- Kirsch (1898): a hole of radius a in an infinite plate under far-field stresses p_x, p_y
  (tension positive), polar angle theta from x, q = a^2 / r^2:
      sigma_rr = (p_x + p_y)/2 (1 - q) + (p_x - p_y)/2 (1 - 4 q + 3 q^2) cos 2 theta
      sigma_tt = (p_x + p_y)/2 (1 + q) - (p_x - p_y)/2 (1 + 3 q^2) cos 2 theta
  so the wall's hoop stress is (p_x + p_y) - 2 (p_x - p_y) cos 2 theta: 3 sigma at the
  springline and -sigma at the crown under uniaxial sigma. The same field holds in plane
  strain (it does not depend on the elastic constants).
- Lamé: a pressure p in the hole of an infinite plate gives sigma_rr = -p q, sigma_tt = p q.
What is compared: the hoop stress of the elements with an edge on the wall, fitted by
c0 + c2 cos 2 theta + s2 sin 2 theta over the whole ring (an element's hoop stress is set by
the stretch of its wall edge, so it stands for the wall value; the fit averages the
element-to-element scatter of the constant-strain elements, 10% of sigma at a/20), against
the wall values above; and the stress decay, averaged over the elements off the wall within
15 deg of a direction in radial bins out to 5a, against the closed form averaged at the same
elements' centroids.
Errors and tolerances. The plate is 40a across (the hole's influence, a^2 / r^2, is 0.25% at
its edges), meshed at a/20 on the wall growing to 2a; on a plate 20a across the springline
came out 2.7% high and the decay 2-2.7% (plate size: the free sides stiffen the ligament), and
halving the wall size did not change that; at 40a the plate-size error is a few tenths of a
per cent and what remains is the mesh: the wall's 126-gon and the elements' scatter, which
a/10 doubles (crown 3.1% off). Measured values are in each test; the tolerance is the issue's
3% of the closed form, the wall values relative to themselves and the decay relative to the
far-field stress (the errors are discretisation errors of a deterministic mesh: 1.2 to 10
times smaller than it, the tightest the Kirsch crown of the biaxial case, -0.5 MPa, a small
difference of large terms, and the Lamé wall, where the ring elements' hoop stress takes in
the steep radial strain over their height). Each run takes 3-5 s on one thread.
"""

import math

import numpy as np
import pytest

from fragdem.solver import Solver
from tests.conftest import load_model

RADIUS, WIDTH = 0.1, 4.0
PLATE = f"""\
[geometry]
kind = "plate"
width = "{WIDTH} m"
height = "{WIDTH} m"
hole = {{ radius = "{RADIUS} m", size = "{RADIUS / 20} m", growth = 0.25 }}
[mesh]
kind = "unstructured"
size = "{2 * RADIUS} m"
[material]
density = "2500 kg/m^3"
youngs_modulus = "10 GPa"
poissons_ratio = 0.25
[damping]
mass_proportional = "2000 1/s"
[solver]
end_time = "8 ms"
[output]
frames = 2
history_points = 10
"""
"""Mass damping of 2000 1/s is about critical for the plate's lowest modes (period ~6 ms); the
loads ramp over 2 ms and the run ends at 8 ms, when the kinetic energy is 3e-7 of the strain
energy or less (bound 1e-4: the stresses then settle to 1e-4 of their values)."""

RAMP = '{ ramp = "2 ms" }'
BINS = ((1.1, 1.3), (1.3, 1.6), (1.6, 2.0), (2.0, 3.0), (3.0, 5.0))
"""Radial bins r / a of the decay."""


def kirsch(p_x: float, p_y: float, r: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(sigma_rr, sigma_tt) of Kirsch's solution (module docstring)."""
    q = RADIUS ** 2 / r ** 2
    mean, half = 0.5 * (p_x + p_y), 0.5 * (p_x - p_y)
    cos2 = np.cos(2.0 * theta)
    return mean * (1 - q) + half * (1 - 4 * q + 3 * q * q) * cos2, mean * (1 + q) - half * (1 + 3 * q * q) * cos2


def _relaxed(text: str, tmp_path):
    """(model, polar coordinates (r, theta) of the centroids, sigma_rr, sigma_tt, the wall
    ring's mask) at the end of the run."""
    _, model = load_model(text, tmp_path)
    solver = Solver(model)
    snapshot = solver.snapshot_at(model.n_steps - 1)
    print(f"kinetic / strain energy at the end: {snapshot.kinetic_energy / snapshot.strain_energy:.2e}")
    assert snapshot.kinetic_energy < 1e-4 * snapshot.strain_energy
    offset = model.reference_nodes[model.triangles].mean(axis=1) - 0.5 * WIDTH
    r, theta = np.hypot(offset[:, 0], offset[:, 1]), np.arctan2(offset[:, 1], offset[:, 0])
    c, s = np.cos(theta), np.sin(theta)
    sxx, syy, sxy = snapshot.stress[:, 0], snapshot.stress[:, 1], snapshot.stress[:, 3]
    s_rr = sxx * c * c + syy * s * s + 2 * sxy * c * s
    s_tt = sxx * s * s + syy * c * c - 2 * sxy * c * s
    on_hole = np.zeros(model.n_nodes, bool)
    on_hole[model.mesh.groups["hole"]] = True
    ring = on_hole[model.triangles].sum(axis=1) == 2
    return r, theta, s_rr, s_tt, ring


def _wall_fit(theta, s_tt, ring) -> np.ndarray:
    """(c0, c2, s2) of the ring's hoop stress fitted by c0 + c2 cos 2 theta + s2 sin 2 theta."""
    t = theta[ring]
    basis = np.column_stack([np.ones(t.size), np.cos(2 * t), np.sin(2 * t)])
    return np.linalg.lstsq(basis, s_tt[ring], rcond=None)[0]


def _decay_errors(r, theta, s_rr, s_tt, ring, exact_rr, exact_tt, direction: float, scale: float):
    """Worst |mean FE - mean closed form| / scale over the radial bins along ``direction``
    [rad], for (sigma_rr, sigma_tt)."""
    along = np.abs(np.cos(theta - direction)) > math.cos(math.radians(15))
    worst = [0.0, 0.0]
    for lo, hi in BINS:
        chosen = along & ~ring & (r > lo * RADIUS) & (r < hi * RADIUS)
        assert chosen.sum() >= 4
        for k, (fe, exact) in enumerate(((s_rr, exact_rr), (s_tt, exact_tt))):
            worst[k] = max(worst[k], abs(fe[chosen].mean() - exact[chosen].mean()) / scale)
    return worst


@pytest.mark.slow
def test_kirsch_uniaxial_tension(tmp_path):
    """Far-field sigma = 1 MPa along y (normal tractions on the top and base, ramped), sides
    free: the wall's hoop stress 3 sigma at the springline (theta = 0) and -sigma at the crown
    (measured 1.0028 and 0.9885 of them), the shear term s2 0.1% of sigma; the decay of
    sigma_tt and sigma_rr along both within 0.98% of sigma (measured). Tolerance 3%."""
    sigma = 1e6
    loads = "".join(f'[[boundary.condition]]\ngroup = "{group}"\nnormal = {{ traction = "1 MPa", history = {RAMP} }}\n'
                    for group in ("top", "base"))
    r, theta, s_rr, s_tt, ring = _relaxed(PLATE + loads, tmp_path)
    c0, c2, s2 = _wall_fit(theta, s_tt, ring)
    springline, crown = (c0 + c2) / (3 * sigma), (c0 - c2) / (-sigma)
    exact_rr, exact_tt = kirsch(0.0, sigma, r, theta)
    decay = [_decay_errors(r, theta, s_rr, s_tt, ring, exact_rr, exact_tt, angle, sigma) for angle in (0, math.pi / 2)]
    print(f"Kirsch uniaxial: springline {springline:.4f}, crown {crown:.4f}, s2 {s2 / sigma:.4f}; decay "
          f"(rr, tt) at theta = 0: {decay[0][0]:.4f}, {decay[0][1]:.4f}; at 90 deg: {decay[1][0]:.4f}, {decay[1][1]:.4f}")
    assert abs(springline - 1) < 0.03
    assert abs(crown - 1) < 0.03
    assert abs(s2) < 0.03 * sigma
    assert max(max(pair) for pair in decay) < 0.03


@pytest.mark.slow
def test_kirsch_biaxial_in_situ_stress_excavated(tmp_path):
    """The tunnel's mechanics: the plate starts in the in-situ stress p_x = -0.5 MPa, p_y =
    -1 MPa ([initial.stress]), held by its traction on the outer sides and on the hole; the
    hole's is released over 4 ms (initial_traction falling from 1 to 0). The total stress is
    then Kirsch's for the far-field in-situ stress: the wall's hoop stress p_x + p_y - 2 (p_x -
    p_y) cos 2 theta, -2.5 MPa at the springline, -0.5 MPa at the crown (measured 1.0057 and
    1.0262 of them); the decay within 0.67% of |p_y| (measured). Tolerance 3%."""
    p_x, p_y = -0.5e6, -1e6
    text = PLATE + '[initial.stress]\nxx = "-0.5 MPa"\nyy = "-1 MPa"\n' + "".join(
        f'[[boundary.condition]]\ngroup = "{group}"\ninitial_traction = "constant"\n'
        for group in ("base", "top", "left", "right"))
    text += '[[boundary.condition]]\ngroup = "hole"\ninitial_traction = { table = [[0, 1], ["2 ms", 0]] }\n'
    r, theta, s_rr, s_tt, ring = _relaxed(text, tmp_path)
    c0, c2, s2 = _wall_fit(theta, s_tt, ring)
    springline = (c0 + c2) / (p_x + p_y + 2 * (p_y - p_x))
    crown = (c0 - c2) / (p_x + p_y - 2 * (p_y - p_x))
    exact_rr, exact_tt = kirsch(p_x, p_y, r, theta)
    decay = [_decay_errors(r, theta, s_rr, s_tt, ring, exact_rr, exact_tt, angle, abs(p_y))
             for angle in (0, math.pi / 2)]
    print(f"Kirsch biaxial (excavated): springline {springline:.4f}, crown {crown:.4f}, s2 {s2 / abs(p_y):.4f}; "
          f"decay (rr, tt) at 0: {decay[0][0]:.4f}, {decay[0][1]:.4f}; at 90 deg: {decay[1][0]:.4f}, {decay[1][1]:.4f}")
    assert abs(springline - 1) < 0.03
    assert abs(crown - 1) < 0.03
    assert abs(s2) < 0.03 * abs(p_y)
    assert max(max(pair) for pair in decay) < 0.03


@pytest.mark.slow
def test_lame_pressure_in_the_hole(tmp_path):
    """A pressure p = 1 MPa in the hole (ramped), outer sides free: sigma_tt = p at the wall
    all round (fit c0 measured 1.0185 of p) and the cos 2 theta and sin 2 theta terms vanish
    (0.09% of p); sigma_rr = -p q and sigma_tt = p q along both axes within 0.48% of p
    (measured). Tolerance 3%."""
    p = 1e6
    text = PLATE + f'[[boundary.condition]]\ngroup = "hole"\nnormal = {{ pressure = "1 MPa", history = {RAMP} }}\n'
    r, theta, s_rr, s_tt, ring = _relaxed(text, tmp_path)
    c0, c2, s2 = _wall_fit(theta, s_tt, ring)
    q = RADIUS ** 2 / r ** 2
    decay = [_decay_errors(r, theta, s_rr, s_tt, ring, -p * q, p * q, angle, p) for angle in (0, math.pi / 2)]
    print(f"Lame: wall c0 {c0 / p:.4f}, c2 {c2 / p:.4f}, s2 {s2 / p:.4f}; decay (rr, tt) at 0: {decay[0][0]:.4f}, "
          f"{decay[0][1]:.4f}; at 90 deg: {decay[1][0]:.4f}, {decay[1][1]:.4f}")
    assert abs(c0 / p - 1) < 0.03
    assert abs(c2) < 0.03 * p and abs(s2) < 0.03 * p
    assert max(max(pair) for pair in decay) < 0.03
