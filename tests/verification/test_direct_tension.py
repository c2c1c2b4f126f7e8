"""Verification of direct tension through prescribed velocities on the ends of a block
(cases/direct-tension.toml: [[boundary.condition]] velocity on ``top``, fixed ``base``).

References:
- Peak stress: with ends free to contract laterally (the base held in y only, one corner in x;
  the top pulled in y only) a block of linear triangles is in exactly uniform uniaxial
  tension sigma_yy = F / W, so every element meets the tensile criterion (eq 6,
  s_max >= sigma_T(A)) together when F / W = sigma_T(A) of the intact specimen's area, the
  size-law strength: the peak stress is sigma_T(A) to the loading's dynamic overshoot. Ends
  held laterally (bonded to stiff caps, the case's) restrain the Poisson contraction, which
  concentrates the stress at the corners of the ends: they crack first, below the mean
  stress, and with no fracture energy in the model to arrest it the crack runs across the
  specimen, so the peak falls below sigma_T(A).
- The pulling force (history.csv's velocity_force_y) is the sum of the reactions of the
  prescribed dofs, the same reactions whose work the ledger books as velocity_work by the
  leapfrog rule dt/2 r_n (v_{n-1/2} + v_{n+1/2}): at constant velocity v the work between two
  snapshots is v times the trapezoid sum of the force over the steps, to round-off.
- Energy: the velocities' work balances the energies to the insertion and contact
  bookkeeping of the fragments (the issue's 2%).
"""

import math

import numpy as np
import pytest

from fragdem.snapshot import velocity_force
from fragdem.solver import Solver
from tests.conftest import load_model
from tests.verification.test_ucs import BRITTLE_SPECIMEN

WIDTH, HEIGHT = 0.05, 0.1
SPEED, RAMP = 0.06, 1e-4

DECK = BRITTLE_SPECIMEN + f"""\
[interface]
normal_stiffness = "1e12 Pa/m"
shear_stiffness = "1e12 Pa/m"
friction = 0.577
[[boundary.condition]]
group = "base"
x = "ENDS"
y = "fixed"
[[boundary.condition]]
group = "top"
x = "ENDS"
y = {{ velocity = "{SPEED:g} m/s", history = {{ ramp = "{RAMP:g} s" }} }}
CORNER[damping]
stiffness_proportional = "2e-7 s"
[solver]
end_time = "0.8 ms"
[output]
frames = 2
history_points = 50
"""
"""The specimen of cases/direct-tension.toml with uniform strengths, pulled twice as fast (the
peak after about 0.5 ms, sixteen transits of the P wave)."""

FREE_ENDS = DECK.replace("ENDS", "free").replace(
    "CORNER", '[[boundary.condition]]\ngroup = { box = ["-1 mm", "1 mm", "-1 mm", "1 mm"] }\nx = "fixed"\n')
BONDED_ENDS = DECK.replace("ENDS", "fixed").replace("CORNER", "")


def _pull(model, every=500):
    """(pulling force F_n of every step n [N/m], snapshots every ``every`` steps and at the end)."""
    solver = Solver(model)
    force = np.zeros(model.n_steps + 1)
    snaps = []
    while solver.state.step <= model.n_steps:
        step = solver.state.step
        if step % every == 0 or step == model.n_steps:
            snaps.append(solver.snapshot_at(step))
        else:
            solver.advance(1)
        force[step] = velocity_force(solver.conditions, solver.state.reaction)[1]
    return force, snaps


@pytest.mark.slow
@pytest.mark.parametrize("text, low, high", [(FREE_ENDS, 0.98, 1.02), (BONDED_ENDS, 0.6, 0.95)],
                         ids=["free-ends", "bonded-ends"])
def test_direct_tension_peak_against_the_size_law_tensile_strength(tmp_path, text, low, high):
    """Peak F / W over sigma_T(A of the specimen): free ends within 0.02 of 1 (uniform stress:
    measured 0.9965; what is left is the specimen's ringing from the start of the pull, the
    force at the top and the stress where the first element fails differing by a fraction of
    rho c_p v = 0.43 MPa, 7% of sigma_T, which the 0.1 ms ramp makes small), bonded ends
    0.6..0.95 (measured 0.753: the corners of the restrained ends crack first; the upper bound
    is the claim that the restraint lowers the peak). The specimen breaks (16-17 fragments),
    the energy balance stays within 2% (the issue's bound; measured up to 0.09%), and the
    velocities' work between two snapshots after the ramp is v times the trapezoid sum of the
    force over the steps to 1e-12 (measured 2e-16: round-off)."""
    _, model = load_model(text, tmp_path)
    strength = float(model.tensile_strength(np.array([WIDTH * HEIGHT]))[0])
    assert strength == pytest.approx(6e6, rel=1e-12)
    force, snaps = _pull(model)
    ratio = float(force.max()) / WIDTH / strength
    a, b = snaps[1], snaps[2]
    assert a.time > RAMP
    trapezoid = SPEED * model.dt * (float(np.sum(force[a.step:b.step + 1])) - 0.5 * (force[a.step] + force[b.step]))
    closure = abs((b.velocity_work - a.velocity_work) / trapezoid - 1.0)
    worst = max(s.relative_energy_error for s in snaps)
    last = snaps[-1]
    print(f"peak {force.max() / WIDTH / 1e6:.5g} MPa = {ratio:.5f} sigma_T(A); {last.n_fragments} fragments, "
          f"cracks {last.crack_counts}; energy error up to {worst:.3g}; work against force {closure:.3g}")
    assert low < ratio < high, ratio
    assert closure < 1e-12
    assert last.n_fragments >= 2 and last.crack_counts[0] > 0
    assert worst < 0.02
    assert math.isfinite(last.energy_error)
