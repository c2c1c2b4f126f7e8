"""History figures of one or more run directories, as PNGs (matplotlib, off-screen).

:func:`plot_runs` reads ``history.csv``, ``fragments.csv`` and ``summary.json`` of each run
and writes, overlaying the runs in each figure so two schemes or seeds can be compared:

- ``force_displacement.png``: indenter force against indenter displacement (a run with
  moving platens and no moving indenter: each platen's force against its travel; a run with
  neither whose conditions prescribe a velocity: their force on the model against time);
- ``energies.png``: external work and where it went (kinetic, strain, contact energy;
  damping, friction and viscoplastic dissipation; the energy absorbed by dashpots; the energy
  crack insertions took from the contacts), their sum, which meets the work up to the balance
  error, and that error;
- ``cracks_fragments.png``: cracked edges by mode (tension, shear) and fragment count;
- ``fragment_sizes.png``: the fragment size distribution of the last frame, as the
  cumulative area fraction of fragments finer than d = sqrt(4 A / pi) (the measure of
  ``fragdem plot SWEEP`` too, fragdem.plot_sweep) and the number of fragments per size
  class (logarithmic classes).

A figure with nothing to draw (no fragments written yet, an indenter that never moved) says
so inside its axes.

Every figure carries the parameters that made it: each run's title, scheme, seed, mesh and
fragdem version in the legend and footer. The figures only read what the run wrote.
matplotlib is imported inside :func:`plot_runs`, so importing this module stays fast.
"""

from __future__ import annotations

import csv
import textwrap
from pathlib import Path
from typing import Sequence

import numpy as np

from fragdem.output.files import replacing

FIGURES = ("force_displacement", "energies", "cracks_fragments", "fragment_sizes")
SIZE_CLASSES_PER_DECADE = 5
"""Logarithmic size classes per decade of d in the fragment-count histogram."""

ENERGY_TERMS = (
    ("kinetic_energy", "kinetic", "-"),
    ("strain_energy", "strain", "-"),
    ("contact_energy", "contact", "-"),
    ("damping_energy", "damping (dissipated)", "--"),
    ("friction_energy", "friction (dissipated)", "--"),
    ("viscoplastic_energy", "viscoplastic (dissipated)", "--"),
    ("insertion_energy", "crack insertion (taken from contacts)", "-."),
    ("absorbed_energy", "absorbed by dashpots", "--"),     # a column of decks with boundary conditions
    ("cohesive_energy", "cohesive cracks (stored)", "-"),  # columns of decks with [fracture.cohesive]
    ("fracture_energy", "fracture (dissipated)", "--"),
)
"""The terms of the energy balance in history.csv (fragdem.snapshot.energy_balance): their sum
is the external work up to energy_error."""
SIZE_LABEL = "equivalent fragment size d = sqrt(4 A / pi) [m]"
AREA_FRACTION_LABEL = "area fraction of fragments finer than d"
"""The size distribution's measure, in the figures of a run and of a sweep alike."""


def area_fraction_finer(area: np.ndarray, size: np.ndarray, d: np.ndarray) -> np.ndarray:
    """The fraction of the total fragment area in fragments of size at most each ``d``."""
    order = np.argsort(size)
    cumulative = np.concatenate([[0.0], np.cumsum(area[order])])
    return cumulative[np.searchsorted(size[order], d, side="right")] / cumulative[-1]


def say_empty(ax, reason: str) -> None:
    """Write why the axes hold no data in the middle of them."""
    ax.text(0.5, 0.5, reason, transform=ax.transAxes, ha="center", va="center", wrap=True, color="0.3",
            fontsize=9)


def _legend(ax, **options) -> None:
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**options)


class PlotError(Exception):
    """A run cannot be plotted; ``errors`` holds one message per problem."""

    def __init__(self, errors: Sequence[str]):
        self.errors = list(errors)
        super().__init__("; ".join(self.errors))


def _read_csv(path: Path) -> dict[str, np.ndarray]:
    try:
        with open(path, newline="", encoding="utf-8") as handle:
            rows = list(csv.DictReader(handle))
        if not rows:
            return {}
        return {key: np.array([float(row[key]) for row in rows]) for key in rows[0]}
    except (ValueError, TypeError, UnicodeDecodeError) as error:
        raise PlotError([f"{path}: damaged ({error}); run the deck again"]) from None


class RunData:
    """What the figures need of one run directory."""

    def __init__(self, run_dir: Path, label: str | None = None):
        self.run_dir = run_dir
        problems = [f"{run_dir}: no {name} (is this a run directory written by 'fragdem run'?)"
                    for name in ("history.csv", "summary.json") if not (run_dir / name).is_file()]
        if problems:
            raise PlotError(problems)
        from fragdem.rundir import RunDirError, read_json

        try:
            self.summary = read_json(run_dir / "summary.json")
        except RunDirError as error:
            raise PlotError(error.errors) from None
        self.history = _read_csv(run_dir / "history.csv")
        if not self.history:
            raise PlotError([f"{run_dir / 'history.csv'} has no rows yet"])
        self.fragments = _read_csv(run_dir / "fragments.csv") if (run_dir / "fragments.csv").is_file() else {}
        s = self.summary
        self.label = label or f"{s.get('scheme', '?')} (seed {s.get('seed', '?')})"
        status = s.get("status", "?")
        self.caption = (f"{self.label}: {s.get('title', '')}; {s.get('mesh', '')}, {s.get('n_elements', '?')} "
                        f"elements; fragdem {s.get('fragdem_version', '?')}; {status}"
                        + ("" if status == "finished" else f" at t = {self.history['time'][-1]:.4g} s"))

    def last_fragments(self) -> tuple[float, np.ndarray, np.ndarray]:
        """(time, areas, sizes) of the fragments of the last frame written."""
        if not self.fragments:
            return float("nan"), np.zeros(0), np.zeros(0)
        frame = self.fragments["frame"]
        last = frame == frame.max()
        return float(self.fragments["time"][last][0]), self.fragments["area"][last], self.fragments["size"][last]


def _finish(fig, runs: list[RunData], path: Path) -> Path:
    width = int(fig.get_figwidth() * 20)      # characters of 6.5 pt text across the figure
    lines = [textwrap.fill(run.caption, width, subsequent_indent="    ") for run in runs]
    fig.text(0.01, 0.005, "\n".join(lines), fontsize=6.5, va="bottom", ha="left", color="0.3")
    with replacing(path, suffix=".tmp.png") as tmp:     # never through a link at path
        fig.savefig(tmp, dpi=150)
    return path


def _moving_platens(history) -> list[str]:
    """Names of the platens whose travel is not all zero (history.csv's platen_<name>_travel)."""
    names = [key[len("platen_"):-len("_travel")] for key in history if key.startswith("platen_")
             and key.endswith("_travel")]
    return [name for name in names if np.any(history[f"platen_{name}_travel"])]


def _velocity_force_figure(fig, ax, runs):
    """The prescribed velocities' force |F| (history.csv's velocity_force_x, _y) against time."""
    for run in runs:
        h = run.history
        if "velocity_force_y" in h:
            ax.plot(1e3 * h["time"], 1e-6 * np.hypot(h["velocity_force_x"], h["velocity_force_y"]),
                    label=run.label, lw=1.2)
    ax.set_xlabel("time [ms]")
    ax.set_ylabel("force of the prescribed velocities [MN per m thickness]")
    ax.set_title("Force of the prescribed velocities against time")
    ax.grid(alpha=0.3)
    _legend(ax)
    fig.get_layout_engine().set(rect=(0, 0.06 + 0.02 * len(runs), 1, 0.94 - 0.02 * len(runs)))
    return fig


def force_displacement_figure(plt, runs):
    """The indenter's force against its displacement; for runs whose indenter did not move,
    each moving platen's force |F| against its travel; for runs with neither, the force of
    their prescribed velocities against time."""
    fig, ax = plt.subplots(figsize=(7, 4.6), layout="constrained")
    indented = any(np.any(run.history["indenter_displacement"]) for run in runs)
    if not indented and not any(_moving_platens(run.history) for run in runs) and any(
            np.any(run.history.get("velocity_force_y", 0.0)) for run in runs):
        return _velocity_force_figure(fig, ax, runs)
    for run in runs:
        h = run.history
        if indented or not _moving_platens(h):
            ax.plot(1e3 * h["indenter_displacement"], 1e-6 * h["indenter_force"], label=run.label, lw=1.2)
            continue
        for name in _moving_platens(h):
            force = np.hypot(h[f"platen_{name}_force_x"], h[f"platen_{name}_force_y"])
            ax.plot(1e3 * h[f"platen_{name}_travel"], 1e-6 * force, label=f"{run.label}: platen {name}", lw=1.2)
    platens_only = not indented and any(_moving_platens(run.history) for run in runs)
    what = "platen" if platens_only else "indenter"
    ax.set_xlabel(f"{what} {'travel' if platens_only else 'displacement'} [mm]")
    ax.set_ylabel(f"{what} force [MN per m thickness]")
    ax.set_title("Platen force against travel" if platens_only else "Indenter force against displacement")
    ax.grid(alpha=0.3)
    _legend(ax)
    if not indented and not platens_only:
        say_empty(ax, "the indenter did not move: the deck has no [indenter], or the run stopped at t = 0")
    fig.get_layout_engine().set(rect=(0, 0.06 + 0.02 * len(runs), 1, 0.94 - 0.02 * len(runs)))
    return fig


def energy_figure(plt, runs):
    """External work, each term of the balance, their sum and the balance error against time."""
    fig, (ax, err) = plt.subplots(2, 1, figsize=(7, 6.5), sharex=True, height_ratios=(3, 1), layout="constrained")
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, run in enumerate(runs):
        h = run.history
        t = 1e3 * h["time"]
        suffix = f" - {run.label}" if len(runs) > 1 else ""
        width = 1.6 if k == 0 else 1.0
        ax.plot(t, h["external_work"], color="k", lw=width, ls=("-", ":", "-.")[k % 3], label="external work" + suffix)
        total = np.zeros_like(t)
        for j, (key, name, style) in enumerate(ENERGY_TERMS):
            if key not in h:          # a run written before the term was recorded
                continue
            total = total + h[key]
            if np.any(h[key] != 0):
                ax.plot(t, h[key], color=colours[j % len(colours)], ls=style if k == 0 else ":", lw=width,
                        label=name + suffix)
        ax.plot(t, total, color="0.55", lw=3.0 if k == 0 else 2.0, alpha=0.5, zorder=1,
                label="sum of the terms" + suffix)
        err.plot(t, 100 * h["relative_energy_error"], lw=1.0, label=run.label)
    ax.set_ylabel("energy [J per m thickness]")
    ax.set_title("Energy balance: the terms add up to the external work")
    ax.grid(alpha=0.3)
    _legend(ax, fontsize=7, ncol=2)
    err.set_xlabel("time [ms]")
    err.set_ylabel("balance error [%]")
    err.grid(alpha=0.3)
    fig.get_layout_engine().set(rect=(0, 0.04 + 0.02 * len(runs), 1, 0.96 - 0.02 * len(runs)))
    return fig


def cracks_fragments_figure(plt, runs):
    fig, (ax, frag) = plt.subplots(1, 2, figsize=(10, 4.4), layout="constrained")
    for run in runs:
        h = run.history
        t = 1e3 * h["time"]
        line, = ax.plot(t, h["cracks_tensile"], lw=1.4, label=f"tension - {run.label}")
        ax.plot(t, h["cracks_shear"], lw=1.4, ls="--", color=line.get_color(), label=f"shear - {run.label}")
        frag.plot(t, h["fragments"], lw=1.4, color=line.get_color(), label=run.label)
    ax.set_xlabel("time [ms]")
    ax.set_ylabel("cracked edges")
    ax.set_title("Cracks by mode")
    frag.set_xlabel("time [ms]")
    frag.set_ylabel("fragments")
    frag.set_title("Fragment count")
    for axis in (ax, frag):
        axis.grid(alpha=0.3)
        _legend(axis, fontsize=7)
    if all(not np.any(run.history["cracks_tensile"]) and not np.any(run.history["cracks_shear"]) for run in runs):
        schemes = ", ".join(sorted({str(run.summary.get("scheme", "?")) for run in runs}))
        say_empty(ax, f"no edge cracked (scheme {schemes})")
    fig.get_layout_engine().set(rect=(0, 0.06 + 0.025 * len(runs), 1, 0.94 - 0.025 * len(runs)))
    return fig


def fragment_size_figure(plt, runs):
    """The area fraction finer than d (steps at each fragment's size) and the count per size class."""
    fig, (cumulative, counts) = plt.subplots(1, 2, figsize=(10, 4.4), layout="constrained")
    sizes = [run.last_fragments() for run in runs]
    every = np.concatenate([d for _, _, d in sizes]) if sizes else np.zeros(0)
    every = every[every > 0]
    if every.size:
        low = np.floor(np.log10(every.min()) * SIZE_CLASSES_PER_DECADE) / SIZE_CLASSES_PER_DECADE
        high = np.ceil(np.log10(every.max()) * SIZE_CLASSES_PER_DECADE) / SIZE_CLASSES_PER_DECADE + 1e-9
        edges = 10.0 ** np.arange(low, high + 1.0 / SIZE_CLASSES_PER_DECADE, 1.0 / SIZE_CLASSES_PER_DECADE)
    for run, (time, area, d) in zip(runs, sizes):
        if d.size == 0:
            continue
        steps = np.sort(d)
        label = f"{run.label}, t = {time:.3g} s, {d.size} fragments"
        cumulative.step(steps, area_fraction_finer(area, d, steps), where="post", lw=1.4, label=label)
        counts.hist(d, bins=edges, histtype="step", lw=1.4, label=label)
    for axis in (cumulative, counts):
        axis.set_xscale("log")
        axis.set_xlabel(SIZE_LABEL)
        axis.grid(alpha=0.3, which="both")
        _legend(axis, fontsize=7)
    cumulative.set_ylabel(AREA_FRACTION_LABEL)
    cumulative.set_title("Cumulative size distribution")
    counts.set_ylabel(f"fragments per size class ({SIZE_CLASSES_PER_DECADE} per decade)")
    counts.set_yscale("log")
    counts.set_title("Fragments by size")
    if not every.size:
        missing = [str(run.run_dir) for run, (_, _, d) in zip(runs, sizes) if d.size == 0]
        reason = f"no fragments written yet in {', '.join(missing)} (fragments.csv has no frame)"
        for axis in (cumulative, counts):
            say_empty(axis, reason)
    fig.get_layout_engine().set(rect=(0, 0.06 + 0.025 * len(runs), 1, 0.94 - 0.025 * len(runs)))
    return fig


FIGURE_BUILDERS = {"force_displacement": force_displacement_figure, "energies": energy_figure,
                   "cracks_fragments": cracks_fragments_figure, "fragment_sizes": fragment_size_figure}
"""File stem -> function(plt, runs) returning the matplotlib figure."""


def plot_runs(run_dirs: Sequence[Path], out: Path | None = None, labels: Sequence[str] = ()) -> list[Path]:
    """Write the FIGURES for the runs (overlaid) into ``out`` (default: the first run's
    ``plots/``); return their paths. ``labels`` name the runs in legends (default: scheme and seed)."""
    if labels and len(labels) != len(run_dirs):
        raise PlotError([f"{len(labels)} labels for {len(run_dirs)} runs; give one --label per run or none"])
    problems, runs = [], []
    for k, run_dir in enumerate(run_dirs):
        if not Path(run_dir).is_dir():
            problems.append(f"run directory not found: {run_dir}")
            continue
        try:
            runs.append(RunData(Path(run_dir), labels[k] if labels else None))
        except PlotError as error:
            problems += error.errors
    if problems:
        raise PlotError(problems)
    out = Path(out) if out is not None else runs[0].run_dir / "plots"
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise PlotError([f"cannot create the output directory {out}: {error.strerror}"]) from None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    for name in FIGURES:
        paths.append(_finish(FIGURE_BUILDERS[name](plt, runs), runs, out / f"{name}.png"))
        plt.close("all")
    return paths
