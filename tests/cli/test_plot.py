"""``fragdem plot``: what the figures draw, read back from matplotlib's lines, on run
directories written here (history.csv, fragments.csv, summary.json)."""

from __future__ import annotations

import csv
import json

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from fragdem.output.fragments import FRAGMENT_COLUMNS  # noqa: E402
from fragdem.plot import (AREA_FRACTION_LABEL, ENERGY_TERMS, SIZE_LABEL, RunData, area_fraction_finer,  # noqa: E402
                          cracks_fragments_figure, energy_figure, force_displacement_figure, fragment_size_figure,
                          plot_runs)
from fragdem.plot_sweep import size_figure  # noqa: E402

TIMES = np.linspace(0.0, 0.01, 11)
TERMS = {"kinetic_energy": 1.0, "strain_energy": 3.0, "contact_energy": 0.5, "damping_energy": 0.25,
         "friction_energy": 0.125, "viscoplastic_energy": 0.0, "insertion_energy": 0.75}


def write_run(run_dir, fragments=((1.0, 2.0, 0.5), (3.0,)), displacement=1e-3, cracks=True, terms=None):
    """A run directory: each energy term its weight times t^2, the work their sum plus a 1% error;
    ``fragments``: the fragment areas of each frame; ``terms``: the weights (TERMS by default)."""
    terms = TERMS if terms is None else terms
    run_dir.mkdir(parents=True)
    rows = []
    for step, t in enumerate(TIMES):
        row = {"step": step, "time": t, "indenter_displacement": displacement * t / TIMES[-1],
               "indenter_force": 1e6 * t, "indenter_force_x": 0.0}
        row.update({key: weight * t * t for key, weight in terms.items()})
        held = sum(weight * t * t for weight in terms.values())
        row.update({"external_work": 1.01 * held, "energy_error": 0.01 * held, "relative_energy_error": 0.01 / 1.01,
                    "fragments": 3, "largest_fragment_area": 3.0, "cracks_tensile": step if cracks else 0,
                    "cracks_shear": 0})
        rows.append(row)
    with open(run_dir / "history.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    with open(run_dir / "fragments.csv", "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(FRAGMENT_COLUMNS)
        for frame, areas in enumerate(fragments):
            for k, area in enumerate(areas):
                writer.writerow([frame, 0.005 * frame, k, area, np.sqrt(4 * area / np.pi), 0, 0, 0, 0, 1])
    (run_dir / "summary.json").write_text(json.dumps({"status": "finished", "scheme": "brittle", "seed": 1,
                                                      "title": "synthetic", "mesh": "crossed", "n_elements": 4}))
    return run_dir


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


def _line(ax, label):
    matches = [line for line in ax.get_lines() if line.get_label() == label]
    assert len(matches) == 1, [line.get_label() for line in ax.get_lines()]
    return matches[0]


def test_the_energy_terms_include_insertion_and_add_up_to_the_work(tmp_path):
    run = RunData(write_run(tmp_path / "run"))
    ax = energy_figure(plt, [run]).axes[0]
    assert "insertion_energy" in dict((key, name) for key, name, _ in ENERGY_TERMS)
    insertion = _line(ax, "crack insertion (taken from contacts)")
    np.testing.assert_allclose(insertion.get_ydata(), run.history["insertion_energy"])
    total = _line(ax, "sum of the terms").get_ydata()
    np.testing.assert_allclose(total, sum(run.history[key] for key in TERMS))
    np.testing.assert_allclose(total + run.history["energy_error"], _line(ax, "external work").get_ydata())
    labels = [line.get_label() for line in ax.get_lines()]
    assert not any(label.startswith("viscoplastic") for label in labels)     # zero throughout: not drawn


def test_single_run_and_sweep_sizes_use_the_same_measure(tmp_path):
    first = RunData(write_run(tmp_path / "a", fragments=((4.0,), (1.0, 2.0, 0.5))))
    second = RunData(write_run(tmp_path / "b", fragments=((4.0,), (3.0, 0.25))))
    cumulative = fragment_size_figure(plt, [first]).axes[0]
    assert cumulative.get_ylabel() == AREA_FRACTION_LABEL and cumulative.get_xlabel() == SIZE_LABEL
    steps = cumulative.get_lines()[0]
    sizes = np.sqrt(4 * np.array([0.5, 1.0, 2.0]) / np.pi)
    np.testing.assert_allclose(steps.get_xdata(), sizes)
    np.testing.assert_allclose(steps.get_ydata(), [0.5 / 3.5, 1.5 / 3.5, 1.0])     # by area, not by count

    fig, ax = size_figure(plt, {"all members": [first, second]}, "sweep")
    assert ax.get_ylabel() == AREA_FRACTION_LABEL and ax.get_xlabel() == SIZE_LABEL
    median = ax.get_lines()[0]
    d = median.get_xdata()
    areas = [np.array([1.0, 2.0, 0.5]), np.array([3.0, 0.25])]
    expected = np.median([area_fraction_finer(area, np.sqrt(4 * area / np.pi), d) for area in areas], axis=0)
    np.testing.assert_allclose(median.get_ydata(), expected)
    assert median.get_ydata()[-1] == 1.0 and median.get_ydata()[0] == pytest.approx(0.5 * (0.0 + 0.25 / 3.25))


def _texts(fig) -> str:
    return " ".join(text.get_text() for ax in fig.axes for text in ax.texts)


def test_empty_figures_say_why(tmp_path):
    run = RunData(write_run(tmp_path / "run", fragments=(), displacement=0.0, cracks=False))
    assert "no fragments written yet in" in _texts(fragment_size_figure(plt, [run]))
    assert "the indenter did not move" in _texts(force_displacement_figure(plt, [run]))
    assert "no edge cracked (scheme brittle)" in _texts(cracks_fragments_figure(plt, [run]))
    fig, _ = size_figure(plt, {"all members": [run]}, "sweeps/x")
    assert "no finished member of sweeps/x wrote any fragment" in _texts(fig)
    full = RunData(write_run(tmp_path / "full"))
    assert _texts(fragment_size_figure(plt, [full])) == "" and _texts(force_displacement_figure(plt, [full])) == ""


def test_plot_runs_writes_every_figure(tmp_path):
    paths = plot_runs([write_run(tmp_path / "run")], out=tmp_path / "plots")
    assert [path.name for path in paths] == ["force_displacement.png", "energies.png", "cracks_fragments.png",
                                             "fragment_sizes.png"]
    assert all(path.read_bytes()[:4] == b"\x89PNG" for path in paths)


def test_the_cohesive_terms_are_drawn_and_summed(tmp_path):
    """A run with cohesive cracks: its stored cohesive energy and fracture dissipation are
    curves of the energy figure and parts of the sum that adds up to the work."""
    run = RunData(write_run(tmp_path / "run", terms={**TERMS, "cohesive_energy": 0.3, "fracture_energy": 0.6}))
    ax = energy_figure(plt, [run]).axes[0]
    np.testing.assert_allclose(_line(ax, "cohesive cracks (stored)").get_ydata(), run.history["cohesive_energy"])
    np.testing.assert_allclose(_line(ax, "fracture (dissipated)").get_ydata(), run.history["fracture_energy"])
    total = _line(ax, "sum of the terms").get_ydata()
    np.testing.assert_allclose(total + run.history["energy_error"], _line(ax, "external work").get_ydata())
