"""Time the elastic step of whichever fragdem is on the path, for comparing two versions.

Check the other version out beside this one and run this script alternately with each on
the path (PYTHONPATH), a fresh process each time, on one thread so the machine's other load
moves the figures least:

    NUMBA_NUM_THREADS=1 PYTHONPATH=. python3 bench/bench_step_versions.py --label new
    NUMBA_NUM_THREADS=1 PYTHONPATH=../old python3 bench/bench_step_versions.py --label old

Builds cases/indentation-elastic.toml at --mesh-size (0.069 m: 20,184 elements), compiles or
loads the step (``Solver.warm_up``), marches 50 steps, then times --batches batches of --steps
steps and prints the median wall time per step. Only the Solver's public ``advance`` is used,
so any version with it can be timed.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from fragdem.deck import load_deck
from fragdem.model import build_model
from fragdem.solver import Solver

CASE = Path(__file__).resolve().parents[1] / "cases" / "indentation-elastic.toml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--label", default="this version")
    parser.add_argument("--mesh-size", type=float, default=0.069)
    parser.add_argument("--batches", type=int, default=7)
    parser.add_argument("--steps", type=int, default=200)
    args = parser.parse_args()
    deck = load_deck(CASE, [f"mesh.size={args.mesh_size}"])
    model = build_model(deck, deck_path=CASE)
    solver = Solver(model)
    solver.warm_up()
    solver.advance(50)
    times = []
    for _ in range(args.batches):
        started = time.perf_counter()
        solver.advance(args.steps)
        times.append((time.perf_counter() - started) / args.steps * 1e3)
    print(f"{args.label}: {model.n_elements} elements, median {statistics.median(times):.3f} ms per step "
          f"over {args.batches} batches of {args.steps} steps")


if __name__ == "__main__":
    main()
