"""A single cohesive crack opened across a plate (fragdem.fracture.cohesive in the time loop).

Reference: the cohesive law dissipates G per unit length of a fully softened crack, and the
energy balance holds; the plate of test_fracture_criteria.py (1 m x 2 m, base on rollers, its
top pulled up slowly, light mass damping) on a crossed mesh, with the elements above the line
y = 1 m that have an edge on it a hundred times weaker than the others (strength factors;
only one side's, since an element whose best edge has already cracked would crack its next),
so the only cracks are that line's ten edges.
"""

import dataclasses

import numpy as np
import pytest

from fragdem.kernels.enumerations import COH_PEAK_A, COH_PEAK_B, COH_STRENGTH, COH_WIDTH, INTACT
from fragdem.solver import Solver
from tests.verification.test_fracture_criteria import HEIGHT, WIDTH, driven_plate

LINE_Y = 1.0
COHESIVE = """[fracture.cohesive]
law = "{law}"
tensile_energy = "{energy} J/m^2"
"""
ENERGY_BALANCE_BOUND = 2e-3
"""Relative energy error allowed over the run (measured 1e-4 to 2e-4: the leapfrog's error of
the cohesive springs' work, mostly when the faces first take up their traction)."""


class LineSolver(Solver):
    """A solver whose elements become as strong as the rest once they have cracked: the
    line's elements carry the cohesive traction, up to their strength, after their crack,
    and would otherwise crack their other edges too."""

    def insert_pending(self) -> None:
        super().insert_pending()
        topology = self.topology
        cracked = np.any(topology.edge_state[topology.element_edges] != INTACT, axis=1)
        self.fracture.strength_factor[cracked] = 100.0


def line_plate(tmp_path, law, energy):
    model = driven_plate(tmp_path, speed=-0.005, mesh="crossed", size=0.1, sigma_c=15.0, pin_x=0.5 * WIDTH,
                         extra=COHESIVE.format(law=law, energy=energy))
    corners = model.reference_nodes[model.triangles]
    on_line = (np.sum(np.isclose(corners[:, :, 1], LINE_Y), axis=1) == 2) & (corners[:, :, 1].mean(axis=1) > LINE_Y)
    factor = np.where(on_line, 1.0, 100.0)
    return dataclasses.replace(model, strength_factor=factor), on_line


@pytest.mark.slow
@pytest.mark.parametrize(("law", "energy"), [("linear", 100.0), ("munjiza", 60.0)])
def test_a_crack_across_the_plate_dissipates_G_per_unit_length(tmp_path, law, energy):
    """The line cracks edge by edge in tension and opens until every end has fully softened:
    the dissipated fracture energy is G W (W = 1 m) to 1e-9 (the law's dissipation is exact
    once every end is past its width), no other edge cracks, and the run's energy balance
    (fracture energy and cohesive springs among its terms) holds within ENERGY_BALANCE_BOUND."""
    model, on_line = line_plate(tmp_path, law, energy)
    solver = LineSolver(model)
    topology = solver.topology
    worst = 0.0
    softened = False
    for _ in range(model.n_steps // 200):
        snap = solver.snapshot_at(solver.state.step + 200)
        worst = max(worst, snap.relative_energy_error)
        cohesive = solver.cohesive
        edges = cohesive.edge_list[: cohesive.count]
        if edges.size:
            table = cohesive.table[edges]
            full = table[:, COH_STRENGTH] / model.cohesive.stiffness + table[:, COH_WIDTH]
            if edges.size == 10 and np.all(table[:, [COH_PEAK_A, COH_PEAK_B]] >= full[:, None]):
                softened = True
                break
    assert softened, f"{cohesive.count} cohesive edges, not all fully softened by t = {snap.time:.3g} s"
    cracked = np.flatnonzero(topology.edge_state != INTACT)
    ends = model.reference_nodes[topology.edges[cracked]]
    assert np.allclose(ends[:, :, 1], LINE_Y), "an edge off the line cracked"
    assert np.isclose(np.sum(np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1)), WIDTH)
    print(f"{law}: fracture energy {snap.fracture_energy:.6g} J/m against G W = {energy * WIDTH:g} J/m at "
          f"t = {snap.time:.4g} s; worst relative energy error {worst:.3g}")
    assert snap.fracture_energy == pytest.approx(energy * WIDTH, rel=1e-9)
    assert snap.cohesive_energy == pytest.approx(0.0, abs=1e-9 * energy)
    assert worst < ENERGY_BALANCE_BOUND
