"""Throughput of the elastic indentation step: element-steps per second.

Runs the step of cases/indentation-elastic.toml (frictional indenter contact, stiffness
damping) at three mesh sizes, on 1 thread and on all threads, and prints the median of
several repeats of each. Ratios are measured in the same run, so a noisy machine affects
numerator and denominator alike.

    python bench/bench_elastic.py [--repeats 5] [--seconds 1.0]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numba

from fragdem.deck import load_deck
from fragdem.model import build_model
from fragdem.solver import Solver

CASE = Path(__file__).resolve().parents[1] / "cases" / "indentation-elastic.toml"
SIZES = {"20k": 0.069, "80k": 0.0346, "300k": 0.0179}   # crossed mesh sizes [m] on 12 m x 2 m


def measure(solver: Solver, n_elements: int, seconds: float, repeats: int) -> float:
    """Median element-steps per second over ``repeats`` timed batches of about ``seconds``."""
    t0 = time.perf_counter()
    solver.advance(5)
    per_step = (time.perf_counter() - t0) / 5
    batch = max(5, int(seconds / per_step))
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        solver.advance(batch)
        rates.append(n_elements * batch / (time.perf_counter() - t0))
    return statistics.median(rates)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=1.0)
    args = parser.parse_args()
    all_threads = numba.config.NUMBA_NUM_THREADS
    print(f"elastic indentation step, crossed mesh; medians of {args.repeats} batches; "
          f"threads: 1 and {all_threads}")
    print(f"{'mesh':>6} {'size [m]':>9} {'elements':>9} {'1 thread':>16} {f'{all_threads} threads':>16} {'speed-up':>9}")
    for label, size in SIZES.items():
        deck = load_deck(CASE, [f"mesh.size={size}"])
        model = build_model(deck, deck_path=CASE)
        solver = Solver(model)
        solver.warm_up()
        rates = {}
        for threads in (1, all_threads):
            numba.set_num_threads(threads)
            rates[threads] = measure(solver, model.n_elements, args.seconds, args.repeats)
        print(f"{label:>6} {size:>9.4f} {model.n_elements:>9d} {rates[1] / 1e6:>12.2f} M/s "
              f"{rates[all_threads] / 1e6:>12.2f} M/s {rates[all_threads] / rates[1]:>8.2f}x")


if __name__ == "__main__":
    main()
