"""Verification of the follower pressure (``normal = { pressure = ..., follower = true }``):
a traction -p n on the current normal and the current length of each edge.

References:
- Statics of a closed curve: the forces p (b - a) turned clockwise / 2 on the ends of each
  edge a -> b sum, over a closed boundary, to p times the sum of the edge vectors turned,
  zero; and a rigid rotation R of the body turns every nodal force by R.
- Patch test in a turned configuration, exact for the corotational elements (fragdem.kernels.
  elements: Biot stress S = C : (U - I), first Piola stress R S): a block stretched by
  U = diag(1 + e1, 1 + e2) along its sides and turned rigidly by R, under follower pressures p1
  on its sides x = const and p2 on the others, is in equilibrium when the force on each side,
  p times its current length along the turned normal, is R S n0 times its reference length:
  S11 = -p1 (1 + e2), S22 = -p2 (1 + e1), S12 = 0, which with S = lam tr(e) I + 2 mu e is the
  linear system [[lam + 2 mu, lam + p1], [lam + p2, lam + 2 mu]] (e1, e2) = -(p1, p2). Started
  there at rest, the model must stay, its stored stress R S R^T to round-off. Dead pressures
  keep their reference directions and lengths, so the same state is out of balance and moves;
  so is a state built from the small-strain strains (the current length enters at O(e)).
- Energy balance: a follower load is not conservative in general, so its work is its power
  integrated by the leapfrog rule, dt/2 F_n . (v_{n-1/2} + v_{n+1/2}), the form of every other
  term; the balance then closes to the nonlinearity of the elements and of the load.
"""

import math

import numpy as np

from fragdem.kernels.conditions import apply_loads
from fragdem.solver import Solver
from tests.conftest import load_model
from tests.verification.test_boundary_conditions import BLOCK, E, NU, RHO

DISC = """\
[geometry]
kind = "disc"
diameter = "1 m"
[mesh]
kind = "unstructured"
size = "0.1 m"
[material]
density = "2000 kg/m^3"
youngs_modulus = "1 GPa"
poissons_ratio = 0.25
[boundary]
base = "free"
[[boundary.condition]]
group = "boundary"
normal = { pressure = "1 MPa", follower = FOLLOWER }
[solver]
end_time = "2 ms"
"""

ANGLE = math.radians(40.0)
ROTATION = np.array([[math.cos(ANGLE), -math.sin(ANGLE)], [math.sin(ANGLE), math.cos(ANGLE)]])


def _load_forces(tmp_path, follower: bool, x_of):
    """The nodal forces of the disc's pressure at positions ``x_of(reference)``, from the step's
    own kernel, and the reference positions."""
    _, model = load_model(DISC.replace("FOLLOWER", "true" if follower else "false"), tmp_path,
                          name=f"disc-{follower}.toml")
    solver = Solver(model)
    c = solver.conditions
    c.factor_now[:] = 1.0
    n = solver.state.n_nodes
    x = x_of(solver.state.reference_x[:n].copy())
    force = np.zeros((n, 2))
    apply_loads(c, x, np.zeros((n, 2)), force)
    return force, solver.state.reference_x[:n]


def test_follower_pressure_turns_with_a_rigidly_turned_boundary(tmp_path):
    """On the polygonal disc (1 m, 32 edges) turned by 40 deg about its centre: the follower
    forces sum to zero (below 1e-12 of p D; round-off) and are the reference forces turned by R
    (to 1e-12 of the largest); at the reference position they equal the dead pressure's forces
    (to 1e-12); the dead forces do not turn (a test of the option, not of the kernel)."""
    centre = np.array([0.5, 0.5])

    def turned(x):
        return centre + (x - centre) @ ROTATION.T

    follower, _ = _load_forces(tmp_path, True, turned)
    follower_reference, _ = _load_forces(tmp_path, True, lambda x: x)
    dead, _ = _load_forces(tmp_path, False, turned)
    scale = np.abs(follower_reference).max()
    assert scale > 0
    total = np.abs(follower.sum(axis=0)).max() / 1e6
    print(f"follower: total force {total:.1e} p D, turned error "
          f"{np.abs(follower - follower_reference @ ROTATION.T).max() / scale:.1e}")
    assert total < 1e-12
    np.testing.assert_allclose(follower, follower_reference @ ROTATION.T, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(dead, follower_reference, rtol=0, atol=1e-12 * scale)
    assert np.abs(dead - follower).max() > 0.5 * scale


TURNED_BLOCK = BLOCK + "".join(
    f'[[boundary.condition]]\ngroup = "{side}"\nnormal = {{ pressure = "{p}", follower = FOLLOWER }}\n'
    for side, p in (("left", "1 MPa"), ("right", "1 MPa"), ("top", "2 MPa"), ("base", "2 MPa")))


def _turned_block(tmp_path, follower: bool):
    """The block (free, pressed by p1 = 1 MPa on its sides and p2 = 2 MPa on its top and base)
    started at rest at its exact stretched state (module docstring) turned by 40 deg about its
    centre; after 300 steps: (stress deviation from R S R^T relative to p2, largest speed over
    p2 / (rho c_p))."""
    _, model = load_model(TURNED_BLOCK.replace("FOLLOWER", "true" if follower else "false"), tmp_path,
                          name=f"block-{follower}.toml")
    solver = Solver(model)
    s = solver.state
    n = s.n_nodes
    p1, p2 = 1e6, 2e6
    lam, mu = model.lam, model.mu
    e1, e2 = np.linalg.solve([[lam + 2 * mu, lam + p1], [lam + p2, lam + 2 * mu]], [-p1, -p2])
    centre = np.array([0.3, 0.5])
    d = s.reference_x[:n] - centre
    s.x[:n] = centre + (d * [1 + e1, 1 + e2]) @ ROTATION.T
    solver.advance(300)
    stress = ROTATION @ np.diag([-p1 * (1 + e2), -p2 * (1 + e1)]) @ ROTATION.T
    deviation = np.abs(s.stress[:, [0, 1, 3]] - [stress[0, 0], stress[1, 1], stress[0, 1]]).max() / p2
    c_p = math.sqrt(E * (1 - NU) / (RHO * (1 + NU) * (1 - 2 * NU)))
    return deviation, np.abs(s.v[:n]).max() / (p2 / (RHO * c_p))


def test_follower_pressures_hold_a_turned_block_in_equilibrium(tmp_path):
    """Follower pressures hold the turned block: stress R S R^T in every element to 1e-9 of
    p2, at rest to 1e-9 (measured 1.4e-11 and 1.4e-11: round-off, as in the axis-aligned patch
    tests; a state built from the small-strain strains instead stays off by 1e-3, the current
    length's O(e)). The same pressures as dead loads do not hold it (measured deviation 2.1 and
    speed 41: the reference directions are 40 deg off), bound 1e-2."""
    follower = _turned_block(tmp_path, True)
    dead = _turned_block(tmp_path, False)
    print(f"turned block: follower deviation {follower[0]:.1e}, speed {follower[1]:.1e}; dead deviation "
          f"{dead[0]:.2f}, speed {dead[1]:.2f}")
    assert follower[0] < 1e-9 and follower[1] < 1e-9
    assert dead[0] > 1e-2 and dead[1] > 1e-2


HOLE = """\
[geometry]
kind = "plate"
width = "1 m"
height = "1 m"
hole = { radius = "0.15 m", size = "0.03 m", growth = 0.25 }
[mesh]
kind = "unstructured"
size = "0.12 m"
[material]
density = "2500 kg/m^3"
youngs_modulus = "0.2 GPa"
poissons_ratio = 0.25
[damping]
mass_proportional = "100 1/s"
[solver]
end_time = "20 ms"
[output]
frames = 2
history_points = 10
[[boundary.condition]]
group = "hole"
normal = { pressure = "10 MPa", follower = true, history = { table = [[0, 0], ["5 ms", 1], ["12 ms", 0.3]] } }
[[boundary.condition]]
group = "base"
y = "fixed"
[[boundary.condition]]
group = { box = [0, 0, 0, 0] }
x = "fixed"
"""


def test_energy_balance_with_a_follower_pressure_in_a_hole(tmp_path):
    """A soft plate (E = 0.2 GPa) inflated by a follower pressure of 10 MPa in its hole (up over
    5 ms, then down to 0.3 of it), on a roller base, with mass damping: at every one of 20
    samples |error| / external work stays below 3e-6 (measured 3.2e-7, the same as the dead
    pressure's run: the elements' and the load's nonlinearity at strains of 2%; the issue's
    bound is 0.5%). The follower load grows with the current length of the wall, by about
    1 + u/a: the wall's mean hoop stretch exceeds the dead run's by a fraction of it between
    0.5 and 1 (measured 0.79; the rest is the elements' own stiffening and the finite plate),
    where a load on the reference length would leave them equal (the normals of a radial
    expansion do not turn)."""
    worst, stretch = {}, {}
    for follower in (True, False):
        text = HOLE if follower else HOLE.replace("follower = true, ", "")
        _, model = load_model(text, tmp_path, name=f"hole-{follower}.toml")
        solver = Solver(model)
        worst[follower] = 0.0
        for step in np.linspace(0, model.n_steps, 21).astype(int)[1:]:
            snap = solver.snapshot_at(int(step))
            worst[follower] = max(worst[follower], abs(snap.energy_error) / snap.external_work)
        hole = model.mesh.groups["hole"]
        reference = model.reference_nodes[hole]
        centre = reference.mean(axis=0)
        stretch[follower] = (np.hypot(*(solver.state.x[hole] - centre).T).mean()
                             / np.hypot(*(reference - centre).T).mean() - 1)
    share = (stretch[True] / stretch[False] - 1) / stretch[False]
    print(f"follower: worst relative error {worst[True]:.2e} (dead {worst[False]:.2e}); wall stretch follower "
          f"{stretch[True]:.4e}, dead {stretch[False]:.4e}: excess / dead stretch {share:.3f}")
    assert 0.5 < share < 1.0
    assert worst[True] < 3e-6
