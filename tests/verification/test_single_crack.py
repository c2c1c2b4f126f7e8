"""A single cohesive crack along a prescribed line (issue: fracture energy, "a single crack"):
mode I and mode II, on a structured and an unstructured mesh, at two mesh sizes, with the
linear and the munjiza law (the plate, its loading and the references: single_crack.py).

References: a fully softened cohesive crack has dissipated G per unit length, so the ledger's
fracture_energy is L G, G = G_I for a crack opened in tension and G_II for one that slides
under compression (the mode mix G_I cos^2 psi + G_II sin^2 psi, psi = atan2(|T_t| / beta,
<T_n>) of the failure traction); and the traction of each end of the crack follows the law's
curve at its opening: slope K up to sigma_c at delta_0 = sigma_c / K, then sigma_c z(D),
D = (s_max - delta_0) / w, and back to the origin below s_max, z linear (Camacho & Ortiz) or
the Evans-Marathe curve of Munjiza's Y2D, w such that the curve's area is G.

The sixteen runs take about 30 s together (under 10 s each); each is shared by the two tests
of its case.
"""

import numpy as np
import pytest

from fragdem.kernels.enumerations import COH_LENGTH, INTACT
from tests.verification.single_crack import BETA, G_I, G_II, STIFFNESS, WIDTH, line_strengths, run_line_crack

CASES = [(mode, mesh, size, law) for mode in ("I", "II") for mesh in ("structured", "unstructured")
         for size in (0.1, 0.05) for law in ("linear", "munjiza")]
ISSUE_BOUND = 0.01
"""The issue's bound on fracture_energy against L G."""
ENERGY_BOUND = 1e-3
"""fracture_energy against L G (measured: 6.8e-5 to 9.6e-5 in mode I, 2e-16 in mode II). What
sets it in mode I is the mode mix: the failure traction is not purely normal (its shear part
is up to 0.67% of the normal one, from the mesh and the plate's Poisson contraction against
the pin), so G = G_I + (G_II - G_I) sin^2 psi is above G_I by up to 4.5e-5 (G_II - G_I), 1.8e-4
of G_I, on one edge. Under compression psi = pi / 2 exactly and G = G_II."""
BOOKKEEPING_BOUND = 1e-12
"""fracture_energy against the sum of L_j G(psi_j) over the edges, psi_j of each edge's failure
traction (measured 2.2e-16: the law's dissipation is exact once an end is past its width)."""
CURVE_BOUND = 5e-14
"""|traction - law| / sigma_c at every sampled end (measured 3.1e-15 with the munjiza curve,
5.8e-16 linear): round-off, the kernel and the reference evaluating the same closed forms."""
PEAK_REACHED = 0.95
"""The largest sampled effective traction of a run over sigma_c (measured 0.977 to 1.000:
the samples are 8 to 22 steps apart, so they pass close to the peak, not on it)."""

_RUNS = {}


@pytest.fixture
def line_crack(tmp_path_factory):
    """The run of a case, made once for both tests."""
    def run(case):
        if case not in _RUNS:
            _RUNS[case] = run_line_crack(tmp_path_factory.mktemp("line"), *case)
        return _RUNS[case]
    return run


def _only_the_line_cracked(result):
    solver = result.solver
    cracked = np.flatnonzero(solver.topology.edge_state != INTACT)
    assert np.array_equal(np.sort(cracked), np.sort(result.line_edges)), "the cracks are not the line's edges"
    assert result.snapshot is not None, (f"{solver.cohesive.count} of {result.line_edges.size} line edges "
                                         f"cracked; not all ends fully softened by the end time")


@pytest.mark.parametrize("case", CASES, ids=["-".join(map(str, case)) for case in CASES])
def test_fully_softened_crack_dissipates_L_G(line_crack, case):
    """Once every end of the line has opened past delta_0 + w, fracture_energy = L G within
    ENERGY_BOUND (and the issue's 1%), G = G_I in mode I (every failure traction tensile),
    G_II in mode II (every failure traction compressive, so psi = pi / 2); it equals the sum
    of L_j G(psi_j) of the edges within BOOKKEEPING_BOUND; nothing is left stored in the
    springs; and no edge's law lost its softening branch (sigma_c^2 / (2 K) < G: otherwise
    the elastic part alone dissipates more than G)."""
    mode = case[0]
    result = line_crack(case)
    _only_the_line_cracked(result)
    solver, snap = result.solver, result.snapshot
    table = solver.cohesive.table
    length = float(np.sum(table[result.line_edges, COH_LENGTH]))
    assert length == pytest.approx(WIDTH, rel=1e-12)
    tractions = np.array([solver.failure_traction[j] for j in result.line_edges])
    if mode == "I":
        assert np.all(tractions[:, 0] > 0.0)
    else:
        assert np.all(tractions[:, 0] < 0.0)
    energy = G_I if mode == "I" else G_II
    mixed = sum(table[j, COH_LENGTH] * result.laws[j].energy for j in result.line_edges)
    error = snap.fracture_energy / (length * energy) - 1.0
    print(f"{case}: fracture energy {snap.fracture_energy:.9g} J/m, L G = {length * energy:.6g} J/m, "
          f"error {error:.2e}; against the mode mix {snap.fracture_energy / mixed - 1.0:.1e}; "
          f"largest |T_t| / T_n at failure {np.max(np.abs(tractions[:, 1] / tractions[:, 0])):.2e}; "
          f"fully softened at t = {snap.time * 1e3:.3g} ms")
    assert all(law.width > 0.0 for law in result.laws.values())
    assert abs(error) < min(ENERGY_BOUND, ISSUE_BOUND)
    assert snap.fracture_energy == pytest.approx(mixed, rel=BOOKKEEPING_BOUND)
    assert snap.cohesive_energy == pytest.approx(0.0, abs=BOOKKEEPING_BOUND * mixed)


@pytest.mark.parametrize("case", CASES, ids=["-".join(map(str, case)) for case in CASES])
def test_traction_opening_follows_the_law(line_crack, case):
    """At every sample of every end, the cohesive traction (effective, and its normal and
    tangential parts) equals the law's at that opening: K s up to sigma_c, then the envelope
    sigma_c z(D) scaled back to the origin below s_max, within CURVE_BOUND of sigma_c; the
    law's sigma_c is the failure traction computed from the elements' stress (1e-12; measured
    2.2e-16); s_max never decreases; and the samples cover the curve: the elastic branch up to
    PEAK_REACHED sigma_c, the softening branch (0 < D < 1) at every end, and full softening."""
    result = line_crack(case)
    _only_the_line_cracked(result)
    solver = result.solver
    for j, strength in zip(solver.cohesive.edge_list[: solver.cohesive.count], line_strengths(solver)):
        assert strength == pytest.approx(result.laws[j].strength, rel=1e-12)
    samples = result.samples
    worst, highest = 0.0, 0.0
    for end_id in {(int(row[1]), int(row[2])) for row in samples}:
        rows = samples[(samples[:, 1] == end_id[0]) & (samples[:, 2] == end_id[1])]
        law = result.laws[end_id[0]]
        assert np.all(np.diff(rows[:, 4]) >= 0.0), f"edge {end_id}: s_max decreased"
        softening = 0
        for _, _, _, s, state_peak, effective, t_n, t_t, s_n, s_t in rows:
            peak = max(state_peak, s)       # s_max includes the opening the traction is taken at
            expected = law.traction(s, peak)
            kappa = expected / s if s > 0.0 else STIFFNESS
            misfit = max(abs(effective - expected), abs(t_n - kappa * max(s_n, 0.0)),
                         abs(t_t - kappa * BETA ** 2 * s_t))
            worst = max(worst, misfit / law.strength)
            highest = max(highest, effective / law.strength)
            softening += law.delta_0 < peak < law.full_opening
        assert softening > 0, f"edge {end_id}: no sample on the softening branch"
        assert rows[-1, 4] >= law.full_opening
    print(f"{case}: {samples.shape[0]} samples, worst |traction - law| / sigma_c {worst:.2e}, highest sampled "
          f"traction / sigma_c {highest:.4f}")
    assert worst < CURVE_BOUND
    assert highest > PEAK_REACHED
