"""Figures of a sweep directory (``fragdem plot SWEEP``), as PNGs (matplotlib, off-screen).

Members are grouped by their grid values; within a group the seeds give the spread:

- ``sweep_fragment_sizes.png``: the fragment size distribution of the last frame, as the
  area fraction of fragments finer than d = sqrt(4 A / pi) (the measure of a single run's
  figure, fragdem.plot), on common logarithmic d points: the median over seeds and the band
  between the lowest and highest member;
- ``sweep_force_displacement.png``: indenter force against displacement on common
  displacement points (each member's history interpolated): median and lowest-highest band.

Only finished members count. The figures read what the members wrote (sweep.csv,
history.csv, fragments.csv) and carry the deck title, the seeds and the fragdem version.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from fragdem.output.files import replacing

from fragdem.plot import AREA_FRACTION_LABEL, SIZE_LABEL, PlotError, RunData, area_fraction_finer, say_empty
from fragdem.sweep import RESULT_COLUMNS, SWEEP_FILE

SIZE_POINTS = 60
"""Logarithmic d points of the size distribution."""
DISPLACEMENT_POINTS = 200


def _groups(sweep_dir: Path) -> tuple[dict[str, list[Path]], list[int]]:
    with open(sweep_dir / SWEEP_FILE, newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    if not rows:
        raise PlotError([f"{sweep_dir / SWEEP_FILE}: no members"])
    grid_keys = [k for k in rows[0] if k not in ("member", "run_dir", "seed", *RESULT_COLUMNS)]
    groups: dict[str, list[Path]] = {}
    seeds = []
    for row in rows:
        if row["status"] != "finished":
            continue
        label = ", ".join(f"{key.split('.')[-1]} = {row[key]}" for key in grid_keys) or "all members"
        groups.setdefault(label, []).append(sweep_dir / row["run_dir"])
        seeds.append(int(row["seed"]))
    if not groups:
        raise PlotError([f"{sweep_dir}: no finished member to plot"])
    return groups, sorted(set(seeds))


def _save(plt, fig, ax, footer: str, path: Path) -> Path:
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    fig.text(0.01, 0.005, footer, fontsize=6)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    with replacing(path, suffix=".tmp.png") as tmp:     # never through a link at path
        fig.savefig(tmp, dpi=150)
    plt.close(fig)
    return path


def _band(ax, x, curves, label, colour):
    curves = np.asarray(curves)
    ax.fill_between(x, curves.min(axis=0), curves.max(axis=0), color=colour, alpha=0.25, linewidth=0)
    ax.plot(x, np.median(curves, axis=0), color=colour, label=f"{label} (median of {len(curves)}, band: range)")


def size_figure(plt, runs: dict[str, list[RunData]], where: str):
    """The area fraction finer than d of each group's members: median and band over seeds."""
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fragments = {label: [run.last_fragments()[1:] for run in group] for label, group in runs.items()}
    every = np.concatenate([size for group in fragments.values() for _, size in group])
    every = every[every > 0]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    if every.size:
        d = np.logspace(np.log10(every.min()), np.log10(every.max()), SIZE_POINTS)
        for k, (label, group) in enumerate(fragments.items()):
            curves = [area_fraction_finer(area, size, d) for area, size in group if size.size]
            if curves:
                _band(ax, d, curves, label, colours[k % len(colours)])
    else:
        say_empty(ax, f"no finished member of {where} wrote any fragment (fragments.csv has no frame)")
    ax.set_xscale("log")
    ax.set(xlabel=SIZE_LABEL, ylabel=AREA_FRACTION_LABEL, title="Fragment size distribution at the last frame")
    return fig, ax


def force_figure(plt, runs: dict[str, list[RunData]]):
    """Each group's force on common displacement points: median and band over seeds."""
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for k, (label, group) in enumerate(runs.items()):
        histories = [(run.history["indenter_displacement"], run.history["indenter_force"]) for run in group]
        reach = min(u.max() for u, _ in histories)
        u = np.linspace(0.0, reach, DISPLACEMENT_POINTS)
        curves = [np.interp(u, ud, f) / 1e6 for ud, f in histories]
        _band(ax, u * 1e3, curves, label, colours[k % len(colours)])
    ax.set(xlabel="indenter displacement [mm]", ylabel="indenter force [MN/m]",
           title="Force against displacement")
    return fig, ax


def plot_sweep(sweep_dir: Path, out: Path | None = None) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sweep_dir = Path(sweep_dir)
    out = Path(out) if out is not None else sweep_dir / "plots"
    out.mkdir(parents=True, exist_ok=True)
    groups, seeds = _groups(sweep_dir)
    runs = {label: [RunData(d) for d in dirs] for label, dirs in groups.items()}
    first = next(iter(runs.values()))[0].summary
    footer = (f"{first.get('title', '')} - sweep {sweep_dir.name}: seeds {seeds[0]}-{seeds[-1]} "
              f"({len(seeds)}), scheme {first.get('scheme')}, mesh {first.get('mesh')}; "
              f"fragdem {first.get('fragdem_version')}")
    fig, ax = size_figure(plt, runs, str(sweep_dir))
    paths = [_save(plt, fig, ax, footer, out / "sweep_fragment_sizes.png")]
    fig, ax = force_figure(plt, runs)
    paths.append(_save(plt, fig, ax, footer, out / "sweep_force_displacement.png"))
    return paths
