"""Absorbing boundary (Lysmer & Kuhlemeyer 1969): a plane P pulse and a plane S pulse at
normal incidence leave a column through its dashpot base with at most 5% of their energy
reflected.

Reference: for a plane wave at normal incidence on a boundary with dashpots rho c_p (normal)
and rho c_s (tangential) per unit area, the dashpot traction equals the traction the wave
carries, so the continuum reflects nothing; what the mesh reflects comes from its dispersion
and the lumped boundary, and falls with the wavelength over the element size.

Set-up: a block column 4 h wide and 2 c T high (c the wave's speed, T = 5 ms the pulse); a
sin^2 traction pulse of 1 MPa on the top, normal (P) or tangential (S); the sides on rollers
that keep the wave plane (x fixed for P, y fixed for S); the base absorbing. Once the pulse
has passed the base (t = height / c + 2 T, before its reflection could come back to the base),
the energy left in the column (kinetic + strain) over the work of the pulse is the reflected
fraction (it also counts any dispersed tail still on its way down, so it is an upper bound).
Measured (docs/verification.md): P at lambda / h = 10 (h = 0.4 m): 1.1e-3 unstructured, 1e-4
crossed; S at lambda / h = 5.6: 3.0e-3 unstructured, 1.4e-3 crossed, 2.1e-2 on the "right"
mesh; all below 3e-4 at half the size.
"""

import math

import numpy as np
import pytest

from fragdem.solver import Solver
from tests.conftest import load_model

E, NU, RHO = 1.0e9, 0.25, 2000.0
C_P = math.sqrt(E * (1 - NU) / (RHO * (1 + NU) * (1 - 2 * NU)))
C_S = math.sqrt(E / (2 * (1 + NU)) / RHO)
PULSE = 5e-3
"""Duration of the sin^2 pulse [s]: lambda_p = 3.9 m, lambda_s = 2.2 m."""


def _pulse_table(points: int = 41) -> str:
    t = np.linspace(0.0, PULSE, points)
    factor = np.sin(np.pi * t / PULSE) ** 2
    return "[" + ", ".join(f"[{float(a)!r}, {float(b)!r}]" for a, b in zip(t, factor)) + "]"


def _column(wave: str, size: float, mesh: str) -> tuple[str, float]:
    speed = C_P if wave == "P" else C_S
    height = 2.0 * speed * PULSE
    sides, load = (("x", f'y = {{ traction = "-1 MPa", history = {{ table = {_pulse_table()} }} }}') if wave == "P"
                   else ("y", f'x = {{ traction = "1 MPa", history = {{ table = {_pulse_table()} }} }}'))
    text = f"""\
[geometry]
kind = "block"
width = "{4 * size} m"
height = "{height} m"
[mesh]
kind = "{mesh}"
size = "{size} m"
[material]
density = "2000 kg/m^3"
youngs_modulus = "1 GPa"
poissons_ratio = 0.25
[[boundary.condition]]
group = "left"
{sides} = "fixed"
[[boundary.condition]]
group = "right"
{sides} = "fixed"
[[boundary.condition]]
group = "top"
{load}
[[boundary.condition]]
group = "base"
absorbing = true
[solver]
end_time = "{height / speed + 2 * PULSE} s"
"""
    return text, speed


def _reflected_fraction(tmp_path, wave: str, size: float, mesh: str) -> float:
    text, speed = _column(wave, size, mesh)
    _, model = load_model(text, tmp_path)
    snap = Solver(model).snapshot_at(model.n_steps)
    assert snap.relative_energy_error < 1e-6
    reflected = (snap.kinetic_energy + snap.strain_energy) / snap.load_work
    print(f"{wave} wave, {mesh} mesh, h = {size:g} m (lambda / h = {speed * PULSE / size:.3g}): reflected "
          f"{reflected:.2e} of {snap.load_work:.4g} J/m, absorbed {snap.absorbed_energy / snap.load_work:.4f}")
    return reflected


@pytest.mark.parametrize("mesh", ["crossed", "unstructured"])
@pytest.mark.parametrize("wave", ["P", "S"])
def test_pulse_at_normal_incidence_leaves_through_the_dashpots(tmp_path, wave, mesh):
    """At most 5% reflected on a coarse mesh (h = 0.4 m: lambda / h = 10 for P, 5.6 for S),
    and less on a mesh twice as fine."""
    coarse = _reflected_fraction(tmp_path, wave, 0.4, mesh)
    fine = _reflected_fraction(tmp_path, wave, 0.2, mesh)
    assert coarse < 0.05
    assert fine < coarse
