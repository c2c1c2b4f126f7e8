"""Cost of crack insertion against mesh size: the Fig. 3 case's first stretch on several meshes.

Runs cases/indentation.toml (or --deck) to --end-time on each mesh size of --sizes and prints
elements, steps, insertions (one per step that cracked elements, all its cracks at once) and
the cracks each put in on average, the
mean wall time per insertion (``Solver.stage_time["insertion"]`` over ``Solver.insertions``)
with its parts (contact lists, insertion energy), the compiled loop's time per step, and each
mesh's time per insertion over the first mesh's, measured in the same run. The peak resident
memory of the process is printed at the end (it is the largest mesh's).

    python3 bench/bench_insertion_scaling.py [--sizes 0.1,0.05,0.025] [--end-time 0.012]
    python3 bench/bench_insertion_scaling.py --deck cases/file-mesh.toml --sizes "" --end-time 0.02

``--sizes ""`` runs the deck's own mesh (a mesh file has no mesh.size to set).
"""

from __future__ import annotations

import argparse
import resource
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_indentation import CASE  # noqa: E402

from fragdem.deck import load_deck  # noqa: E402
from fragdem.model import build_model  # noqa: E402
from fragdem.solver import Solver  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--deck", type=Path, default=CASE)
    parser.add_argument("--sizes", default="0.1,0.05,0.025")
    parser.add_argument("--end-time", type=float, default=0.012)
    args = parser.parse_args()
    print(f"{args.deck.name} to {args.end_time} s")
    print(f"{'size [m]':>8} {'elements':>9} {'steps':>6} {'insertions':>10} {'cracks/ins':>10} {'ms/insert':>9} "
          f"{'lists':>6} {'energy':>6} {'ms/step':>8} {'wall [s]':>8} {'vs first':>8}")
    first = None
    sizes = [float(s) for s in args.sizes.split(",") if s.strip()] or [None]
    for size in sizes:
        overrides = [f"solver.end_time={args.end_time}"] + ([f"mesh.size={size}"] if size is not None else [])
        deck = load_deck(args.deck, overrides)
        solver = Solver(build_model(deck, deck_path=args.deck))
        solver.warm_up()
        start = time.perf_counter()
        solver.advance(solver.model.n_steps)
        wall = time.perf_counter() - start
        spent, count = solver.stage_time, max(solver.insertions, 1)
        per_insertion = spent["insertion"] / count * 1e3
        first = per_insertion if first is None else first
        print(f"{size if size is not None else 'deck':>8} {solver.model.n_elements:>9} {solver.model.n_steps:>6} {solver.insertions:>10} "
              f"{solver.crack_count / count:>10.2f} {per_insertion:>9.2f} {spent['lists'] / count * 1e3:>6.2f} {spent['energy'] / count * 1e3:>6.2f} "
              f"{spent['step'] / solver.model.n_steps * 1e3:>8.2f} {wall:>8.1f} {per_insertion / first:>8.2f}")
    print(f"peak resident memory: {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB")


if __name__ == "__main__":
    main()
