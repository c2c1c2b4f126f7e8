"""Throughput of the brittle indentation case as it fragments, and where the time goes.

Runs cases/indentation.toml (or --deck) to --end-time and prints, for each tenth of the run:
element-steps per second over the tenth's wall time, fragments and boundary rows at its
end, the insertions (one per step that cracked elements, all its cracks at once) and the
mean wall time per insertion, and the shares of the tenth's wall time spent in the compiled
step loop, in crack insertion (with its contact lists and insertion energy) and in contact.

The stage times are the solver's own (``Solver.stage_time``, ``Solver.insertions``). The
contact share of the loop is the median time of one call of the contact dispatch
(``fragdem.contact.dispatch.contact_forces``, the function the step calls, on copies of the
histories) at the tenth's end over the loop's mean time per step in the tenth; the
``contact`` column adds the candidate rebuilds, the list upkeep and the insertion energies
(contact work done between steps) to that share of the loop time.

``--compare`` then times the elastic step on the same mesh in the same process (the deck
with ``fracture.scheme = "elastic"``, the same number of steps in batches, median) and prints
the fragmenting run's element-steps per second over the whole run against it.

    python3 bench/bench_indentation.py [--mesh-size 0.1] [--end-time 0.006] [--compare]

The defaults are a quick look (6 ms on the 0.1 m mesh); the whole Fig. 3 case is
``--mesh-size 0.05 --end-time 0.12`` (a few minutes on 2 cores).
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

from fragdem.contact.dispatch import contact_forces
from fragdem.deck import load_deck
from fragdem.kernels.enumerations import N_SCALARS, TRAVEL
from fragdem.model import build_model
from fragdem.solver import Solver

CASE = Path(__file__).resolve().parents[1] / "cases" / "indentation.toml"
CALL_REPEATS = 7
"""Calls of the contact dispatch timed at the end of each tenth (their median is used)."""
ELASTIC_BATCHES = 5
"""Batches of the elastic step timed by --compare (their median is used)."""


def contact_call_time(solver: Solver, repeats: int = CALL_REPEATS) -> float:
    """Median wall time [s] of one call of the contact dispatch on the solver's current state
    (on copies of the history arrays, so the state is untouched)."""
    s, lists = solver.state, solver.contact
    n = s.n_nodes
    x, travel = s.x[:n], float(s.scalars[TRAVEL])
    times = []
    for _ in range(repeats):
        contact = lists.bundle()
        contact = contact._replace(indenter_shear=contact.indenter_shear.copy(), slot_face=contact.slot_face.copy(),
                                   slot_spring=contact.slot_spring.copy(), platen_shear=contact.platen_shear.copy())
        force, scalars = np.zeros((n, 2)), np.zeros(N_SCALARS)
        start = time.perf_counter()
        contact_forces(x, travel, contact, lists.law, solver.loading, force, scalars, np.empty(4),
                       s.platen_state.copy())
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def case_parser(description: str, mesh_size: float, end_time: float) -> argparse.ArgumentParser:
    """The benches' options for the case they run: --deck, --mesh-size [m], --end-time [s]."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--deck", type=Path, default=CASE)
    parser.add_argument("--mesh-size", type=float, default=mesh_size)
    parser.add_argument("--end-time", type=float, default=end_time)
    return parser


def case_solver(args, *overrides: str) -> Solver:
    """A compiled solver of the deck with the mesh size and end time of ``args``
    (``case_parser``) and the deck ``overrides``."""
    deck = load_deck(args.deck, [f"mesh.size={args.mesh_size}", f"solver.end_time={args.end_time}", *overrides])
    solver = Solver(build_model(deck))
    solver.warm_up()
    return solver


def elastic_rate(args, steps: int) -> float:
    """Median element-steps per second of the elastic step on the same mesh, ``steps`` steps
    in ELASTIC_BATCHES batches."""
    solver = case_solver(args, 'fracture.scheme="elastic"')
    batch = max(1, steps // ELASTIC_BATCHES)
    rates = []
    for _ in range(ELASTIC_BATCHES):
        start = time.perf_counter()
        solver.advance(batch)
        rates.append(solver.model.n_elements * batch / (time.perf_counter() - start))
    return statistics.median(rates)


def main() -> None:
    parser = case_parser(__doc__.splitlines()[0], 0.1, 0.006)
    parser.add_argument("--compare", action="store_true", help="time the elastic step on the same mesh too")
    args = parser.parse_args()
    solver = case_solver(args)
    model = solver.model
    contact_call_time(solver, 1)            # compile the dispatch outside the timings
    tenth = max(1, model.n_steps // 10)
    print(f"{args.deck.name}: {model.n_elements} elements, {model.n_steps} steps to {args.end_time} s, "
          f"mesh {args.mesh_size} m")
    print(f"{'tenth':>5} {'t [ms]':>7} {'fragments':>9} {'boundary':>8} {'M el-steps/s':>12} {'insertions':>10} "
          f"{'ms/insert':>9} {'loop':>6} {'insert':>6} {'contact':>7} {'in loop':>7}")
    total_steps, total_time, total_insertions, total_insertion_time = 0, 0.0, 0, 0.0
    for part in range(10):
        steps = tenth if part < 9 else model.n_steps - 9 * tenth
        before, inserted = dict(solver.stage_time), solver.insertions
        start = time.perf_counter()
        solver.advance(steps)
        elapsed = time.perf_counter() - start
        spent = {name: solver.stage_time[name] - before[name] for name in before}
        insertions = solver.insertions - inserted
        in_loop = min(1.0, contact_call_time(solver) / (spent["step"] / max(steps, 1)))
        contact = in_loop * spent["step"] + spent["rebuild"] + spent["lists"] + spent["energy"]
        per_insertion = spent["insertion"] / insertions * 1e3 if insertions else float("nan")
        total_steps += steps
        total_time += elapsed
        total_insertions += insertions
        total_insertion_time += spent["insertion"]
        print(f"{part + 1:>5} {solver.state.step * model.dt * 1e3:>7.2f} {solver.n_fragments:>9} "
              f"{solver.contact.boundary_nodes.size:>8} {model.n_elements * steps / elapsed / 1e6:>12.2f} "
              f"{insertions:>10} {per_insertion:>9.2f} {spent['step'] / elapsed:>6.0%} "
              f"{spent['insertion'] / elapsed:>6.0%} {contact / elapsed:>7.0%} {in_loop:>7.0%}")
    rate = model.n_elements * total_steps / total_time
    per_insertion = total_insertion_time / total_insertions * 1e3 if total_insertions else float("nan")
    print(f"whole run: {total_time:.1f} s, {rate / 1e6:.2f} M element-steps/s, {total_insertions} insertions, "
          f"{per_insertion:.2f} ms per insertion")
    if args.compare:
        elastic = elastic_rate(args, min(total_steps, 2000))
        print(f"elastic step on the same mesh: {elastic / 1e6:.2f} M element-steps/s; "
              f"fragmenting run / elastic step = {rate / elastic:.2f}")


if __name__ == "__main__":
    main()
