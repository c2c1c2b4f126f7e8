"""The brittle versus brittle-viscoplastic study (docs/study/make_study.py, the paper's Figs 3
and 4): what its figures and table show, read back from matplotlib's artists and from the
pixels of the renders, against the run directories the study wrote (history.csv, cracks/*.vtu,
summary.json), read here on their own. The study runs both shipped cases on a 0.2 m mesh for
20 ms, once for the module."""

from __future__ import annotations

import csv
import importlib.util
import json

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import meshio  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from tests.conftest import REPOSITORY  # noqa: E402

pytestmark = pytest.mark.slow

STUDY_SCRIPT = REPOSITORY / "docs" / "study" / "make_study.py"
END_TIME = 0.02


def _load_study():
    spec = importlib.util.spec_from_file_location("make_study", STUDY_SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


make_study = _load_study()


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """The study made into a fresh folder: (folder, run directories in the study's order)."""
    out = tmp_path_factory.mktemp("study")
    make_study.main(["--mesh-size", "0.2", "--seed", "3", "--end-time", str(END_TIME), "--out", str(out)])
    return out, [out / "runs" / deck.stem for _, deck in make_study.CASES]


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


def _history(run_dir) -> dict[str, np.ndarray]:
    with open(run_dir / "history.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    return {key: np.array([float(row[key]) for row in rows]) for key in rows[0]}


def _last_cracks(run_dir):
    cracks = meshio.read(sorted((run_dir / "cracks").glob("*.vtu"))[-1])
    return np.degrees(np.abs(cracks.cell_data["misfit"][0])), np.asarray(cracks.cell_data["mode"][0])


def _runs(run_dirs):
    from fragdem.plot import RunData

    return [RunData(run_dir, label) for run_dir, (label, _) in zip(run_dirs, make_study.CASES)]


def test_the_table_holds_each_runs_final_values(study):
    out, run_dirs = study
    table = {}
    for line in (out / "study.md").read_text(encoding="utf-8").splitlines():
        cells = [cell.strip() for cell in line.strip("|").split("|")]
        if line.startswith("| ") and len(cells) == 3 and cells[0]:
            table[cells[0]] = cells[1:]
    for column, run_dir in enumerate(run_dirs):
        h = _history(run_dir)
        summary = json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
        assert h["time"][-1] == pytest.approx(END_TIME, rel=1e-9)
        assert table["time reached [s]"][column] == f"{END_TIME:.4g}"
        assert table["status"][column] == summary["status"] == "finished"
        assert table["peak indenter force [MN/m]"][column] == f"{1e-6 * h['indenter_force'].max():.3f}"
        assert table["fragments"][column] == str(int(h["fragments"][-1]))
        assert table["cracked edges, tension"][column] == str(int(h["cracks_tensile"][-1]))
        assert table["cracked edges, shear"][column] == str(int(h["cracks_shear"][-1]))
        assert table["external work [J/m]"][column] == f"{h['external_work'][-1]:.1f}"
        assert table["energy-balance error"][column] == f"{100 * h['relative_energy_error'][-1]:.2f}%"
        assert int(h["fragments"][-1]) > 1 and h["external_work"][-1] > 0.0
    recorded = json.loads((out / "study.json").read_text(encoding="utf-8"))
    assert recorded["mesh_size"] == 0.2 and recorded["seed"] == 3 and recorded["end_time"] == END_TIME
    assert [run["title"] for run in recorded["runs"].values()] == [
        json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))["title"] for run_dir in run_dirs]


def test_the_misfit_histogram_counts_every_cracked_edge_by_mode(study):
    """Each step curve's bar heights are the histogram of the last frame's cracked edges of
    its mode (3-degree bins), and their sums are the run's final crack counts of history.csv;
    the legend gives the count and median."""
    _, run_dirs = study
    fig = make_study.misfit_figure(_runs(run_dirs))
    assert len(fig.axes) == 2
    for ax, run_dir in zip(fig.axes, run_dirs):
        misfit, mode = _last_cracks(run_dir)
        h = _history(run_dir)
        curves = ax.patches
        labels = ax.get_legend_handles_labels()[1]
        assert len(curves) == 2 and len(labels) == 2
        for curve, label, value, counted in zip(curves, labels, (1, 2), ("cracks_tensile", "cracks_shear")):
            chosen = misfit[mode == value]
            expected, _ = np.histogram(chosen, bins=np.linspace(0.0, 90.0, 31))
            heights = curve.get_xy()[1:-1:2, 1]
            np.testing.assert_array_equal(heights, expected)
            assert heights.sum() == chosen.size == int(h[counted][-1])
            assert label.startswith(f"{('tension', 'shear')[value - 1]}: {chosen.size} edges, median "
                                    f"{np.median(chosen):.1f} deg")
        assert (mode == 1).sum() > 0 and (mode == 2).sum() > 0


def test_the_force_and_energy_figures_draw_both_runs_histories(study):
    """The study's history figures (``fragdem plot`` of both runs): each run's force against
    displacement and its external work are the curves drawn, in mm, MN/m and J/m."""
    from fragdem.plot import energy_figure, force_displacement_figure

    _, run_dirs = study
    runs = _runs(run_dirs)
    force = force_displacement_figure(plt, runs).axes[0]
    work = [line for line in energy_figure(plt, runs).axes[0].get_lines()
            if line.get_label().startswith("external work")]
    assert [line.get_label() for line in force.get_lines()] == [label for label, _ in make_study.CASES]
    assert len(work) == 2
    for line, work_line, run_dir in zip(force.get_lines(), work, run_dirs):
        h = _history(run_dir)
        np.testing.assert_allclose(line.get_xdata(), 1e3 * h["indenter_displacement"], rtol=1e-12)
        np.testing.assert_allclose(line.get_ydata(), 1e-6 * h["indenter_force"], rtol=1e-12)
        np.testing.assert_allclose(work_line.get_ydata(), h["external_work"], rtol=1e-12)
        assert np.max(line.get_ydata()) > 0.1          # the indenter pushed: > 0.1 MN/m


def _dark_pixels(path) -> int:
    """Pixels of the drawn cracks' black (and the text's) in the body's band of a render."""
    image = plt.imread(path)[..., :3]
    rows = slice(int(0.2 * image.shape[0]), int(0.8 * image.shape[0]))
    return int(np.count_nonzero(np.all(image[rows] < 0.1, axis=2)))


def test_the_side_by_side_figure_shows_each_render_with_its_cracks(study, tmp_path):
    """The composite holds the two renders of the last frame pixel for pixel, each titled with
    its time and fragment count; each render draws its cracks (black): far more dark pixels
    in the body's band than the first frame of the same run, before any crack, has."""
    from fragdem.render import render_frame

    out, run_dirs = study
    renders = [out / f"fragments_{run_dir.name}.png" for run_dir in run_dirs]
    titles = [f"{label}: t = {END_TIME:.4g} s, {int(_history(run_dir)['fragments'][-1])} fragments"
              for (label, _), run_dir in zip(make_study.CASES, run_dirs)]
    fig = make_study.side_by_side_figure(renders, titles)
    assert len(fig.axes) == 2
    for ax, render, title, run_dir in zip(fig.axes, renders, titles, run_dirs):
        shown = ax.get_images()
        assert len(shown) == 1
        np.testing.assert_array_equal(shown[0].get_array(), plt.imread(render))
        assert ax.get_title() == title
        before = render_frame(run_dir, field="fragment", frame=0, out=tmp_path / f"{run_dir.name}_0.png")
        cracked, uncracked = _dark_pixels(render), _dark_pixels(before)
        print(f"{run_dir.name}: {cracked} dark pixels at the last frame, {uncracked} at the first")
        assert cracked > 2 * uncracked + 200, (cracked, uncracked)
    composite = plt.imread(out / "fragments_side_by_side.png")
    assert composite.shape[:2] == (round(2 * 4.6 * 120), 12 * 120)      # two panels, one above the other
