"""Throughput of the brittle indentation case as it fragments, and the share of contact.

Runs cases/indentation.toml (or --deck) to --end-time and prints, for each tenth of the run,
element-steps per second, the number of fragments and boundary nodes, and the share of step
time spent in body-to-body contact, measured by re-running the same steps from a copy of
the state with that contact switched off (same topology, so the difference is the contact
kernels' cost).

    python3 bench/bench_indentation.py [--mesh-size 0.1] [--end-time 0.006]

(The full Fig. 3 case does not yet run to 0.12 s: the energy check stops it between about 8
and 32 ms depending on the seed; see the README. The default end time stays below that. Once cracks form, every step that
inserts cracks rebuilds the incidence, faces and candidate lists in Python, and that, not
contact, dominates the step time.)
"""

from __future__ import annotations

import argparse
import copy
import time
from pathlib import Path

from fragdem.deck import load_deck
from fragdem.model import build_model
from fragdem.solver import Solver

CASE = Path(__file__).resolve().parents[1] / "cases" / "indentation.toml"


def timed(solver: Solver, steps: int) -> float:
    start = time.perf_counter()
    solver._advance(steps)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--deck", type=Path, default=CASE)
    parser.add_argument("--mesh-size", type=float, default=0.1)
    parser.add_argument("--end-time", type=float, default=0.006)
    args = parser.parse_args()
    deck = load_deck(args.deck, [f"mesh.size={args.mesh_size}", f"solver.end_time={args.end_time}"])
    model = build_model(deck)
    solver = Solver(model)
    solver.warm_up()
    tenth = max(1, model.n_steps // 10)
    print(f"{args.deck.name}: {model.n_elements} elements, {model.n_steps} steps to {args.end_time} s")
    print(f"{'tenth':>5} {'t [ms]':>7} {'fragments':>9} {'boundary':>8} {'M el-steps/s':>12} {'contact share':>13}")
    for part in range(10):
        probe = copy.deepcopy(solver)
        elapsed = timed(solver, tenth)
        share = float("nan")
        if probe.face_contact_on:
            probe.face_contact_on = False
            without = timed(probe, tenth)
            share = max(0.0, 1.0 - without / elapsed)
        share_text = "-" if share != share else f"{share:.0%}"
        print(f"{part + 1:>5} {solver.state.step * model.dt * 1e3:>7.2f} {solver.n_fragments:>9} "
              f"{solver.state.boundary_nodes.size:>8} {model.n_elements * tenth / elapsed / 1e6:>12.2f} "
              f"{share_text:>13}")


if __name__ == "__main__":
    main()
