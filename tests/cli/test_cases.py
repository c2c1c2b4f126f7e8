"""Every shipped deck in cases/ validates (``fragdem validate``: deck, mesh, model, time step),
and the tunnel and direct-tension cases run, coarsened."""

import csv
import re

import pytest
from typer.testing import CliRunner

from fragdem.cli import app
from tests.conftest import CASE_DECKS, CASES

runner = CliRunner()


def test_the_cases_folder_holds_the_shipped_decks():
    names = {path.name for path in CASE_DECKS}
    assert {"indentation.toml", "indentation-elastic.toml", "indentation-viscoplastic.toml",
            "brazilian.toml", "brazilian-cohesive.toml", "file-mesh.toml", "tunnel.toml", "ucs.toml",
            "direct-tension.toml", "indentation-cohesive.toml"} <= names


@pytest.mark.parametrize("deck", CASE_DECKS, ids=[path.stem for path in CASE_DECKS])
def test_shipped_deck_validates(deck):
    """Exit status 0, "Deck is valid", and the summary names the governing time-step limit and
    a positive number of steps."""
    result = runner.invoke(app, ["validate", str(deck)])
    assert result.exit_code == 0, result.output
    text = " ".join(result.output.split())
    assert "Deck is valid." in text
    assert re.search(r"governed by (eq2[167]|contact)", text), text
    steps = re.search(r"Steps: (\d+) to t =", text)
    assert steps and int(steps.group(1)) > 0


def test_the_tunnel_case_starts_at_rest_and_closes_its_balance(tmp_path):
    """cases/tunnel.toml on a coarse mesh (wall 0.5 m, sides 4 m) for 20 ms: at the first
    history row after t = 0 the in-situ state is at rest (|kinetic energy| 9e-19 of the strain
    energy, the round-off of a leapfrog product; bound 1e-16), the dashpots absorb part of the
    released energy, the tractions work, and the balance closes to 1.1e-8 of the energy
    exchanged since t = 0 at worst (measured; bound 1e-7)."""
    out = tmp_path / "tunnel"
    result = runner.invoke(app, ["run", str(CASES / "tunnel.toml"), "--out", str(out), "--quiet", "--set",
                                 "geometry.hole.size=0.5 m", "--set", "mesh.size=4 m", "--set", "solver.end_time=20 ms"])
    assert result.exit_code == 0, result.output
    with open(out / "history.csv", newline="") as file:
        rows = list(csv.DictReader(file))
    first, last = rows[1], rows[-1]
    assert abs(float(first["kinetic_energy"])) < 1e-16 * float(first["strain_energy"])
    assert float(last["absorbed_energy"]) > 0
    assert float(last["load_work"]) != 0
    assert max(float(row["relative_energy_error"]) for row in rows) < 1e-7


def test_the_direct_tension_case_pulls_its_specimen_apart(tmp_path):
    """cases/direct-tension.toml on a 10 mm mesh: history.csv has the pulling force
    (velocity_force_y, positive up: the top is pulled) and its work; the force rises to a peak
    and, once the specimen has parted (tensile cracks), its mean over the last quarter of the
    run is under a tenth of it (what is left is the ringing of the upper part, +-25% of the
    peak, about zero; measured 2.3%), and the balance closes within 2% (the bound of a
    fragmenting run)."""
    out = tmp_path / "tension"
    result = runner.invoke(app, ["run", str(CASES / "direct-tension.toml"), "--out", str(out), "--quiet",
                                 "--set", "mesh.size=10 mm", "--set", "output.frames=2"])
    assert result.exit_code == 0, result.output
    with open(out / "history.csv", newline="") as file:
        rows = list(csv.DictReader(file))
    force = [float(row["velocity_force_y"]) for row in rows]
    peak = max(force)
    assert 0.3 * 6e6 * 0.05 < peak < 1.2 * 6e6 * 0.05
    tail = force[-len(force) // 4:]
    assert abs(sum(tail) / len(tail)) < 0.1 * peak
    assert all(abs(float(row["velocity_force_x"])) == 0.0 for row in rows)
    assert float(rows[-1]["velocity_work"]) > 0 and int(rows[-1]["cracks_tensile"]) > 0
    assert max(float(row["relative_energy_error"]) for row in rows) < 0.02
