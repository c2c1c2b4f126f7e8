"""Dynamic verification: P-wave arrival and energy conservation.

References: the plane-strain P-wave speed c_p = sqrt(E (1-nu) / (rho (1+nu) (1-2nu))) for a
laterally constrained strip (uniaxial strain), and conservation of energy for undamped
elastodynamics (work of the indenter = kinetic + strain + contact energy).
"""

import dataclasses

import numpy as np
import pytest

from fragdem.kernels.enumerations import DRIVEN
from fragdem.model import Indenter
from fragdem.solver import Solver
from fragdem.timestep import p_wave_speed
from tests.conftest import SMALL_DECK, load_model

COLUMN = SMALL_DECK.replace('length = "12 m"', 'length = "0.5 m"').replace(
    'thickness = "2 m"', 'thickness = "10 m"').replace('width = "2.4 m"', 'width = "0.2 m"')


@pytest.mark.slow
def test_p_wave_front_arrives_at_d_over_cp(tmp_path):
    """Top of a 10 m column (rollers on the sides, bonded base) is driven down at constant
    speed; the front (half the driven speed) reaches depth d at d / c_p within 3%."""
    _, model = load_model(COLUMN, tmp_path, ["mesh.size=0.05", "solver.end_time=0.006",
                                             "indenter.contact='bonded'"])
    top = model.mesh.groups["top"]
    dof_kind = model.dof_kind.copy()
    dof_kind[top, 1] = DRIVEN
    speed = 0.1
    model = dataclasses.replace(model, dof_kind=dof_kind, indenter=Indenter(
        centre_x=0.25, width=0.5, height=0.1, bottom_y=10.0, speed=speed, bonded=True,
        stop_travel=np.inf))
    c_p = p_wave_speed(model.youngs_modulus, model.poissons_ratio, model.density)
    depths = np.array([2.0, 4.0, 6.0, 8.0])
    y = model.reference_nodes[:, 1]
    rows = [np.flatnonzero(np.abs(y - (10.0 - d)) < 1e-9) for d in depths]
    solver = Solver(model)
    arrival = np.full(depths.size, np.nan)
    previous = np.zeros(depths.size)
    previous_time = 0.0
    for step in range(model.n_steps):
        snap = solver.snapshot_at(step)
        down = np.array([-snap.velocity[r, 1].mean() for r in rows]) / speed
        for k in np.flatnonzero(np.isnan(arrival) & (down >= 0.5)):
            # linear interpolation of the half-amplitude crossing
            arrival[k] = previous_time + (0.5 - previous[k]) / (down[k] - previous[k]) * (snap.time - previous_time)
        previous, previous_time = down, snap.time
    assert not np.isnan(arrival).any()
    expected = depths / c_p
    print("arrival / (d/c_p):", arrival / expected)
    assert np.abs(arrival / expected - 1).max() < 0.03
    slope = np.polyfit(arrival, depths, 1)[0]
    assert slope == pytest.approx(c_p, rel=0.03)


@pytest.mark.parametrize(("contact", "bound"), [("frictional", 2.5e-6), ("bonded", 5e-7)])
def test_undamped_energy_balance(tmp_path, contact, bound):
    """Undamped elastic indentation: |W - (E_k + E_s + E_c + D_f)| / W below ``bound`` at
    every one of 30 samples over 30 ms.

    Reference: central differences conserve the leapfrog energy v_{n-1/2} . M v_{n+1/2} / 2 +
    E_s exactly for linear forces, so what is left comes from the nonlinear parts: the
    corotational elements' rotations and, with frictional contact, the penalty springs that
    open and close under the indenter's edges. Measured worst errors: 2.4e-7 frictional,
    4.2e-8 bonded; the bounds are about ten times those."""
    _, model = load_model(SMALL_DECK, tmp_path, ["mesh.size=0.2", "solver.end_time=0.03",
                                                 f"indenter.contact='{contact}'"])
    solver = Solver(model)
    worst = 0.0
    for step in np.linspace(0, model.n_steps, 31).astype(int)[1:]:
        snap = solver.snapshot_at(int(step))
        worst = max(worst, abs(snap.energy_error) / snap.external_work)
    print(f"{contact}: worst relative energy error {worst:.2e}")
    assert snap.external_work > 0 and snap.strain_energy > 0.5 * snap.external_work
    assert worst < bound


def test_damped_run_with_gravity_closes_its_energy_balance(tmp_path):
    """With Rayleigh damping (both terms) and gravity, the work of the indenter and of gravity
    equals the stored energies plus the damping and friction dissipation within 0.5%."""
    _, model = load_model(SMALL_DECK, tmp_path, [
        "mesh.size=0.25", "solver.end_time=0.03", "solver.gravity=9.81",
        "damping.mass_proportional=500.0", "damping.stiffness_proportional=2e-6"])
    solver = Solver(model)
    for step in np.linspace(0, model.n_steps, 11).astype(int)[1:]:
        snap = solver.snapshot_at(int(step))
        assert snap.relative_energy_error < 0.005
    assert snap.damping_energy > 0.01 * snap.external_work
