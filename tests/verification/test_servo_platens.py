"""Verification of force-controlled (servo) platens ([[platen]] with ``servo``, fragdem.platens).

References:
- The servo's lag (fragdem.platens): the platen's speed is v = g (T - F), and against a
  quasi-static elastic specimen the force follows F' = K_eff v, K_eff the series stiffness of
  the specimen E' W / H (E' = E / (1 - nu^2), plane strain, uniform uniaxial stress between
  frictionless platens) and of the two contacts k_n W each. So F - T obeys
  (F - T)' = -g K_eff (F - T) - T': a first-order lag of time constant tau = 1 / (g K_eff).
  On a ramp T = R t the error settles at -R tau; once the target holds it decays as
  exp(-t / tau). Both are checked against the closed form; what is left is the specimen's
  dynamics (waves of period 2 H / c, 31 us, against tau = 0.12 ms) and the damping.
- Modulus: once the servo has brought the force to its held target and the mass damping has
  taken out the motion, the block is in uniform uniaxial stress, so (F / W) / (travel / H) is
  E' less the two contacts' closure 2 sigma / k_n (as in test_ucs.py).
- Energy: the servo platen's work is booked as dt/2 F_n . (V_{n-1/2} + V_{n+1/2}) like a
  velocity-controlled one's, the leapfrog-consistent rule whatever sets V_{n+1/2}, so the
  elastic balance closes to round-off and the fragmenting one to the insertion and contact
  bookkeeping (the issue's 2%).
"""

import math

import numpy as np
import pytest

from fragdem.kernels.enumerations import PL_FY, PL_VY
from fragdem.solver import Solver
from tests.conftest import load_model
from tests.verification.test_ucs import BRITTLE_SPECIMEN

E, NU = 30e9, 0.25
WIDTH, HEIGHT = 0.05, 0.1
STIFFNESS = 3e14
TARGET, RAMP = 5e5, 1e-3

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
servo = {{ force = "{TARGET:g} N/m", history = {{ table = [[0, 0], ["{RAMP:g} s", 1]] }}, direction = [0, -1], max_speed = "MAX_SPEED", gain_factor = 1 }}
[damping]
mass_proportional = "2000 1/s"
[solver]
end_time = "END"
[output]
frames = 2
history_points = 50
"""
"""The upper platen's target rises to 0.5 MN/m (10 MPa) over 1 ms and holds to 2.5 ms; the lower
platen is fixed. The ramp needs R / K_eff = 0.03 m/s; the cap is above it."""


def _series_stiffness() -> float:
    """K_eff [N/m per m]: the specimen E' W / H in series with the two contacts k_n W."""
    return 1.0 / (HEIGHT * (1.0 - NU ** 2) / (E * WIDTH) + 2.0 / (STIFFNESS * WIDTH))


def _snapshots_at(model, times):
    solver = Solver(model)
    snaps = []
    for time in times:
        solver.advance(min(model.n_steps, round(time / model.dt)) - solver.state.step)
        snaps.append(solver.snapshot_at(solver.state.step))
    return snaps


@pytest.mark.slow
def test_servo_platen_follows_its_target_with_the_lag_of_the_closed_form_and_gives_the_modulus(tmp_path):
    """End of the ramp: F - T = -R / (g K_eff) within 1% (measured 0.9987 of it); the decay after
    it, tau from the errors 0.125 ms apart, within 3% of 1 / (g K_eff) (measured 0.9968); at the
    end (12 tau of holding) |F - T| / T below 3e-5 (measured 2.7e-6: the damped ringing);
    (F / W) / (travel / H) within 1% of E' (the issue's bound; measured 0.9979) and within 3e-5
    with the closure taken off (measured 2.2e-6); the energy balance within 1e-8 at every
    snapshot (measured 1.5e-12: round-off), all of the external work the platens'. What sets
    the lag's and the decay's residuals: the specimen's wave ringing against a lag of 4 wave
    periods, which the mass damping takes out."""
    _, model = load_model(ELASTIC.replace("MAX_SPEED", "0.1 m/s").replace("END", "2.5 ms"), tmp_path)
    upper = model.platens[1]
    assert upper.servo and upper.gain == pytest.approx(1.0 / (STIFFNESS * WIDTH * model.dt), rel=1e-12)
    tau = 1.0 / (upper.gain * _series_stiffness())
    times = [0.25e-3, 0.5e-3, 0.75e-3, RAMP, RAMP + 0.125e-3, RAMP + 0.25e-3, 2.5e-3]
    snaps = _snapshots_at(model, times)
    error = [-float(s.platen_force[1, 1]) - upper.target(s.time) for s in snaps]
    lag = -(TARGET / RAMP) * tau
    decay = 0.125e-3 / math.log(error[4] / error[5])
    last = snaps[-1]
    force = -float(last.platen_force[1, 1])
    travel = upper.travel(last.platen_displacement[1])
    stress = force / WIDTH
    modulus = E / (1.0 - NU ** 2)
    apparent = stress / (travel / HEIGHT)
    corrected = stress / ((travel - 2.0 * stress / STIFFNESS) / HEIGHT)
    worst = max(s.relative_energy_error for s in snaps)
    print(f"tau {tau * 1e3:.4g} ms; lag at the end of the ramp {error[3]:.5g} N/m = {error[3] / lag:.5f} of "
          f"-R tau; decay time {decay / tau:.5f} tau; final error {abs(error[-1]) / TARGET:.3g} of the target; "
          f"modulus {apparent / modulus:.6f}, without the closure {corrected / modulus:.7f}; energy error {worst:.3g}")
    assert error[3] / lag == pytest.approx(1.0, abs=0.01)
    assert decay / tau == pytest.approx(1.0, abs=0.03)
    assert abs(error[-1]) / TARGET < 3e-5
    assert abs(apparent / modulus - 1.0) < 0.01
    assert abs(corrected / modulus - 1.0) < 3e-5
    assert worst < 1e-8
    assert last.platen_work == pytest.approx(last.external_work, rel=1e-12) and last.platen_work > 0.0


def test_servo_platen_speed_is_capped_at_max_speed(tmp_path):
    """With max_speed = 0.01 m/s, a third of what the ramp needs, the servo saturates: after the
    first steps the platen moves at exactly the cap (the clip of fragdem.contact.platens), its
    travel at most max_speed x t, and the force falls behind the target by more than the
    uncapped lag."""
    _, model = load_model(ELASTIC.replace("MAX_SPEED", "0.01 m/s").replace("END", "0.4 ms"), tmp_path)
    solver = Solver(model)
    speeds = []
    while solver.state.step < model.n_steps:
        solver.advance(100)
        speeds.append(-float(solver.state.platen_state[1, PL_VY]))
    snap = solver.snapshot_at(solver.state.step)
    upper = model.platens[1]
    assert max(speeds) == 0.01 and speeds[-1] == 0.01
    assert upper.travel(snap.platen_displacement[1]) <= 0.01 * snap.time * (1 + 1e-12)
    lag = (TARGET / RAMP) / (upper.gain * _series_stiffness())
    assert upper.target(snap.time) + float(snap.platen_force[1, 1]) > 2.0 * lag
    assert float(solver.state.platen_state[1, PL_FY]) < 0.0


BRITTLE = BRITTLE_SPECIMEN + """\
[interface]
normal_stiffness = "1e12 Pa/m"
shear_stiffness = "1e12 Pa/m"
friction = 0.577
[[platen]]
name = "lower"
box = ["-10 mm", "60 mm", "-10 mm", "0 mm"]
friction = 0.0
[[platen]]
name = "upper"
box = ["-10 mm", "60 mm", "100 mm", "110 mm"]
servo = { force_rate = "2 GN/m/s", direction = [0, -1], max_speed = "0.5 m/s" }
friction = 0.0
[damping]
stiffness_proportional = "2e-7 s"
[solver]
end_time = "2 ms"
[output]
frames = 2
history_points = 50
"""
"""The brittle specimen of test_ucs.py, uniform strengths, between frictionless platens, the upper
one's target force growing at 2 GN/m/s (40 GPa/s: sigma_c(A) = 60 MPa, 3 MN/m, at 1.5 ms)."""


@pytest.mark.slow
def test_brittle_specimen_under_a_force_ramp_fails_at_the_size_law_strength(tmp_path):
    """Peak -F / W against sigma_c(A of the specimen) (uniform uniaxial stress, eq 7 with s_max =
    0): within 0.004 of 1 (measured 1.0004: the servo's lag R tau, 7.4 kN/m, is 0.25% of the
    peak, under the dynamic overshoot of the loading); past the peak the specimen breaks (471
    fragments), the servo drives the platen at its cap into the failing specimen, and the
    energy balance stays within 2% at every snapshot (the issue's bound; measured 0.97%, the
    insertion and contact bookkeeping of the fragments)."""
    _, model = load_model(BRITTLE, tmp_path)
    strength = float(model.compressive_strength(np.array([WIDTH * HEIGHT]))[0])
    solver = Solver(model)
    peak, snaps = 0.0, []
    while solver.state.step < model.n_steps:
        solver.advance(1)
        peak = max(peak, -float(solver.state.platen_state[1, PL_FY]) / WIDTH)
        if solver.state.step % 500 == 0:
            snaps.append(solver.snapshot_at(solver.state.step))
    snaps.append(solver.snapshot_at(model.n_steps))
    worst = max(s.relative_energy_error for s in snaps)
    last = snaps[-1]
    upper = model.platens[1]
    stiffness = 1.0 / (HEIGHT * (1.0 - NU ** 2) / (20e9 * WIDTH) + 2.0 / (1e12 * WIDTH))
    print(f"lag R tau {upper.target_rate / (upper.gain * stiffness):.4g} N/m; peak {peak / 1e6:.5g} MPa = {peak / strength:.5f} sigma_c(A); {last.n_fragments} fragments; "
          f"energy error up to {worst:.3g}; final platen speed {-float(solver.state.platen_state[1, PL_VY]):.3g} m/s")
    assert peak / strength == pytest.approx(1.0, abs=0.004)
    assert last.n_fragments > 2 and sum(last.crack_counts) > 0
    assert worst < 0.02
    assert math.isfinite(last.energy_error)
