"""Fragments of a run with cohesive cracks (fragdem.fracture.separation), against brute force.

Reference: the definition. A fragment is a connected set of elements across the edges that
are intact or cracked but not yet fully softened (the traction-separation law of
fragdem.fracture.cohesive at D >= 1 at both ends, from the edge's table); every contact body
(bounded by every crack) lies within one; the size law gives each body the strength of its
fragment's area; the live cohesive edges are the cracked ones not fully softened, in the order
they cracked; and the retired edges' dissipation is each one's full sigma_c^2 / (2 K) +
sigma_c w int z, summed. The incremental labels, kept as cracks soften, must equal labels made
from scratch by ``fragment_labels`` on the separated edges at every sample, exactly.
"""

import numpy as np
import pytest

from fragdem.fracture.fragments import canonical_labels, fragment_labels
from fragdem.kernels.enumerations import COH_LENGTH, COH_PEAK_A, COH_PEAK_B, COH_STRENGTH, COH_WIDTH, INTACT
from fragdem.solver import Solver
from tests.conftest import load_model

CASE = "cases/indentation-cohesive.toml"
COARSE = ("mesh.size=0.2", "solver.end_time=0.03 s", "fracture.cohesive.tensile_energy=20 J/m^2",
          "fracture.cohesive.shear_energy=60 J/m^2")
"""The cohesive Fig. 3 case coarsened, with a fracture energy low enough that cracks soften
fully within 30 ms (some cracks live, some separated, at every sample after the first cracks)."""


ENERGY_BALANCE_BOUND = 0.025
"""Relative energy error allowed on this coarse run (measured 1.69%, and 1.09% with half the
time step): the leapfrog's error on a softening branch is about the opening per step over the
softening width, and with G_I = 20 J/m^2 a crack softens over 39 um, a few steps of the 0.2 m
mesh's. The shipped case (0.05 m, G_I = 60 J/m^2, a 245 um width) is held to the issue's 1% by
docs/study/mesh-objectivity."""


def fully_softened(table, edges, stiffness):
    """(k,) bool: the edges whose law has softened fully at both ends, or that carry nothing."""
    rows = table[edges]
    strength, width = rows[:, COH_STRENGTH], rows[:, COH_WIDTH]
    with np.errstate(divide="ignore", invalid="ignore"):
        delta_0 = strength / stiffness
        done = [(rows[:, column] > delta_0) & ((width <= 0.0) | ((rows[:, column] - delta_0) / width >= 1.0))
                for column in (COH_PEAK_A, COH_PEAK_B)]
    return ~(strength > 0.0) | (done[0] & done[1])


def check_against_brute_force(solver):
    """Every property of the module docstring at the solver's current state; returns
    (fragments, bodies, separated edges)."""
    model, topo, cohesive, sep = solver.model, solver.topology, solver.cohesive, solver.separation
    cracked = cohesive.edge_list[: cohesive.count]
    assert np.array_equal(np.sort(cracked), np.flatnonzero(topo.edge_state != INTACT))
    softened = fully_softened(cohesive.table, cracked, model.cohesive.stiffness)
    assert np.array_equal(cohesive.live[: cohesive.live_count], cracked[~softened])
    separated_state = np.zeros(topo.n_edges, np.int8)
    separated_state[cracked[softened]] = 1
    labels, count = fragment_labels(topo.element_edges, topo.edge_elements, separated_state)
    assert sep.count == count
    assert np.array_equal(canonical_labels(sep.label, sep.count)[0], labels)
    # every body within one fragment
    bodies = solver.fragment
    pairs = np.unique(np.column_stack([bodies, labels]), axis=0)
    assert np.unique(pairs[:, 0]).size == pairs.shape[0] == solver.n_fragments
    # the size law of the fragment's area, on every element's body
    area = np.bincount(labels, weights=model.area, minlength=count)[labels]
    np.testing.assert_allclose(solver.fracture.tensile_strength[bodies], model.tensile_strength(area), rtol=1e-12)
    np.testing.assert_allclose(solver.fracture.compressive_strength[bodies], model.compressive_strength(area),
                               rtol=1e-12)
    # what the retired edges dissipated
    rows = cohesive.table[cracked[softened]]
    strength, width = rows[:, COH_STRENGTH], rows[:, COH_WIDTH]
    full = 0.5 * strength ** 2 / model.cohesive.stiffness + strength * width * model.cohesive.area
    assert cohesive.retired == pytest.approx(float(np.sum(rows[:, COH_LENGTH] * full)), rel=1e-12, abs=1e-12)
    return count, solver.n_fragments, int(np.count_nonzero(softened))


@pytest.mark.slow
def test_fragments_are_bounded_by_fully_softened_cracks(tmp_path):
    """The coarse cohesive Fig. 3 case sampled every 50 steps: the solver's fragments, bodies,
    strengths, live list and retired dissipation equal the brute force of the module docstring;
    along the way cracks have both softened fully (fragments split off) and stayed bound
    (more bodies than fragments), and the snapshot reports the fragments, not the bodies. The
    run's energy balance, fracture energy and cohesive springs among its terms, holds within
    ENERGY_BALANCE_BOUND at every sample."""
    with open(CASE, encoding="utf-8") as case:
        _, model = load_model(case.read(), tmp_path, COARSE)
    solver = Solver(model)
    samples, worst = [], 0.0
    while solver.state.step + 50 <= model.n_steps:
        snap = solver.snapshot_at(solver.state.step + 50)
        fragments, bodies, separated = check_against_brute_force(solver)
        assert snap.n_fragments == fragments and snap.fragment_area.sum() == pytest.approx(model.area.sum())
        samples.append((fragments, bodies, separated))
        worst = max(worst, snap.relative_energy_error)
    fragments, bodies, separated = np.array(samples).T
    print(f"last sample: {fragments[-1]} fragments, {bodies[-1]} bodies, {separated[-1]} of "
          f"{solver.cohesive.count} cracked edges fully softened; largest energy error {worst:.2e}")
    assert fragments[-1] > 1 and separated[-1] > 0
    assert np.any(bodies > fragments)
    assert worst < ENERGY_BALANCE_BOUND
