"""Regenerate the brittle versus brittle-viscoplastic study (paper Figs 3 and 4) from the shipped cases.

Runs cases/indentation.toml (scheme brittle) and cases/indentation-viscoplastic.toml
(scheme brittle-viscoplastic) at the same mesh and seed, renders both at their last frame
side by side (fragments coloured by id, cracks drawn), draws the history figures of both with
`fragdem plot` (force-displacement, energies, crack and fragment counts, fragment sizes) and
writes study.md with the figures and a table of the final values, every number read from the
runs' own outputs.

    python3 docs/study/make_study.py [--mesh-size 0.05] [--seed 1] [--end-time 0.12] [--out docs/study]

A run that stops early (its energy check, for instance) is kept: the study then compares the
two cases at the time each reached, and says so.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from fragdem.deck import load_deck
from fragdem.model import build_model
from fragdem.plot import RunData, plot_runs
from fragdem.render import render_frame
from fragdem.run import RunError, execute

ROOT = Path(__file__).resolve().parents[2]
CASES = (("brittle (Fig. 3)", ROOT / "cases" / "indentation.toml"),
         ("brittle-viscoplastic (Fig. 4)", ROOT / "cases" / "indentation-viscoplastic.toml"))


def run_case(deck_path: Path, run_dir: Path, overrides: list[str]) -> str:
    """Run one case; return its status message ('' when it finished)."""
    deck = load_deck(deck_path, overrides)
    model = build_model(deck, deck_path=deck_path)
    try:
        execute(deck, model, run_dir, overwrite=True, quiet=True)
    except RunError as error:
        return "; ".join(error.errors)
    return ""


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, out: Path, dpi: int) -> Path:
    fig.savefig(out, dpi=dpi)
    _pyplot().close(fig)
    return out


def side_by_side_figure(images: list[Path], titles: list[str]):
    """The renders ``images``, one above the other, each under its title."""
    plt = _pyplot()
    fig, axes = plt.subplots(len(images), 1, figsize=(12, 4.6 * len(images)), layout="constrained")
    for ax, image, title in zip(np.atleast_1d(axes), images, titles):
        ax.imshow(plt.imread(image))
        ax.set_title(title, fontsize=11)
        ax.axis("off")
    return fig


def side_by_side(images: list[Path], titles: list[str], out: Path) -> Path:
    return _save(side_by_side_figure(images, titles), out, dpi=120)


MISFIT_BINS = np.linspace(0.0, 90.0, 31)
"""Bins of the misfit histogram [deg]: 3 degrees wide."""


def misfit_figure(runs: list[RunData]):
    """Distribution of the mesh misfit of the cracked edges (angle between each cracked edge and
    its ideal plane, eqs 9 and 11) at the last frame, by mode, from cracks/*.vtu."""
    import meshio

    plt = _pyplot()
    fig, axes = plt.subplots(1, len(runs), figsize=(5 * len(runs), 3.8), layout="constrained", squeeze=False)
    for ax, run in zip(axes[0], runs):
        cracks = meshio.read(sorted((run.run_dir / "cracks").glob("*.vtu"))[-1])
        misfit = np.degrees(np.abs(cracks.cell_data["misfit"][0]))
        mode = cracks.cell_data["mode"][0]
        for value, name in ((1, "tension"), (2, "shear")):
            chosen = misfit[mode == value]
            ax.hist(chosen, bins=MISFIT_BINS, histtype="step", lw=1.4,
                    label=f"{name}: {chosen.size} edges, median {np.median(chosen) if chosen.size else float('nan'):.1f} deg")
        ax.set_xlabel("misfit between cracked edge and ideal plane [deg]")
        ax.set_ylabel("cracked edges")
        ax.set_title(run.label)
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    return fig


def misfit_histogram(runs: list[RunData], out: Path) -> Path:
    return _save(misfit_figure(runs), out, dpi=130)


def final_table(runs: list[RunData]) -> str:
    rows = [("time reached [s]", lambda r: f"{r.history['time'][-1]:.4g}"),
            ("status", lambda r: r.summary["status"]),
            ("peak indenter force [MN/m]", lambda r: f"{1e-6 * r.history['indenter_force'].max():.3f}"),
            ("fragments", lambda r: f"{int(r.history['fragments'][-1])}"),
            ("cracked edges, tension", lambda r: f"{int(r.history['cracks_tensile'][-1])}"),
            ("cracked edges, shear", lambda r: f"{int(r.history['cracks_shear'][-1])}"),
            ("largest fragment area [m^2]", lambda r: f"{r.history['largest_fragment_area'][-1]:.3f}"),
            ("external work [J/m]", lambda r: f"{r.history['external_work'][-1]:.1f}"),
            ("friction dissipation [J/m]", lambda r: f"{r.history['friction_energy'][-1]:.1f}"),
            ("viscoplastic dissipation [J/m]", lambda r: f"{r.history['viscoplastic_energy'][-1]:.1f}"),
            ("damping dissipation [J/m]", lambda r: f"{r.history['damping_energy'][-1]:.1f}"),
            ("energy-balance error", lambda r: f"{100 * r.history['relative_energy_error'][-1]:.2f}%")]
    header = "| | " + " | ".join(r.label for r in runs) + " |\n|---|" + "---|" * len(runs) + "\n"
    return header + "".join(f"| {name} | " + " | ".join(value(r) for r in runs) + " |\n" for name, value in rows)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh-size", type=float, default=0.05)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--end-time", type=float, default=0.12)
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "study")
    args = parser.parse_args(argv)
    overrides = [f"mesh.size={args.mesh_size}", f"meta.seed={args.seed}", f"solver.end_time={args.end_time}"]
    args.out.mkdir(parents=True, exist_ok=True)
    run_dirs, messages, renders = [], [], []
    for label, deck_path in CASES:
        run_dir = args.out / "runs" / deck_path.stem
        print(f"running {deck_path.name} ({label}) ...", flush=True)
        messages.append(run_case(deck_path, run_dir, overrides))
        run_dirs.append(run_dir)
        renders.append(render_frame(run_dir, field="fragment", frame="last",
                                    out=args.out / f"fragments_{deck_path.stem}.png"))
    labels = [label for label, _ in CASES]
    runs = [RunData(run_dir, label) for run_dir, label in zip(run_dirs, labels)]
    titles = [f"{run.label}: t = {run.history['time'][-1]:.4g} s, {int(run.history['fragments'][-1])} fragments"
              for run in runs]
    side_by_side(renders, titles, args.out / "fragments_side_by_side.png")
    figures = plot_runs(run_dirs, out=args.out, labels=labels)
    figures.append(misfit_histogram(runs, args.out / "misfit.png"))
    lines = [
        "# Brittle versus brittle-viscoplastic indentation (paper Figs 3 and 4)",
        "",
        f"Generated by `python3 docs/study/make_study.py --mesh-size {args.mesh_size} --seed {args.seed} "
        f"--end-time {args.end_time}` from `cases/indentation.toml` and `cases/indentation-viscoplastic.toml` "
        f"(same mesh and seed; fragdem {runs[0].summary['fragdem_version']}).",
        "",
    ]
    for run, message in zip(runs, messages):
        if message:
            # name the run directory relative to the study, not by where it was generated
            message = message.replace(str(args.out.resolve()), ".").replace(str(args.out), ".")
            lines += [f"**{run.label} stopped early**: {message}", ""]
    lines += ["![fragments](fragments_side_by_side.png)", "", final_table(runs), ""]
    lines += [f"![{path.stem}]({path.name})" for path in figures]
    (args.out / "study.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    (args.out / "study.json").write_text(json.dumps(
        {"mesh_size": args.mesh_size, "seed": args.seed, "end_time": args.end_time,
         "runs": {run.label: run.summary for run in runs}}, indent=2) + "\n", encoding="utf-8")
    print(f"wrote {args.out / 'study.md'}")


if __name__ == "__main__":
    main()
