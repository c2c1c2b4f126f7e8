"""Regenerate the mesh-objectivity study: the Fig. 3 indentation, the paper's scheme against cohesive cracks, on three meshes.

Runs cases/indentation.toml (the paper's scheme: a crack releases its stress at once) and
cases/indentation-cohesive.toml (the same case with a fracture energy on every crack) at each
mesh size, with the same seed and end time, and writes study.md with every figure and number
read from the runs' own outputs:

- the indenter force against its travel, per scheme, one curve per mesh;
- peak force, crack length, dissipated energies and fragment counts against the mesh size;
- the fragment-size distributions of the last frame (area fraction finer than a size);
- a table of the final values, and the changes between the two finest meshes.

Crack length is the cracked edges of the last frame's cracks file summed at their current
length; with cohesive cracks, the fully softened ones (damage 1, which bound fragments) are
summed apart as well.

    python3 docs/study/mesh-objectivity/make_study.py [--sizes 0.1 0.05 0.025] [--seed 1]
        [--end-time 0.12] [--frames 12] [--out docs/study/mesh-objectivity] [--reuse]

The runs go to OUT/runs/<scheme>-<size>. ``--reuse`` keeps a run directory that finished from
the same resolved deck instead of running it again. A run that stops early is kept and
compared at the time it reached; study.md says so.
"""

from __future__ import annotations

import argparse
import json
import tomllib
from pathlib import Path

import numpy as np

from fragdem.deck import load_deck
from fragdem.deck.resolve import resolved_deck_dict
from fragdem.model import build_model
from fragdem.plot import RunData, area_fraction_finer
from fragdem.run import RunError, execute

ROOT = Path(__file__).resolve().parents[3]
SCHEMES = (("paper", "the paper's scheme", ROOT / "cases" / "indentation.toml"),
           ("cohesive", "cohesive cracks", ROOT / "cases" / "indentation-cohesive.toml"))
TARGETS = {"peak_force": 0.05, "fracture_energy": 0.10}
"""Largest relative change between the two finest meshes that counts as converged, per measure."""


def overrides_for(size: float, args) -> list[str]:
    return [f"mesh.size={size} m", f"meta.seed={args.seed}", f"solver.end_time={args.end_time} s",
            f"output.frames={args.frames}"]


def finished_from(run_dir: Path, deck) -> bool:
    """Whether ``run_dir`` holds a finished run of exactly ``deck`` (its resolved form)."""
    try:
        summary = json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
        resolved = tomllib.loads((run_dir / "deck.resolved.toml").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return summary.get("status") == "finished" and resolved == json.loads(json.dumps(resolved_deck_dict(deck)))


def run_case(deck_path: Path, run_dir: Path, overrides: list[str], reuse: bool) -> str:
    """Run one case (or keep it, with ``reuse``); return its status message ('' when it finished)."""
    deck = load_deck(deck_path, overrides)
    if reuse and finished_from(run_dir, deck):
        print(f"  reusing {run_dir}", flush=True)
        return ""
    model = build_model(deck, deck_path=deck_path)
    try:
        execute(deck, model, run_dir, overwrite=True, quiet=True)
    except RunError as error:
        return "; ".join(error.errors)
    return ""


def crack_lengths(run_dir: Path, cracked_edges: int) -> tuple[float, float]:
    """(all cracked edges, the fully softened ones) summed at their current length [m], from the
    last frame's cracks file; the second is the first for a run without cohesive cracks."""
    import meshio

    if cracked_edges == 0:          # an empty cracks file, which meshio does not read
        return 0.0, 0.0
    cracks = meshio.read(sorted((run_dir / "cracks").glob("*.vtu"))[-1])
    x = cracks.points[:, :2] + cracks.point_data["displacement"][:, :2]
    lines = cracks.cells_dict.get("line", np.zeros((0, 2), np.int64))
    length = np.linalg.norm(x[lines[:, 1]] - x[lines[:, 0]], axis=1)
    damage = cracks.cell_data_dict.get("damage", {}).get("line")
    separated = length if damage is None else length[np.asarray(damage) >= 1.0]
    return float(length.sum()), float(separated.sum())


def measures(run: RunData) -> dict:
    """What the study compares, from the run's files."""
    h = run.history
    cracked_edges = int(h["cracks_tensile"][-1] + h["cracks_shear"][-1])
    total, separated = crack_lengths(run.run_dir, cracked_edges)
    return {"time": float(h["time"][-1]), "status": run.summary["status"],
            "peak_force": float(h["indenter_force"].max()), "fragments": int(h["fragments"][-1]),
            "cracked_edges": cracked_edges,
            "crack_length": total, "separated_crack_length": separated,
            "fracture_energy": float(h["fracture_energy"][-1]) if "fracture_energy" in h else 0.0,
            "friction_energy": float(h["friction_energy"][-1]), "damping_energy": float(h["damping_energy"][-1]),
            "external_work": float(h["external_work"][-1]),
            "largest_error": float(np.max(h["relative_energy_error"])),
            "final_error": float(h["relative_energy_error"][-1]),
            "elements": run.summary.get("n_elements"), "wall_time": run.summary.get("wall_time_s")}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def force_figure(plt, runs: dict, sizes: list[float]):
    fig, axes = plt.subplots(1, len(SCHEMES), figsize=(6 * len(SCHEMES), 4), layout="constrained", sharey=True)
    for ax, (key, title, _) in zip(axes, SCHEMES):
        for size in sizes:
            h = runs[key, size].history
            ax.plot(1e3 * h["indenter_displacement"], 1e-6 * h["indenter_force"], lw=1.0, label=f"h = {size:g} m")
        ax.set_title(title)
        ax.set_xlabel("indenter travel [mm]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("indenter force [MN/m]")
    return fig


CONVERGENCE_PANELS = (("peak_force", 1e-6, "peak indenter force [MN/m]"),
                      ("crack_length", 1.0, "crack length [m]"),
                      ("fracture_energy", 1e-3, "fracture energy [kJ/m]"),
                      ("fragments", 1.0, "fragments"))


def convergence_figure(plt, table: dict, sizes: list[float]):
    fig, axes = plt.subplots(1, len(CONVERGENCE_PANELS), figsize=(4.2 * len(CONVERGENCE_PANELS), 3.6),
                             layout="constrained")
    for ax, (name, scale, label) in zip(axes, CONVERGENCE_PANELS):
        for (key, title, _), colour in zip(SCHEMES, ("C0", "C1")):
            if name == "fracture_energy" and key == "paper":
                continue                  # the paper's cracks dissipate nothing
            ax.plot(sizes, [scale * table[key][size][name] for size in sizes], "o-", color=colour, label=title)
        if name == "crack_length":
            ax.plot(sizes, [table["cohesive"][size]["separated_crack_length"] for size in sizes], "s--",
                    color="C2", label="cohesive, fully softened")
        if name == "fragments":
            ax.set_yscale("log")
        ax.set_xscale("log")
        ax.set_xlabel("mesh size h [m]")
        ax.set_title(label, fontsize=10)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    return fig


def fragment_size_figure(plt, runs: dict, sizes: list[float]):
    fig, axes = plt.subplots(1, len(SCHEMES), figsize=(6 * len(SCHEMES), 4), layout="constrained", sharey=True)
    for ax, (key, title, _) in zip(axes, SCHEMES):
        for size in sizes:
            _, area, size_of = runs[key, size].last_fragments()
            d = np.logspace(np.log10(max(size_of.min(), 1e-4)), np.log10(size_of.max()), 200)
            ax.plot(d, area_fraction_finer(area, size_of, d), lw=1.2, label=f"h = {size:g} m")
        ax.set_xscale("log")
        ax.set_title(title)
        ax.set_xlabel("fragment size sqrt(A) [m]")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    axes[0].set_ylabel("area fraction finer")
    return fig


ROWS = (("time reached [s]", lambda m: f"{m['time']:.4g}"),
        ("status", lambda m: m["status"]),
        ("peak indenter force [MN/m]", lambda m: f"{1e-6 * m['peak_force']:.3f}"),
        ("fragments", lambda m: f"{m['fragments']}"),
        ("cracked edges", lambda m: f"{m['cracked_edges']}"),
        ("crack length [m]", lambda m: f"{m['crack_length']:.1f}"),
        ("of it fully softened [m]", lambda m: f"{m['separated_crack_length']:.1f}"),
        ("fracture energy [J/m]", lambda m: f"{m['fracture_energy']:.1f}"),
        ("friction dissipation [J/m]", lambda m: f"{m['friction_energy']:.1f}"),
        ("damping dissipation [J/m]", lambda m: f"{m['damping_energy']:.1f}"),
        ("elements", lambda m: f"{m['elements']}"),
        ("external work [J/m]", lambda m: f"{m['external_work']:.1f}"),
        ("energy error, largest / final", lambda m: f"{100 * m['largest_error']:.2f}% / {100 * m['final_error']:.2f}%"),
        ("wall time [s]", lambda m: f"{m['wall_time']:.0f}" if isinstance(m["wall_time"], (int, float)) else "-"))


def final_table(table: dict, sizes: list[float]) -> str:
    columns = [(key, size) for key, _, _ in SCHEMES for size in sizes]
    titles = {key: title for key, title, _ in SCHEMES}
    header = ("| | " + " | ".join(f"{titles[key]}, h = {size:g} m" for key, size in columns) + " |\n|---|"
              + "---|" * len(columns) + "\n")
    return header + "".join(f"| {name} | " + " | ".join(value(table[key][size]) for key, size in columns) + " |\n"
                            for name, value in ROWS)


def change(table: dict, key: str, name: str, coarse: float, fine: float) -> float:
    """Relative change of ``name`` from mesh ``coarse`` to ``fine``, against the fine value."""
    a, b = table[key][coarse][name], table[key][fine][name]
    return abs(b - a) / abs(b) if b else float("inf")


def convergence_lines(table: dict, sizes: list[float]) -> list[str]:
    coarse, fine = sizes[-2], sizes[-1]
    lines = [f"Changes from h = {coarse:g} m to h = {fine:g} m (relative to the finer):", "",
             "| measure | the paper's scheme | cohesive cracks | target (cohesive) |", "|---|---|---|---|"]
    for name, label in (("peak_force", "peak force"), ("fracture_energy", "fracture energy"),
                        ("crack_length", "crack length"), ("separated_crack_length", "fully softened crack length"),
                        ("fragments", "fragments")):
        paper = "-" if name == "fracture_energy" else f"{100 * change(table, 'paper', name, coarse, fine):.1f}%"
        cohesive = change(table, "cohesive", name, coarse, fine)
        target = TARGETS.get(name)
        verdict = "-" if target is None else (f"{100 * target:.0f}%: " + ("met" if cohesive <= target else "not met"))
        lines.append(f"| {label} | {paper} | {100 * cohesive:.1f}% | {verdict} |")
    return lines + [""]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=float, nargs="+", default=[0.1, 0.05, 0.025])
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--end-time", type=float, default=0.12)
    parser.add_argument("--frames", type=int, default=12)
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "study" / "mesh-objectivity")
    parser.add_argument("--reuse", action="store_true")
    args = parser.parse_args(argv)
    sizes = sorted(args.sizes, reverse=True)
    if len(sizes) < 2:
        parser.error("give at least two mesh sizes")
    args.out.mkdir(parents=True, exist_ok=True)
    runs, messages = {}, {}
    for key, title, deck_path in SCHEMES:
        for size in sizes:
            run_dir = args.out / "runs" / f"{key}-{size:g}"
            print(f"{title}, h = {size:g} m ...", flush=True)
            messages[key, size] = run_case(deck_path, run_dir, overrides_for(size, args), args.reuse)
            runs[key, size] = RunData(run_dir, f"{title}, h = {size:g} m")
    table = {key: {size: measures(runs[key, size]) for size in sizes} for key, _, _ in SCHEMES}
    plt = _pyplot()
    figures = []
    for name, make in (("force_travel", lambda: force_figure(plt, runs, sizes)),
                       ("convergence", lambda: convergence_figure(plt, table, sizes)),
                       ("fragment_sizes", lambda: fragment_size_figure(plt, runs, sizes))):
        fig = make()
        fig.savefig(args.out / f"{name}.png", dpi=120)
        plt.close(fig)
        figures.append(name)
    version = runs[SCHEMES[0][0], sizes[0]].summary["fragdem_version"]
    command = (f"python3 docs/study/mesh-objectivity/make_study.py --sizes {' '.join(f'{s:g}' for s in sizes)} "
               f"--seed {args.seed} --end-time {args.end_time:g} --frames {args.frames}")
    lines = ["# Mesh objectivity: the paper's scheme against cohesive cracks", "",
             f"Generated by `{command}` from `cases/indentation.toml` and `cases/indentation-cohesive.toml` "
             f"(fragdem {version}).", ""]
    for (key, size), message in messages.items():
        if message:
            message = message.replace(str(args.out.resolve()), ".").replace(str(args.out), ".")
            lines += [f"**{key}, h = {size:g} m stopped early**: {message}", ""]
    lines += convergence_lines(table, sizes)
    lines += [f"![{name}]({name}.png)" for name in figures] + ["", final_table(table, sizes)]
    (args.out / "study.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    (args.out / "study.json").write_text(json.dumps(
        {"sizes": sizes, "seed": args.seed, "end_time": args.end_time,
         "measures": {key: {f"{size:g}": table[key][size] for size in sizes} for key, _, _ in SCHEMES}},
        indent=2) + "\n", encoding="utf-8")
    print(f"wrote {args.out / 'study.md'}")


if __name__ == "__main__":
    main()
