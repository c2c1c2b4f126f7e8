"""Verification of uniaxial compression between rigid platens ([[platen]], fragdem.platens).

References:
- Elastic block between frictionless platens: with no shear on its ends and free sides, a
  block of any mesh of linear triangles is in exactly uniform uniaxial stress sigma_yy = -F / W
  (plane strain, sigma_zz = nu sigma_yy), so (F / W) / (travel / H) = E / (1 - nu^2), the
  plane-strain modulus, once the loading has stopped and the damping has taken out the motion
  (quasi-static). The travel also includes the two penalty contacts' closure sigma / k_n each:
  the measured ratio falls short of 1 by 2 sigma / (k_n travel / H) (0.21% here), and with that
  closure taken off it matches to the residual oscillation left by the damping (measured 2e-5).
- Energy balance: central differences conserve the leapfrog energy exactly for linear forces,
  and the platens' work is booked as dt/2 F_n . (V_{n-1/2} + V_{n+1/2}), the same form, so the
  elastic balance closes to round-off (measured 1.3e-10; the bound the issue sets is 0.5%) and the
  fragmenting one to the insertion and contact bookkeeping (bound 2%).
- Brittle specimen: in uniform uniaxial stress every element meets the compressive criterion
  (eq 7, s_max = 0) when sigma = sigma_c(A) of the intact specimen's area, the size-law
  strength. Frictionless platens give that uniform state, so the peak stress equals
  sigma_c(A) to the loading's dynamic overshoot; frictional platens hold the ends against the
  lateral expansion, which concentrates the stress at the specimen's corners, where the first
  elements fail below the mean and the failure runs through the specimen (the model has no
  fracture energy to arrest it): the peak falls below sigma_c(A).
"""

import math

import numpy as np
import pytest

from fragdem.kernels.enumerations import PL_FY
from fragdem.solver import Solver
from tests.conftest import load_model

E, NU = 30e9, 0.25
WIDTH, HEIGHT = 0.05, 0.1
STIFFNESS = 3e14

ELASTIC = f"""\
[geometry]
kind = "block"
width = "50 mm"
height = "100 mm"
[mesh]
kind = "crossed"
size = "5 mm"
[material]
density = "2600 kg/m^3"
youngs_modulus = "{E:g} Pa"
poissons_ratio = {NU}
[fracture]
scheme = "elastic"
[interface]
normal_stiffness = "{STIFFNESS:g} Pa/m"
shear_stiffness = "{STIFFNESS:g} Pa/m"
friction = 0.0
[[platen]]
name = "lower"
box = ["-5 mm", "55 mm", "-5 mm", "0 mm"]
[[platen]]
name = "upper"
box = ["-5 mm", "55 mm", "100 mm", "105 mm"]
velocity = ["0 m/s", "-0.02 m/s"]
history = {{ table = [[0, 0], ["0.25 ms", 1], ["0.75 ms", 1], ["1 ms", 0]] }}
[damping]
mass_proportional = "2000 1/s"
[solver]
end_time = "2.5 ms"
[output]
frames = 2
history_points = 50
"""
"""Loaded by the upper platen to 1.5e-5 m (strain 1.5e-4) over 1 ms, then held for 1.5 ms, in
which the mass damping (alpha = 2000 1/s: the motion decays as exp(-alpha t / 2)) takes out the
ringing of the loading."""


def _march(model, every: int):
    """Snapshots of a run every ``every`` steps and at the end."""
    solver = Solver(model)
    steps = list(range(0, model.n_steps, every)) + [model.n_steps]
    return [solver.snapshot_at(step) for step in steps]


@pytest.mark.slow
def test_elastic_block_between_frictionless_platens_has_the_plane_strain_modulus(tmp_path):
    """(F / W) / (travel / H) within 1% of E / (1 - nu^2) (the issue's bound; measured
    0.9979), and within 2e-4 of it once the contacts' closure 2 sigma / k_n is taken off the
    travel (measured 2e-5: what is left of the damped ringing); both platens carry the same
    force (static equilibrium, measured 2e-4 apart, bound 2e-3); the energy balance within
    1e-8 at every snapshot (measured 1.3e-10 at worst, early in the loading where the energies
    are smallest: round-off)."""
    _, model = load_model(ELASTIC, tmp_path)
    snaps = _march(model, 200)
    last = snaps[-1]
    upper, lower = model.platens[1], model.platens[0]
    force = -float(last.platen_force[1, 1])
    travel = upper.travel(last.platen_displacement[1])
    assert travel == pytest.approx(1.5e-5, rel=1e-6)
    stress = force / WIDTH
    modulus = E / (1.0 - NU ** 2)
    apparent = stress / (travel / HEIGHT)
    assert abs(apparent / modulus - 1.0) < 0.01, apparent / modulus
    closure = 2.0 * stress / STIFFNESS
    corrected = stress / ((travel - closure) / HEIGHT)
    assert abs(corrected / modulus - 1.0) < 2e-4, corrected / modulus
    assert float(last.platen_force[0, 1]) == pytest.approx(force, rel=2e-3)
    assert lower.travel(last.platen_displacement[0]) == 0.0
    worst = max(snap.relative_energy_error for snap in snaps)
    print(f"apparent / plane-strain modulus {apparent / modulus:.6f}, without the closure "
          f"{corrected / modulus:.7f}, energy error up to {worst:.3g}")
    assert worst < 1e-8
    assert last.platen_work == pytest.approx(last.external_work, rel=1e-12)
    assert last.platen_work > 0.0


BRITTLE_SPECIMEN = """\
[geometry]
kind = "block"
width = "50 mm"
height = "100 mm"
[mesh]
kind = "crossed"
size = "5 mm"
[material]
density = "2400 kg/m^3"
youngs_modulus = "20 GPa"
poissons_ratio = 0.25
cohesion = "15 MPa"
friction_angle = "35 deg"
[fracture]
scheme = "brittle"
compressive_strength = { law = "power", reference = "60 MPa", reference_area = "5e-3 m^2", exponent = 0.1 }
tensile_strength = { law = "power", reference = "6 MPa", reference_area = "5e-3 m^2", exponent = 0.1 }
"""
"""The brittle 50 x 100 mm specimen of cases/ucs.toml with uniform size-law strengths, on a 5 mm
mesh: geometry, mesh, material and fracture (the tests add the interface and the loading)."""

BRITTLE = BRITTLE_SPECIMEN + """\
[interface]
normal_stiffness = "1e12 Pa/m"
shear_stiffness = "1e12 Pa/m"
friction = 0.577
[[platen]]
name = "lower"
box = ["-10 mm", "60 mm", "-10 mm", "0 mm"]
friction = FRICTION
[[platen]]
name = "upper"
box = ["-10 mm", "60 mm", "100 mm", "110 mm"]
velocity = ["0 m/s", "-0.2 m/s"]
history = { ramp = "0.2 ms" }
friction = FRICTION
[damping]
stiffness_proportional = "2e-7 s"
[solver]
end_time = "2.2 ms"
[output]
frames = 2
history_points = 50
"""
"""The specimen of cases/ucs.toml on a coarser mesh, loaded twice as fast (the peak after
about 1.5 ms, fifty transits of the P wave), with uniform strengths."""

SPECIMEN_AREA = WIDTH * HEIGHT


def _peak_stress(model):
    """(peak of -F_upper / W [Pa], snapshots): the force read after every step."""
    solver = Solver(model)
    peak = 0.0
    snaps = []
    while solver.state.step < model.n_steps:
        solver.advance(1)
        peak = max(peak, -float(solver.state.platen_state[1, PL_FY]) / WIDTH)
        if solver.state.step % 500 == 0:
            snaps.append(solver.snapshot_at(solver.state.step))
    snaps.append(solver.snapshot_at(model.n_steps))
    return peak, snaps


@pytest.mark.slow
@pytest.mark.parametrize("friction, low, high", [(0.0, 0.997, 1.003), (0.25, 0.9, 0.99)],
                         ids=["frictionless", "frictional"])
def test_brittle_peak_stress_against_the_size_law_strength(tmp_path, friction, low, high):
    """Peak / sigma_c(A of the specimen): frictionless platens within 0.003 of 1 (uniform
    stress: the peak is sigma_c to the dynamic overshoot of the loading, measured 1.0002),
    frictional platens (mu = 0.25) 0.9..0.99 (measured 0.960: the end restraint concentrates
    the stress at the corners, which fail first, below the mean stress, and the failure runs
    through the specimen; the upper bound is the claim that friction lowers the peak). The
    specimen breaks (several fragments) and the energy balance stays within 2% (the issue's
    bound for fragmenting runs; measured up to 0.85% frictionless, 0.52% frictional, the
    insertion and contact bookkeeping of some hundred fragments)."""
    _, model = load_model(BRITTLE.replace("FRICTION", str(friction)), tmp_path)
    strength = float(model.compressive_strength(np.array([SPECIMEN_AREA]))[0])
    assert strength == pytest.approx(60e6, rel=1e-12)
    peak, snaps = _peak_stress(model)
    ratio = peak / strength
    print(f"friction {friction}: peak {peak / 1e6:.4g} MPa = {ratio:.4f} sigma_c(A), energy error up to "
          f"{max(s.relative_energy_error for s in snaps):.3g}")
    assert low < ratio < high, ratio
    last = snaps[-1]
    assert last.n_fragments > 2 and sum(last.crack_counts) > 0
    assert max(snap.relative_energy_error for snap in snaps) < 0.02
    assert math.isfinite(last.energy_error)
