"""Strength heterogeneity ([fracture.heterogeneity]): Weibull factors on sigma_T and sigma_c.

References: the two-parameter Weibull distribution, F(f) = 1 - exp(-(f / lambda)^m) with mean
lambda Gamma(1 + 1/m) (tested by Kolmogorov-Smirnov); Weibull's weakest-link size scaling of
the mean, (A_0 / A)^(1/m) (exact, element by element); and the tensile criterion of eq 10 with
each element's strength f_e sigma_T: under a uniform uniaxial tension the first crack comes when
the stress reaches the smallest f_e sigma_T (the plate of test_fracture_criteria.py).
"""

import dataclasses
import math
import subprocess
import sys

import meshio
import numpy as np
import pytest
from scipy import stats
from typer.testing import CliRunner

from fragdem.cli import app
from fragdem.fracture.heterogeneity import unit_draws, weibull_factors
from fragdem.solver import Solver
from fragdem.kernels.enumerations import INDENTER_FY
from tests.conftest import REPOSITORY, load_model
from tests.verification.test_fracture_criteria import PLATE, WIDTH, driven_plate

runner = CliRunner(env={"COLUMNS": "1000"})

KS_DRAWS = 20_000
KS_P_MIN = 0.01


@pytest.mark.parametrize("modulus", [3.0, 10.0])
def test_factors_follow_the_weibull_distribution(modulus):
    """Kolmogorov-Smirnov against Weibull(m, lambda = 1 / Gamma(1 + 1/m)) over 20,000
    elements of one area: p > 0.01 (the issue's bound), and the sample mean within four
    standard errors of 1."""
    factors = weibull_factors(seed=7, modulus=modulus, area=np.full(KS_DRAWS, 0.01))
    scale = 1.0 / math.gamma(1.0 + 1.0 / modulus)
    result = stats.kstest(factors, stats.weibull_min(c=modulus, scale=scale).cdf)
    print(f"m = {modulus}: KS statistic {result.statistic:.4g}, p = {result.pvalue:.3g}, mean {factors.mean():.5f}")
    assert result.pvalue > KS_P_MIN
    standard_error = factors.std() / math.sqrt(KS_DRAWS)
    assert abs(factors.mean() - 1.0) < 4.0 * standard_error


def test_draws_are_counter_based_and_seeded():
    """Each element's draw depends on the seed and its number only: the first k of n draws are
    the draws of k elements, other seeds give other draws, all strictly inside (0, 1)."""
    u = unit_draws(np.uint64(3), 5000)
    np.testing.assert_array_equal(unit_draws(np.uint64(3), 100), u[:100])
    assert np.all((u > 0.0) & (u < 1.0))
    other = unit_draws(np.uint64(4), 5000)
    assert np.mean(u == other) == 0.0
    assert abs(np.corrcoef(u, other)[0, 1]) < 0.05        # 4 standard errors at n = 5000


def test_reference_area_scales_the_mean_by_the_weakest_link_law():
    """With a reference area A_0, element e's factor is (A_0 / A_e)^(1/m) times its factor at
    A_e = A_0 (the same draw): checked element by element to round-off, for areas a quarter
    and four times A_0."""
    modulus, reference = 8.0, 0.02
    at_reference = weibull_factors(11, modulus, np.full(1000, reference), reference)
    np.testing.assert_allclose(weibull_factors(11, modulus, np.full(1000, reference), None), at_reference, rtol=1e-15)
    for ratio in (0.25, 4.0):
        scaled = weibull_factors(11, modulus, np.full(1000, reference * ratio), reference)
        np.testing.assert_allclose(scaled / at_reference, ratio ** (-1.0 / modulus), rtol=1e-14)


def heterogeneous_plate(tmp_path, modulus, seed=5):
    text = PLATE.format(seed=seed, mesh="unstructured", size=0.05, sigma_c=15.0)
    text += f"[fracture.heterogeneity]\nmodulus = {modulus}\n"
    return text


DAMPING_STRESS = 200.0 * 2000.0 * 0.005 * 2.0 / 2.0
"""alpha rho v H / 2 [Pa]: how much lower the stress is at the base than under the driven top
(the mass damping of the plate's vertical motion, test_fracture_criteria.first_crack_force)."""


def first_crack_band(weakest: float) -> tuple[float, float]:
    """Bounds on the top force at the first crack over f_min sigma_T W. Below: no element fails
    before its own stress reaches f_e sigma_T, and the stress nowhere exceeds the top force over
    the width by more than one step's increment and the ringing (1e-3). Above: the weakest
    element may lie anywhere down to the base, where the stress is DAMPING_STRESS lower, i.e.
    DAMPING_STRESS / (f_min sigma_T) of the stress it fails at (measured: 1.0076 with f_min =
    0.388, the weakest element a quarter of the way up; the bound there is 1.0113)."""
    return 0.999, 1.0 + DAMPING_STRESS / (weakest * 0.5e6) + 1e-3


@pytest.mark.slow
def test_first_crack_at_the_weakest_element(tmp_path):
    """Uniaxial tension of a plate with Weibull strengths (m = 10): the first crack comes at
    the top force f_min sigma_T W (``first_crack_band``) in an element whose factor is within 1%
    of the smallest, far below the uniform plate's sigma_T W."""
    _, model = load_model(heterogeneous_plate(tmp_path, 10.0), tmp_path)
    assert model.strength_factor is not None and model.strength_factor.shape == (model.n_elements,)
    plate = driven_plate(tmp_path, speed=-0.005, mesh="unstructured", size=0.05, sigma_c=15.0, pin_x=0.5 * WIDTH)
    np.testing.assert_array_equal(plate.area, model.area)          # the same mesh, now with the factors
    model = dataclasses.replace(plate, strength_factor=model.strength_factor, heterogeneity=model.heterogeneity)
    solver = Solver(model)
    weakest = float(model.strength_factor.min())
    for _ in range(model.n_steps):
        solver.advance(1)
        if solver.pending_failures:
            break
    else:
        raise AssertionError("no crack within the run")
    force = -solver.state.scalars[INDENTER_FY]
    failing = np.flatnonzero(solver.fracture.mode != 0)
    ratio = -force / (weakest * 0.5e6 * WIDTH)
    print(f"f_min {weakest:.4f}; first crack at {-force:.6g} N/m, {ratio:.5f} x f_min sigma_T W; "
          f"failing factors {model.strength_factor[failing]}")
    low, high = first_crack_band(weakest)
    assert low < ratio < high
    assert np.all(model.strength_factor[failing] <= 1.01 * weakest)
    assert weakest < 0.8


DECK = """\
[meta]
seed = 3
[geometry]
length = "1 m"
thickness = "0.5 m"
[mesh]
kind = "unstructured"
size = "0.1 m"
[material]
density = "2000 kg/m^3"
youngs_modulus = "3500 MPa"
poissons_ratio = 0.35
cohesion = "1.5 MPa"
friction_angle = "30 deg"
[fracture]
scheme = "brittle"
tensile_strength = { law = "constant", value = "0.5 MPa" }
[fracture.heterogeneity]
modulus = 6
reference_area = "0.005 m^2"
[indenter]
width = "0.4 m"
velocity = "0.1 m/s"
[boundary]
base = "bonded"
sides = "roller"
[solver]
end_time = "0.0002 s"
[output]
frames = 1
"""


def test_factors_are_cell_data_and_do_not_depend_on_the_thread_count(tmp_path):
    """The same deck run on 1 and 2 threads writes the same strength_factor cell data, equal
    to the factors drawn from the deck's seed and the elements' areas, and the current
    strengths are the factors times the size law's."""
    deck = tmp_path / "deck.toml"
    deck.write_text(DECK, encoding="utf-8")
    frames = {}
    for threads in (1, 2):
        out = tmp_path / f"run{threads}"
        done = subprocess.run([sys.executable, "-m", "fragdem.cli", "run", str(deck), "--out", str(out), "--threads",
                               str(threads), "--quiet"], cwd=REPOSITORY, capture_output=True, text=True)
        assert done.returncode == 0, done.stdout + done.stderr
        frames[threads] = meshio.read(sorted((out / "frames").glob("frame_*.vtu"))[-1])
    one, two = (frames[t].cell_data for t in (1, 2))
    np.testing.assert_array_equal(one["strength_factor"][0], two["strength_factor"][0])
    _, model = load_model(DECK, tmp_path)
    np.testing.assert_array_equal(one["strength_factor"][0], weibull_factors(3, 6.0, model.area, 0.005))
    np.testing.assert_allclose(one["tensile_strength"][0], 0.5e6 * one["strength_factor"][0], rtol=1e-15)


@pytest.mark.parametrize(("change", "expected"), [
    (("scheme = \"brittle\"", "scheme = \"elastic\""),
     ["fracture.heterogeneity", 'scheme "elastic" does not use', 'set fracture.scheme = "brittle"']),
    (("modulus = 6", "modulus = 0"), ["fracture.heterogeneity.modulus = 0", "greater than 0"]),
    (("modulus = 6", "modulus = 6\nseed = -1"), ["fracture.heterogeneity.seed = -1", "must be at least 0"]),
    (("modulus = 6", "modulus = 6\ndistribution = \"normal\""), ["fracture.heterogeneity.distribution", "weibull"]),
])
def test_bad_heterogeneity_is_refused_by_name(tmp_path, change, expected):
    """A deck error names the key, the value and the fix; validate exits 1 without a traceback."""
    path = tmp_path / "deck.toml"
    assert DECK.count(change[0]) == 1
    path.write_text(DECK.replace(*change), encoding="utf-8")
    result = runner.invoke(app, ["validate", str(path)])
    text = " ".join(result.output.split())
    assert result.exit_code == 1, result.output
    assert "Traceback" not in text
    for fragment in expected:
        assert fragment in text, f"{fragment!r} not in {text!r}"
