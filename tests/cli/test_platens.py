"""Rigid platens through the CLI ([[platen]], fragdem.platens): a platen put where the rigid
indenter is gives the indenter's run to the bit (the same contact, shear history, carry across
crack insertions and work), a run with platens stopped and resumed is byte for byte the
uninterrupted one (their state and shear histories are in the checkpoint), and the platens are
in history.csv, in the frames and in the render."""

import csv
import re

import numpy as np
import pytest
from typer.testing import CliRunner

from fragdem.cli import app
from tests.cli.run_compare import assert_same_run
from tests.conftest import COARSE_FIG3, INDENTATION_CASE

runner = CliRunner(env={"COLUMNS": "1000"})
STOP = "FRAGDEM_STOP_AFTER_STEP"


def _history(run_dir) -> dict[str, np.ndarray]:
    with open(run_dir / "history.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    return {key: np.array([float(row[key]) for row in rows]) for key in rows[0]}


def _run(deck, out, *options: str):
    result = runner.invoke(app, ["run", str(deck), "--out", str(out), "--quiet", "--threads", "1", *options])
    assert result.exit_code == 0, result.output
    return out


@pytest.mark.slow
def test_a_platen_where_the_indenter_is_gives_the_indenter_run_to_the_bit(tmp_path):
    """The coarse Fig. 3 case (some 170 crack insertions, contact between fragments), once with
    its [indenter] and once with a [[platen]] in its place (the same rectangle, velocity
    (0, -0.1 m/s), the interface's friction): the platen's force is the indenter's (force_y =
    -indenter_force), its travel the indenter's displacement, and every energy, count and the
    fragments file are equal to the bit. The platen's shear histories are carried through the
    insertions as the indenter's are, so any difference in the carry shows here."""
    settings = [option for value in COARSE_FIG3 for option in ("--set", value)] + ["--set", "output.frames=3"]
    indenter_run = _run(INDENTATION_CASE, tmp_path / "indenter", *settings)
    text = INDENTATION_CASE.read_text(encoding="utf-8")
    section = re.search(r"\[indenter\]\n(?:[^\[\n].*\n)*", text).group(0)
    # width 2.4 m at mid-span of the 12 m layer, 2 m thick; the default height 0.5 m
    platen = ('[[platen]]\nname = "punch"\nbox = ["4.8 m", "7.2 m", "2 m", "2.5 m"]\n'
              'velocity = ["0 m/s", "-0.1 m/s"]\n\n')
    deck = tmp_path / "platen.toml"
    deck.write_text(text.replace(section, platen), encoding="utf-8")
    platen_run = _run(deck, tmp_path / "platen", *settings)
    ours, theirs = _history(platen_run), _history(indenter_run)
    assert theirs["cracks_tensile"][-1] + theirs["cracks_shear"][-1] > 100
    np.testing.assert_array_equal(ours["platen_punch_force_y"], -theirs["indenter_force"])
    np.testing.assert_array_equal(ours["platen_punch_force_x"], theirs["indenter_force_x"])
    np.testing.assert_array_equal(ours["platen_punch_travel"], theirs["indenter_displacement"])
    np.testing.assert_array_equal(ours["platen_work"], theirs["external_work"])
    for key in ("kinetic_energy", "strain_energy", "contact_energy", "damping_energy", "friction_energy",
                "insertion_energy", "external_work", "energy_error", "fragments", "cracks_tensile",
                "cracks_shear"):
        np.testing.assert_array_equal(ours[key], theirs[key], err_msg=key)
    assert (platen_run / "fragments.csv").read_bytes() == (indenter_run / "fragments.csv").read_bytes()


UCS_SMALL = ["--set", "mesh.size=5 mm", "--set", "solver.end_time=1.6 ms", "--set", "output.frames=8",
             "--set", "output.checkpoint_frames=2", "--set", "fracture.heterogeneity.modulus=4"]
"""cases/ucs.toml on a 5 mm mesh to 1.6 ms: it cracks (the weakest elements of a wide Weibull
spread fail under the platens' load) with the platens pressing and sliding."""


@pytest.mark.slow
def test_a_run_with_platens_stopped_and_resumed_equals_the_uninterrupted_run(tmp_path, monkeypatch):
    """Stopped between checkpoints and resumed: the whole run directory (history with the
    platens' columns, frames, platens.pvd and its polygons) is the uninterrupted run's."""
    from tests.conftest import CASES

    deck = CASES / "ucs.toml"
    whole = _run(deck, tmp_path / "whole", *UCS_SMALL)
    history = _history(whole)
    assert history["cracks_tensile"][-1] + history["cracks_shear"][-1] > 0
    assert history["platen_upper_travel"][-1] > 0 and history["platen_lower_force_y"][-1] > 0
    out = tmp_path / "stopped"
    steps = len(history["step"]) and int(history["step"][-1])
    monkeypatch.setenv(STOP, str(int(0.6 * steps)))
    result = runner.invoke(app, ["run", str(deck), "--out", str(out), "--quiet", "--threads", "1", *UCS_SMALL])
    assert result.exit_code == 3, result.output
    monkeypatch.delenv(STOP)
    finished = runner.invoke(app, ["run", "--resume", str(out), "--quiet", "--threads", "1"])
    assert finished.exit_code == 0, finished.output
    assert_same_run(out, whole)


PLATEN_DECK = """\
[geometry]
kind = "block"
width = "50 mm"
height = "100 mm"
[mesh]
kind = "crossed"
size = "10 mm"
[material]
density = "2600 kg/m^3"
youngs_modulus = "30 GPa"
poissons_ratio = 0.25
[interface]
normal_stiffness = "1e13 Pa/m"
shear_stiffness = "1e13 Pa/m"
friction = 0.3
[[platen]]
name = "lower"
box = ["-5 mm", "55 mm", "-5 mm", "0 mm"]
[[platen]]
name = "upper"
box = ["-5 mm", "55 mm", "100 mm", "105 mm"]
velocity = ["0 m/s", "-1 m/s"]
history = { ramp = "0.05 ms" }
[solver]
end_time = "0.3 ms"
[output]
frames = 3
history_points = 30
"""


def test_platens_are_in_the_history_the_frames_and_the_render(tmp_path):
    """history.csv has each platen's force and travel and their work (part of external_work);
    platens.pvd lists a polygon file per frame, each frame's multiblock names it, its
    displacement moves the upper platen by its travel, and ``fragdem render`` draws a frame."""
    deck = tmp_path / "platens.toml"
    deck.write_text(PLATEN_DECK, encoding="utf-8")
    run_dir = _run(deck, tmp_path / "run")
    history = _history(run_dir)
    for name in ("lower", "upper"):
        for column in ("force_x", "force_y", "travel"):
            assert f"platen_{name}_{column}" in history
    assert history["platen_upper_force_y"][-1] < 0 < history["platen_lower_force_y"][-1]
    assert np.all(history["platen_lower_travel"] == 0.0)
    # the integral of the ramped velocity, 1 m/s x (t - 0.025 ms): the velocity of each step is
    # taken at its midpoint, exact on each linear piece but the step across the ramp's end,
    # which is off by less than v dt (1e-8 m here; measured 1.3e-9 m)
    assert history["platen_upper_travel"][-1] == pytest.approx(1.0 * (0.3e-3 - 0.025e-3), abs=1e-8)
    np.testing.assert_allclose(history["platen_work"], history["external_work"], rtol=1e-12, atol=0.0)
    assert np.max(history["relative_energy_error"]) < 1e-6
    pvd = (run_dir / "platens.pvd").read_text()
    assert pvd.count("platens/platens_") == 4
    assert 'name="platens"' in (run_dir / "frames" / "frame_0003.vtm").read_text()
    import meshio

    polygons = meshio.read(run_dir / "platens" / "platens_0003.vtu")
    assert polygons.cells[0].data.shape == (2, 4)
    moved = polygons.point_data["displacement"]
    np.testing.assert_array_equal(moved[:4], 0.0)
    np.testing.assert_allclose(moved[4:, 1], -history["platen_upper_travel"][-1], rtol=1e-12)
    out = tmp_path / "frame.png"
    result = runner.invoke(app, ["render", str(run_dir), "--field", "von_mises", "--frame", "last", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert out.stat().st_size > 1000


def test_a_run_with_a_servo_platen_stopped_and_resumed_equals_the_uninterrupted_run(tmp_path, monkeypatch):
    """The servo keeps no state of its own (its velocity is the platen state's V_{n-1/2}, its
    target a function of time), so a run stopped between checkpoints and resumed is byte for
    byte the uninterrupted one; the servo platen travels along its direction and presses
    (force_y < 0) towards its target."""
    servo = 'servo = { force_rate = "2 GN/m/s", direction = [0, -1], max_speed = "1 m/s" }\n'
    text = PLATEN_DECK.replace('velocity = ["0 m/s", "-1 m/s"]\nhistory = { ramp = "0.05 ms" }\n', servo)
    text = text.replace("frames = 3", "frames = 6\ncheckpoint_frames = 2")
    assert servo in text
    deck = tmp_path / "servo.toml"
    deck.write_text(text, encoding="utf-8")
    whole = _run(deck, tmp_path / "whole")
    history = _history(whole)
    assert history["platen_upper_travel"][-1] > 0 and history["platen_upper_force_y"][-1] < 0
    assert -history["platen_upper_force_y"][-1] < 2e9 * history["time"][-1]
    monkeypatch.setenv(STOP, str(int(0.6 * int(history["step"][-1]))))
    out = tmp_path / "stopped"
    result = runner.invoke(app, ["run", str(deck), "--out", str(out), "--quiet", "--threads", "1"])
    assert result.exit_code == 3, result.output
    monkeypatch.delenv(STOP)
    finished = runner.invoke(app, ["run", "--resume", str(out), "--quiet", "--threads", "1"])
    assert finished.exit_code == 0, finished.output
    assert_same_run(out, whole)
