"""Contact between bodies at system level (verification against closed forms).

References: a penalty interface closes by sigma_n / k_n under a normal stress sigma_n
(eq 12); a rigid-like block on a plane inclined by alpha with Coulomb friction mu slides with
acceleration g (sin alpha - mu cos alpha) when tan alpha > mu and sticks otherwise (eq 13).
Two bodies are meshed separately (a base slab bonded to the ground, a block resting on it
with coincident but distinct nodes on the interface) and loaded by gravity; the slope is
modelled by tilting gravity.
"""

import meshio
import numpy as np
import pytest

from fragdem.mesh import layer_mesh
from fragdem.solver import Solver
from tests.conftest import load_model

DECK = """\
[mesh]
kind = "file"
file = "two_bodies.vtu"
[material]
density = "2000 kg/m^3"
youngs_modulus = "3500 MPa"
poissons_ratio = 0.35
[interface]
normal_stiffness = "1e10 Pa/m"
shear_stiffness = "1e10 Pa/m"
friction = {mu}
adhesion = "0 Pa"
[boundary]
base = "bonded"
sides = "free"
[solver]
end_time = "{end_time} s"
gravity = "9.81 m/s^2"
gravity_tilt = "{tilt} deg"
[damping]
mass_proportional = "{alpha} 1/s"
stiffness_proportional = "{beta} s"
[output]
frames = 2
"""

SLAB = (4.0, 0.5)     # length, thickness [m]
BLOCK = (1.0, 0.5)    # width, height [m], centred on the slab


def two_body_model(tmp_path, tilt=0.0, end_time=0.05, alpha=0.0, beta=2e-6, size=0.125, mu=0.577,
                   block_width=BLOCK[0]):
    slab = layer_mesh(SLAB[0], SLAB[1], size, "crossed")
    block = layer_mesh(block_width, BLOCK[1], size, "crossed")
    offset = np.array([0.5 * (SLAB[0] - block_width), SLAB[1]])
    nodes = np.vstack([slab.nodes, block.nodes + offset])
    triangles = np.vstack([slab.triangles, block.triangles + slab.nodes.shape[0]])
    meshio.write(tmp_path / "two_bodies.vtu",
                 meshio.Mesh(np.column_stack([nodes, np.zeros(len(nodes))]), [("triangle", triangles)]))
    _, model = load_model(DECK.format(end_time=end_time, tilt=tilt, alpha=alpha, beta=beta, mu=mu), tmp_path)
    block_nodes = np.arange(slab.nodes.shape[0], nodes.shape[0])
    interface_top = block_nodes[np.abs(model.reference_nodes[block_nodes, 1] - SLAB[1]) < 1e-12]
    interface_bottom = np.flatnonzero((np.abs(model.reference_nodes[:, 1] - SLAB[1]) < 1e-12)
                                      & (np.arange(nodes.shape[0]) < slab.nodes.shape[0])
                                      & (np.abs(model.reference_nodes[:, 0] - SLAB[0] / 2) <= block_width / 2 + 1e-9))
    return model, block_nodes, interface_top, interface_bottom


@pytest.mark.slow
def test_interface_closure_is_sigma_over_kn(tmp_path):
    """A layer resting on a slab of the same width under its weight (frictionless, so only
    the normal law acts): away from the free ends, where the stress is uniform,
    sigma_n = rho g h and the interface closes by sigma_n / k_n within 2%. (Measured: closures
    of 9.73e-7 to 9.82e-7 m in the central half against 9.81e-7 m, 0.78% at worst: the
    closure varies along the interface, so the bound stays at 2%, about 2.5 times that.)"""
    model, block_nodes, top, bottom = two_body_model(tmp_path, end_time=0.06, alpha=300.0,
                                                     block_width=SLAB[0], mu=0.0)
    solver = Solver(model)
    assert solver.n_fragments == 2
    snap = solver.snapshot_at(model.n_steps)
    sigma_n = 2000.0 * 9.81 * BLOCK[1]
    order_top = top[np.argsort(model.reference_nodes[top, 0])]
    order_bottom = bottom[np.argsort(model.reference_nodes[bottom, 0])]
    overlap = snap.x[order_bottom, 1] - snap.x[order_top, 1]
    x = model.reference_nodes[order_top, 0]
    central = np.abs(x - SLAB[0] / 2) <= SLAB[0] / 4
    print(f"closure in the central half {overlap[central].min():.4e} to {overlap[central].max():.4e} m, "
          f"expected {sigma_n / 1e10:.4e} m (end nodes {overlap[0]:.4e} m)")
    assert np.allclose(overlap[central], sigma_n / 1e10, rtol=0.02)
    assert snap.kinetic_energy < 1e-6 * snap.strain_energy


def block_velocity(solver, block_nodes, steps):
    times, velocities = [], []
    for step in steps:
        snap = solver.snapshot_at(int(step))
        m = snap.mass[block_nodes]
        times.append(snap.time)
        velocities.append(np.sum(m * snap.velocity[block_nodes, 0]) / m.sum())
    block_velocity.last_snapshot = snap
    return np.array(times), np.array(velocities)


@pytest.mark.slow
def test_block_slides_on_a_35_degree_incline(tmp_path):
    """Acceleration along the slope g (sin 35 - 0.577 cos 35) within 3%.

    The suddenly applied gravity sets the block rocking on its penalty springs, which makes
    the friction force oscillate; light stiffness damping (beta = 1e-5 s, no resistance to
    rigid sliding) calms the element modes, and the velocity is fitted after the first
    tenth of the run, from 30 samples so that the rocking averages out. (A fit to 15 samples
    from the first quarter moved by a few percent with the window; measured -1.8% with this
    window, which the 3% leaves room for.) The energy balance closes within 5e-4 (measured
    5.3e-5)."""
    model, block_nodes, _, _ = two_body_model(tmp_path, tilt=35.0, end_time=0.08, beta=1e-5)
    solver = Solver(model)
    steps = np.linspace(0.1 * model.n_steps, model.n_steps, 30).astype(int)
    times, velocities = block_velocity(solver, block_nodes, steps)
    acceleration = np.polyfit(times, velocities, 1)[0]
    alpha = np.radians(35.0)
    expected = 9.81 * (np.sin(alpha) - 0.577 * np.cos(alpha))
    snap = block_velocity.last_snapshot
    print(f"acceleration {acceleration:.4f} m/s^2, expected {expected:.4f}; energy error "
          f"{snap.relative_energy_error:.2e} with {snap.friction_energy:.2f} J dissipated by friction "
          f"of {snap.external_work:.2f} J done by gravity")
    assert acceleration == pytest.approx(expected, rel=0.03)
    # the frictional dissipation is the work of the capped shear springs: the balance closes
    # (it did not while the stretch jumped where a node passed from one face to the next).
    # Measured 5.3e-5 (what the leapfrog energy leaves for the nonlinear penalty and capped
    # shear springs); bounded at ten times that
    assert snap.friction_energy > 0.5 * snap.external_work
    assert snap.relative_energy_error < 5e-4


@pytest.mark.slow
def test_block_sticks_on_a_25_degree_incline(tmp_path):
    """tan 25 deg < 0.577: the block stays put. The suddenly applied gravity makes it slip a
    little at first (about 0.1% of the frictionless distance while the contact settles);
    after that it must not move: over the second half of the run it travels less than 0.1%
    of the frictionless distance, and its speed is below 1e-4 of the frictionless speed.
    Mass damping (alpha = 300 1/s) calms the rocking that the sudden load starts."""
    model, block_nodes, _, _ = two_body_model(tmp_path, tilt=25.0, end_time=0.06, alpha=300.0)
    solver = Solver(model)

    def travel_and_speed(snap):
        m = snap.mass[block_nodes]
        travel = np.sum(m * (snap.x[block_nodes, 0] - snap.reference_x[block_nodes, 0])) / m.sum()
        return travel, np.sum(m * snap.velocity[block_nodes, 0]) / m.sum()

    half, _ = travel_and_speed(solver.snapshot_at(model.n_steps // 2))
    snap = solver.snapshot_at(model.n_steps)
    travel, speed = travel_and_speed(snap)
    g_slope = 9.81 * np.sin(np.radians(25.0))
    free_travel, free_speed = 0.5 * g_slope * snap.time ** 2, g_slope * snap.time
    print(f"block travel {travel:.3e} m ({travel / free_travel:.2%} of frictionless), second half "
          f"{travel - half:.3e} m, speed {speed:.3e} m/s")
    assert abs(travel) < 0.05 * free_travel
    assert abs(travel - half) < 1e-3 * free_travel
    assert abs(speed) < 1e-4 * free_speed
