"""Throughput of the brittle indentation case as it fragments, and where the time goes.

Runs cases/indentation.toml (or --deck) to --end-time and prints, for each tenth of the run,
element-steps per second, the number of fragments and boundary nodes, and the shares of the
tenth's wall time spent in the compiled step loop, in crack insertion with its rebuilds
(node incidence, contact faces, candidate lists; Python and numba), in building the contact
candidate lists with their entered-body plan (after insertions and on the Verlet rule; part
of the other two), and in contact. The contact share is measured in the same run: the
contact kernels (body-to-body and indenter) are timed on the state at the end of the tenth
(median of 5 calls) and multiplied by the tenth's steps, plus the list builds (contact work
done between steps).

    python3 bench/bench_indentation.py [--mesh-size 0.1] [--end-time 0.006]

The defaults are a quick look (6 ms on the 0.1 m mesh); the whole Fig. 3 case is
``--mesh-size 0.05 --end-time 0.12`` (a few minutes on 2 cores).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from fragdem.deck import load_deck
from fragdem.model import build_model
from fragdem.solver import Solver

CASE = Path(__file__).resolve().parents[1] / "cases" / "indentation.toml"


def contact_call_time(solver: Solver, repeats: int = 5) -> float:
    """Median wall time [s] of one call of the contact kernels on the solver's current state
    (on copies of the history arrays, so the state is untouched)."""
    from fragdem.contact.indenter import indenter_contact
    from fragdem.contact.nearest import face_contact
    from fragdem.kernels.step import IND_BOTTOM, IND_HEIGHT, IND_XMAX, IND_XMIN
    from fragdem.state import TRAVEL

    s, m, c = solver.state, solver.model, solver.candidates
    n = s.n_nodes
    x, v = s.x[:n], s.v[:n]
    ind = solver.indenter
    box = np.array([ind[IND_XMIN], ind[IND_XMAX], ind[IND_BOTTOM] - s.scalars[TRAVEL], 0.0])
    box[3] = box[2] + ind[IND_HEIGHT]
    times = []
    for _ in range(repeats):
        force = np.zeros((n, 2))
        indenter_shear, slot_face, slot_spring = s.indenter_shear.copy(), s.slot_face.copy(), s.slot_spring.copy()
        start = time.perf_counter()
        indenter_contact(x, s.boundary_nodes, s.node_face_ptr, s.node_face_ids, s.faces, s.indenter_face_length,
                         box, m.normal_stiffness, m.shear_stiffness, m.friction, m.adhesion, indenter_shear, force)
        if solver.face_contact_on:
            face_contact(x, s.faces, s.face_body, s.boundary_nodes, s.node_face_ptr, s.node_face_ids, s.face_length,
                         c.ptr, c.face_ids, *c.plan, m.normal_stiffness, m.shear_stiffness, m.friction, m.adhesion,
                         m.contact_depth_limit, slot_face, slot_spring, force, solver.contact_lane_force,
                         solver.contact_quantum)
        times.append(time.perf_counter() - start)
    return float(np.median(times))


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
    # time the compiled loop and the insertions separately, wrapping the solver's two calls
    spent = {"loop": 0.0, "insert": 0.0, "lists": 0.0}
    for name, method in (("loop", solver._call_advance), ("insert", solver._insert_failures),
                         ("lists", solver.candidates.build)):
        def wrapped(*a, _method=method, _name=name):
            start = time.perf_counter()
            try:
                return _method(*a)
            finally:
                spent[_name] += time.perf_counter() - start
        setattr(solver.candidates if name == "lists" else solver, method.__name__, wrapped)
    contact_call_time(solver)           # compile the kernels outside the timings
    tenth = max(1, model.n_steps // 10)
    print(f"{args.deck.name}: {model.n_elements} elements, {model.n_steps} steps to {args.end_time} s")
    print(f"{'tenth':>5} {'t [ms]':>7} {'fragments':>9} {'boundary':>8} {'M el-steps/s':>12} "
          f"{'loop':>6} {'insert':>6} {'lists':>6} {'contact':>7}")
    for part in range(10):
        spent["loop"] = spent["insert"] = spent["lists"] = 0.0
        start = time.perf_counter()
        solver._advance(tenth)
        elapsed = time.perf_counter() - start
        contact = contact_call_time(solver) * tenth + spent["lists"]
        print(f"{part + 1:>5} {solver.state.step * model.dt * 1e3:>7.2f} {solver.n_fragments:>9} "
              f"{solver.state.boundary_nodes.size:>8} {model.n_elements * tenth / elapsed / 1e6:>12.2f} "
              f"{spent['loop'] / elapsed:>6.0%} {spent['insert'] / elapsed:>6.0%} {spent['lists'] / elapsed:>6.0%} "
              f"{contact / elapsed:>7.0%}")


if __name__ == "__main__":
    main()
