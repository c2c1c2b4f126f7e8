"""[fracture.cohesive] through the deck and validate: errors name the key, the value and the
fix; validate describes the law and warns where the mesh or the law cannot give the fracture
energy; the stable step counts the law's stiffness."""

import math

import numpy as np
import pytest
from typer.testing import CliRunner

from fragdem.cli import app
from tests.conftest import load_model

runner = CliRunner(env={"COLUMNS": "1000"})

DECK = """\
[meta]
seed = 3
[geometry]
length = "2 m"
thickness = "1 m"
[mesh]
kind = "crossed"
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
[fracture.cohesive]
law = "munjiza"
tensile_energy = "100 J/m^2"
shear_energy = "300 J/m^2"
beta = 0.8
[indenter]
width = "0.4 m"
velocity = "0.1 m/s"
[boundary]
base = "bonded"
sides = "roller"
[solver]
end_time = "0.001 s"
"""


def validate(tmp_path, text):
    path = tmp_path / "deck.toml"
    path.write_text(text, encoding="utf-8")
    result = runner.invoke(app, ["validate", str(path)])
    return result, " ".join(result.output.split())


def test_validate_describes_the_law(tmp_path):
    result, text = validate(tmp_path, DECK)
    assert result.exit_code == 0, result.output
    assert "Cohesive: munjiza law, G_I = 100 J/m^2, G_II = 300 J/m^2, beta = 0.8, K = 1e+10 Pa/m" in text
    assert "Warning" not in text


@pytest.mark.parametrize(("change", "expected"), [
    (('scheme = "brittle"', 'scheme = "elastic"'),
     ["fracture.cohesive", 'scheme "elastic" does not make', 'set fracture.scheme = "brittle"']),
    (('tensile_energy = "100 J/m^2"', 'tensile_energy = "-1 J/m^2"'),
     ['fracture.cohesive.tensile_energy = "-1 J/m^2"', "greater than 0"]),
    (('tensile_energy = "100 J/m^2"', 'tensile_energy = "100 Pa"'), ["fracture.cohesive.tensile_energy", "J/m^2"]),
    (('law = "munjiza"', 'law = "bilinear"'), ["fracture.cohesive.law", "linear", "munjiza"]),
    (("beta = 0.8", "beta = -1"), ["fracture.cohesive.beta = -1"]),
    (('tensile_energy = "100 J/m^2"\n', ''), ["fracture.cohesive.tensile_energy: required key is missing"]),
])
def test_bad_cohesive_decks_are_refused_by_name(tmp_path, change, expected):
    assert DECK.count(change[0]) == 1
    result, text = validate(tmp_path, DECK.replace(*change))
    assert result.exit_code == 1, result.output
    assert "Traceback" not in text
    for fragment in expected:
        assert fragment in text, f"{fragment!r} not in {text!r}"


def test_validate_warns_of_an_unresolved_cohesive_length(tmp_path):
    """E G_I / sigma_T^2 = 3.5e9 x 1 / (0.5e6)^2 = 0.014 m against 0.1 m elements: the warning
    gives the length, the element count and the mesh size l / 3 that resolves it."""
    result, text = validate(tmp_path, DECK.replace('tensile_energy = "100 J/m^2"', 'tensile_energy = "1 J/m^2"')
                            .replace('shear_energy = "300 J/m^2"', 'shear_energy = "100 J/m^2"'))
    assert result.exit_code == 0, result.output
    assert "the cohesive length E G_I / sigma_T^2 = 0.014 m" in text
    assert "mesh.size = 0.00467 m resolves it" in text
    # and G_I below sigma_T^2 / (2 K) = 12.5 J/m^2: such cracks lose their traction at the peak
    assert "sigma_T^2 / (2 K) = 12.5 J/m^2 already holds G_I = 1 J/m^2" in text


def test_stable_step_counts_the_cohesive_stiffness(tmp_path):
    """The contact limit is 2 / omega (no damping in this deck) with omega^2 = omega_elements^2
    + omega_c^2 (fragdem.timestep); cohesive cracks add to omega_c^2 two springs of K L / 2
    between corners of mass m: 2 K L / m, L the longest edge and m the smallest corner mass
    (a crossed cell's quarter: L = its side h, m = rho h^2 / 12)."""
    without = DECK.split("[fracture.cohesive]")[0] + "[indenter]" + DECK.split("[indenter]")[1]
    _, plain = load_model(without, tmp_path)
    _, bonded = load_model(DECK.replace("beta = 0.8", 'beta = 0.8\nstiffness = "3e10 Pa/m"'), tmp_path)
    assert plain.cohesive is None and bonded.cohesive.stiffness == 3e10
    length = 0.1
    mass = 2000.0 * (0.1 * 0.1 / 4) / 3
    added = (2 / bonded.dt_limits["contact"]) ** 2 - (2 / plain.dt_limits["contact"]) ** 2
    assert added == pytest.approx(2 * 3e10 * length / mass, rel=1e-9)
