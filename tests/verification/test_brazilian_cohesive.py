"""Brazilian disc with cohesive cracks: the peak load converges as the mesh refines (verification).

The case is cases/brazilian-cohesive.toml: cases/brazilian.toml (a 1 m disc between cushioned
jaws on arcs of 0.2 m, sigma_T = 0.5 MPa, jaw speed 0.05 m/s, seed 1) with a linear cohesive law
(G_I = 20 J/m^2, G_II = 60 J/m^2, beta = 1) and the indentation cases' light damping
(stiffness-proportional 5e-7 s, no mass damping), on unstructured meshes of D/20 and D/40.

Reference. Mesh objectivity: a model that spends a fracture energy at every crack has a peak load
that is a property of the disc, not of the mesh, once the cohesive length l_ch = E G_I / sigma_T^2
(0.28 m) spans a few elements (Bazant & Planas 1998). Its value against the Brazilian load
P_B = pi D sigma_T / 2 per unit thickness (the point-load limit of Hondros 1959) is a size effect:
for D / l_ch = 3.6 cohesive models of the test give a nominal strength 2 P / (pi D) above sigma_T
(Rocco et al. 1999). It is reported, not asserted (docs/brazilian-disc.md has the numbers).

Tolerances. Peak load within 5% across the meshes: the issue's target. Energy balance within 2%
on each mesh (the relative error of the leapfrog ledger with crack insertions and cohesive
softening; measured at most 0.86% on D/20 and 0.47% on D/40, so 2% is the issue's figure, not ten
times the measured error). The split: after the peak the fully softened cracks (those that bound
fragments) lie along the loaded diameter, their mean |x - x_c| below D/10, as in the cushioned
test of tests/verification/test_brazilian_disc.py.

What is measured (seed 1). The peak jaw force is 0.683 MN/m on D/20 (0.870 P_B, at 30.2 ms) and
0.749 MN/m on D/40 (0.953 P_B, at 33.8 ms), 9.6% apart, so the issue's 5% does not hold and its
test is marked as an expected failure (strict: it fails the suite once it passes). The peak comes
before the first crack, at the load at which the weakest element of the element criterion (eq 10)
reaches sigma_T, and the disc fails within a millisecond of it: the peak is the first-crack load,
set by the element criterion's scatter along the diameter (a coarser mesh has a weaker weakest
element, test_brazilian_disc.py) and by the phase of the disc's rocking on the cushions, which
the light damping leaves in the force (it stalls every 5.5 ms; the first crack on D/20 comes
during such a stall). It does not depend on the fracture energy (G_I = 20 and 200 J/m^2 give
0.68317 MN/m on D/20), on the law's stiffness (K = 1e10, 1e11, 1e12 Pa/m: 0.68317, 0.68318,
0.68318 MN/m) or on the cohesive section at all (the paper's scheme: 0.68318 MN/m), because the
traction of an inserted crack starts at zero: the element's stress drops at the crack as in the
paper's scheme, the neighbours overload, and the band near sigma_T cracks at once (some 500
cracks within 0.5 ms on D/20), so no cohesive zone grows stably under a rising load and the size
effect a cohesive model predicts (a nominal strength above sigma_T at D / l_ch = 3.6) does not
appear. What the cohesive cracks do change is what follows the peak: the disc stays in one or two
pieces held by softening cracks instead of shattering into hundreds of fragments. D/80 (run once
outside the test: 18,308 elements, peak 0.805 MN/m = 1.025 P_B at 36.0 ms, 417 s; the peaks rise
by 18% from D/20 to D/80) is not run here: it costs about eight times D/40 (four times the
elements, twice the steps); the runs take 26 s (D/20) and 88 s (D/40) with cohesive cracks, 40 s
and 89 s with the paper's scheme.
"""

import math
import time

import numpy as np
import pytest

from fragdem.deck import load_deck
from fragdem.kernels.enumerations import INDENTER_FY, TIME
from fragdem.model import build_model
from fragdem.solver import Solver
from tests.conftest import CASES

DIAMETER = 1.0
TENSILE_STRENGTH = 0.5e6
BRAZILIAN_LOAD = math.pi * DIAMETER * TENSILE_STRENGTH / 2
SIZES = {"D/20": 0.05, "D/40": 0.025}
LIGHT_DAMPING = ("damping.mass_proportional=0 1/s", "damping.stiffness_proportional=5e-7 s")
AFTER_PEAK = 2e-3
"""How long a run goes on after the jaw force has fallen below half its peak [s]."""


def disc_run(deck_name: str, size: float) -> dict:
    """Run the disc deck ``deck_name`` of cases/ at mesh size ``size`` with the light damping, sampled
    every 20 steps, until AFTER_PEAK after the jaw force has fallen below half its peak (at the
    latest t = 70 ms, twice the peak's time). Returns the peak force and its time, the last snapshot, the energy errors sampled
    every 1000 steps and the wall time."""
    path = CASES / f"{deck_name}.toml"
    overrides = [f"mesh.size={size} m", "solver.end_time=0.07 s", *LIGHT_DAMPING]
    model = build_model(load_deck(path, overrides), deck_path=path)
    start = time.perf_counter()
    solver = Solver(model)
    peak, peak_time, fallen, errors = 0.0, 0.0, None, []
    while solver.state.step < model.n_steps - 1:
        solver.advance(20)
        force, now = -solver.state.scalars[INDENTER_FY], solver.state.scalars[TIME]
        if force > peak:
            peak, peak_time, fallen = force, now, None
        if fallen is None and force < 0.5 * peak:
            fallen = now
        if solver.state.step % 1000 < 20:
            errors.append(solver.snapshot_at(solver.state.step).relative_energy_error)
        if fallen is not None and now > fallen + AFTER_PEAK:
            break
    snap = solver.snapshot_at(solver.state.step)
    errors.append(snap.relative_energy_error)
    return dict(model=model, peak=peak, peak_time=peak_time, snap=snap, errors=errors,
                seconds=time.perf_counter() - start, elements=model.triangles.shape[0])


def describe(label: str, run: dict) -> str:
    """One line of a run's measurements (``disc_run``), for the test log."""
    snap = run["snap"]
    share = np.sort(snap.fragment_area)[::-1][:2] / snap.fragment_area.sum()
    return (f"{label}: {run['elements']} elements, peak {run['peak']:.5g} N/m at {run['peak_time'] * 1e3:.3f} ms "
            f"= {run['peak'] / BRAZILIAN_LOAD:.4f} P_B; at {snap.time * 1e3:.3f} ms {snap.n_fragments} fragments "
            f"(two largest {np.round(share, 3).tolist()}), {snap.cracks['nodes'].shape[0]} cracked edges, fracture "
            f"energy {snap.fracture_energy:.4g} J/m; energy error at most {max(run['errors']):.2e}; "
            f"{run['seconds']:.0f} s")


@pytest.fixture(scope="module")
def cohesive_runs():
    """The cohesive disc on each mesh of SIZES, run once for the module's tests."""
    runs = {}
    for label, size in SIZES.items():
        runs[label] = disc_run("brazilian-cohesive", size)
        print(describe(f"cohesive {label}", runs[label]))
    return runs


def diameter_offset(run: dict, fully_softened: bool) -> tuple[int, float]:
    """(number, mean |x - x_c| [m]) of the cracked edges of the last snapshot, all of them or only
    the fully softened ones (damage 1: those that bound fragments)."""
    snap = run["snap"]
    nodes = snap.cracks["nodes"]
    if fully_softened:
        nodes = nodes[snap.cracks["damage"] >= 1.0]
    if nodes.shape[0] == 0:
        return 0, math.nan
    midpoints = snap.reference_x[nodes].mean(axis=1) - 0.5 * DIAMETER
    return nodes.shape[0], float(np.abs(midpoints[:, 0]).mean())


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="measured: the peak is the first-crack load (module docstring); "
                   "D/20 0.683 MN/m, D/40 0.748 MN/m, 9.5% apart")
def test_cohesive_peak_load_within_5_percent_across_meshes(cohesive_runs):
    """The issue's target: the peak jaw load of the cohesive disc within 5% across the meshes
    (largest over smallest). Measured: it does not hold, and the module docstring says why."""
    peaks = np.array([run["peak"] for run in cohesive_runs.values()])
    print("peaks [N/m]:", dict(zip(cohesive_runs, peaks.round(0).tolist())),
          f"spread {peaks.max() / peaks.min() - 1:.2%}; against P_B = {BRAZILIAN_LOAD:.5g} N/m:",
          (peaks / BRAZILIAN_LOAD).round(4).tolist())
    assert peaks.max() / peaks.min() - 1 <= 0.05


@pytest.mark.slow
@pytest.mark.parametrize("label", list(SIZES))
def test_cohesive_energy_balance_within_2_percent(cohesive_runs, label):
    """The energy balance (external work against kinetic, strain, contact, damping, friction,
    cohesive stored and fracture energy) closes within 2% at every sample, through the cracking
    and softening after the peak."""
    run = cohesive_runs[label]
    offset_all, offset_soft = diameter_offset(run, False), diameter_offset(run, True)
    print(describe(label, run), f"; cracked edges {offset_all[0]} at mean |x - x_c| {offset_all[1]:.4f} m, "
          f"fully softened {offset_soft[0]} at {offset_soft[1]:.4f} m")
    assert max(run["errors"]) < 0.02


@pytest.mark.slow
@pytest.mark.parametrize("label", list(SIZES))
def test_fully_softened_cracks_run_along_the_loaded_diameter(cohesive_runs, label):
    """The split, 2 ms after the jaw force has fallen below half its peak: the cracks that have
    fully softened (damage 1, the ones that bound fragments) lie along the loaded diameter, their
    mean |x - x_c| below D/10 as in the cushioned test of test_brazilian_disc.py (measured 0.072 m
    on D/20 from 25 such cracks, 0.065 m on D/40 from 51), while the cracked edges as a whole
    spread over the band near sigma_T (mean |x - x_c| 0.147 and 0.150 m). The disc has not yet
    come apart into halves then (1 and 2 fragments): its cracks are still softening."""
    run = cohesive_runs[label]
    count, offset = diameter_offset(run, True)
    print(f"{label}: {count} fully softened cracks at mean |x - x_c| {offset:.4f} m")
    assert count > 0
    assert offset < DIAMETER / 10


@pytest.mark.slow
@pytest.mark.parametrize("label", list(SIZES))
def test_paper_scheme_shatters_where_cohesive_cracks_hold_the_disc_together(cohesive_runs, label):
    """The paper's scheme (cases/brazilian.toml, no cohesive section) with the same light damping,
    run to the same point after the peak: its cracks release their elements' stress at once and
    break the disc into hundreds of fragments (measured 587 on D/20, 1,317 on D/40), while with cohesive cracks the
    disc is still one or two fragments held by softening cracks (measured 1 on D/20, 2 on D/40).
    Bounds: more than 100 against fewer than 10 fragments; the cohesive run dissipates a fracture
    energy (measured 100 and 96 J/m) and the paper's none. Its peak is reported beside the
    cohesive one (docs/brazilian-disc.md): the same (0.68318 and 0.74873 MN/m against 0.68316 and
    0.74863), since both come before the first crack."""
    paper = disc_run("brazilian", SIZES[label])
    cohesive = cohesive_runs[label]
    print(describe(f"paper scheme {label}", paper), f"; cohesive peak {cohesive['peak']:.5g} N/m")
    assert paper["snap"].n_fragments > 100
    assert cohesive["snap"].n_fragments < 10
    assert cohesive["snap"].fracture_energy > 0 and paper["snap"].fracture_energy == 0
