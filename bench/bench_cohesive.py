"""What cohesive cracks cost: the Fig. 3 case with the paper's scheme against the same case with
cohesive cracks, on the same mesh to the same time, in one process.

Runs cases/indentation.toml and cases/indentation-cohesive.toml (or --decks) --repeats times in
the order paper, cohesive, cohesive, paper, ... (so a drift of the machine's load weighs on
both alike) and prints, per run, the wall time of the march (compilation excluded), steps
(the cohesive law's stiffness shortens the stable step), element-steps per second,
insertions, the time in crack insertion, cracked edges and, for the cohesive run, the cracks
fully softened; then the median wall time of each and their ratio, and the ratio of each
pair run back to back.

    python3 bench/bench_cohesive.py [--mesh-size 0.1] [--end-time 0.03] [--repeats 3]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from fragdem.deck import load_deck
from fragdem.model import build_model
from fragdem.solver import Solver

CASES = Path(__file__).resolve().parents[1] / "cases"
DECKS = (("paper", CASES / "indentation.toml"), ("cohesive", CASES / "indentation-cohesive.toml"))
WARM_MESH_SIZE = 0.4
"""Mesh [m] of the untimed runs that load the compiled functions first: coarse enough to take
seconds, and it cracks and softens."""


def compiled_solver(deck_path: Path, args) -> Solver:
    deck = load_deck(deck_path, [f"mesh.size={args.mesh_size}", f"solver.end_time={args.end_time}"])
    solver = Solver(build_model(deck, deck_path=deck_path))
    solver.warm_up()
    return solver


def timed_run(deck_path: Path, args) -> dict:
    """One whole march of the deck; what it took and did."""
    solver = compiled_solver(deck_path, args)
    model = solver.model
    start = time.perf_counter()
    solver.advance(model.n_steps)
    elapsed = time.perf_counter() - start
    cohesive = solver.cohesive
    return {"time": elapsed, "steps": model.n_steps, "rate": model.n_elements * model.n_steps / elapsed,
            "insertions": solver.insertions, "insertion_time": solver.stage_time["insertion"],
            "cracked": solver.crack_count, "softened": cohesive.count - cohesive.live_count,
            "elements": model.n_elements}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh-size", type=float, default=0.1)
    parser.add_argument("--end-time", type=float, default=0.03)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    # load every compiled function both paths use (insertion's, softening's) outside the timings
    warm = argparse.Namespace(mesh_size=WARM_MESH_SIZE, end_time=args.end_time)
    for _, deck_path in DECKS:
        timed_run(deck_path, warm)
    order = [DECKS[(k + k // 2) % 2] for k in range(2 * args.repeats)]      # paper, cohesive, cohesive, paper, ...
    times = {name: [] for name, _ in DECKS}
    pairs = []
    print(f"mesh {args.mesh_size} m to {args.end_time} s, {args.repeats} repeats")
    print(f"{'run':>8} {'wall [s]':>9} {'steps':>6} {'M el-steps/s':>12} {'insertions':>10} {'insert [s]':>10} "
          f"{'cracked':>8} {'softened':>8}")
    for k, (name, deck_path) in enumerate(order):
        result = timed_run(deck_path, args)
        times[name].append(result["time"])
        print(f"{name:>8} {result['time']:>9.2f} {result['steps']:>6} {result['rate'] / 1e6:>12.2f} "
              f"{result['insertions']:>10} {result['insertion_time']:>10.2f} {result['cracked']:>8} "
              f"{result['softened'] if name == 'cohesive' else '-':>8}")
        if k % 2 == 1:
            pairs.append(times["cohesive"][-1] / times["paper"][-1])
    paper, cohesive = statistics.median(times["paper"]), statistics.median(times["cohesive"])
    print(f"median wall time: paper {paper:.2f} s, cohesive {cohesive:.2f} s; cohesive / paper = {cohesive / paper:.3f}")
    print("pairs run back to back, cohesive / paper: " + ", ".join(f"{ratio:.3f}" for ratio in pairs))


if __name__ == "__main__":
    main()
