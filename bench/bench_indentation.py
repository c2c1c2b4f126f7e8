"""Throughput of the brittle indentation case as it fragments, and where the time goes.

Runs cases/indentation.toml (or --deck) to --end-time and prints, for each tenth of the run,
element-steps per second, the number of fragments and boundary nodes, and the shares of the
tenth's wall time spent in the compiled step loop, in crack insertion with its rebuilds
(node incidence, contact faces, candidate lists; Python and numba), in building the contact
candidate lists with their entered-body plan (on the Verlet rule, and after insertions:
refreshing the rows near each one, with finding those rows; part of the other two), in
evaluating the contact energy before and after each insertion (which
books the change as insertion energy; part of the insertion), and in contact.

How the contact share is measured: at the end of each tenth, copies of the solver step on
in alternation from the state reached, one with contact between bodies and one without (the
indenter's contact kept), in pairs of batches of about BATCH_SECONDS (at most
MAX_BATCH_STEPS steps), each side about TIMED_SECONDS in all. The median times per step
(``step [ms]`` and ``bare``) and the median of the pairs' differences give the contact's
fraction of the compiled loop, ``in loop`` = median(with - without) / median(with). That
fraction of the tenth's loop time, plus its list builds and insertion energies (contact
work done between steps), over the tenth's wall time is the ``contact`` column. Timing the
contact kernel alone in a repeated call (``call``, median of 5, as a fraction of ``step
[ms]``), as this bench used to, can read well below the difference (by up to half in some
runs; in a quiet moment the two agree); the difference is what the run pays. Both are
printed.

    python3 bench/bench_indentation.py [--mesh-size 0.1] [--end-time 0.006]

The defaults are a quick look (6 ms on the 0.1 m mesh); the whole Fig. 3 case is
``--mesh-size 0.05 --end-time 0.12`` (a few minutes on 2 cores).
"""

from __future__ import annotations

import argparse
import copy
import time
from pathlib import Path

import numpy as np

from fragdem.deck import load_deck
from fragdem.model import build_model
from fragdem.solver import Solver

CASE = Path(__file__).resolve().parents[1] / "cases" / "indentation.toml"
# a timed batch lasts about BATCH_SECONDS (long enough to average over the machine's jitter)
# and at most MAX_BATCH_STEPS steps (short enough to stay near the measured state); each
# side is timed for about TIMED_SECONDS in all, in MIN_REPEATS to MAX_REPEATS pairs
BATCH_SECONDS = 0.2
MAX_BATCH_STEPS = 50
TIMED_SECONDS = 1.0
MIN_REPEATS, MAX_REPEATS = 7, 41
TIMED = ("_call_advance", "_insert_failures", "_contact_energy_now", "_changed_nodes", "_rows_near")
"""Solver methods the bench wraps with timers (the copies it steps run unwrapped)."""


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
                         c.ptr, *c.plan, m.normal_stiffness, m.shear_stiffness, m.friction, m.adhesion,
                         m.contact_depth_limit, slot_face, slot_spring, force, solver.contact_lane_force,
                         solver.contact_quantum)
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def step_time(solver: Solver, steps: int, contact_on: bool | None = None) -> float:
    """Wall time [s] per step of the compiled loop over ``steps`` steps of ``solver._advance``
    (list rebuilds and insertions run as in the run, outside the timing). ``contact_on``
    overrides the solver's switch of contact between bodies after every insertion (which
    sets it)."""
    spent = [0.0]
    advance, insert = solver._call_advance, solver._insert_failures

    def timed_advance(n):
        start = time.perf_counter()
        try:
            return advance(n)
        finally:
            spent[0] += time.perf_counter() - start

    def insert_keeping_switch():
        insert()
        if contact_on is not None:
            solver.face_contact_on = contact_on

    solver._call_advance, solver._insert_failures = timed_advance, insert_keeping_switch
    try:
        solver._advance(steps)
    finally:
        del solver._call_advance, solver._insert_failures
    return spent[0] / max(steps, 1)


def contact_fraction(solver: Solver) -> tuple[float, float, float]:
    """(with, without, fraction): median time per step [s] of the compiled loop with and
    without contact between bodies, from fresh copies of the solver stepped in alternation
    (each batch starts from the measured state, so the copies do not run ahead of it), and
    the contact's fraction (with - without) / with of the loop."""
    def twin(contact_on: bool) -> Solver:
        copied = copy.deepcopy(solver)
        for name in TIMED:                  # the copies run unwrapped
            copied.__dict__.pop(name, None)
        copied.candidates.__dict__.pop("build", None)
        copied.candidates.__dict__.pop("refresh", None)
        copied.face_contact_on = contact_on
        return copied

    first = step_time(twin(solver.face_contact_on), 3)
    batch = int(np.clip(BATCH_SECONDS / first, 1, MAX_BATCH_STEPS))
    repeats = int(np.clip(TIMED_SECONDS / (batch * first), MIN_REPEATS, MAX_REPEATS))
    # pairs back to back, so that the machine's drifts mostly cancel in each pair's difference
    times = np.array([[step_time(twin(on), batch, on) for on in (solver.face_contact_on, False)]
                      for _ in range(repeats)])
    with_contact, without = np.median(times, axis=0)
    difference = float(np.median(times[:, 0] - times[:, 1]))
    return float(with_contact), float(without), max(0.0, difference) / float(with_contact)


def case_parser(description: str, mesh_size: float, end_time: float) -> argparse.ArgumentParser:
    """The benches' options for the case they run: --deck, --mesh-size [m], --end-time [s]."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--deck", type=Path, default=CASE)
    parser.add_argument("--mesh-size", type=float, default=mesh_size)
    parser.add_argument("--end-time", type=float, default=end_time)
    return parser


def case_solver(args) -> Solver:
    """A compiled solver of the deck with the mesh size and end time of ``args`` (``case_parser``)."""
    deck = load_deck(args.deck, [f"mesh.size={args.mesh_size}", f"solver.end_time={args.end_time}"])
    solver = Solver(build_model(deck))
    solver.warm_up()
    return solver


def main() -> None:
    args = case_parser(__doc__.splitlines()[0], 0.1, 0.006).parse_args()
    solver = case_solver(args)
    model = solver.model
    # time the compiled loop, the insertions and their contact work, wrapping the solver's calls
    spent = {"loop": 0.0, "insert": 0.0, "lists": 0.0, "energy": 0.0}
    for name, method in (("loop", solver._call_advance), ("insert", solver._insert_failures),
                         ("lists", solver.candidates.build), ("lists", solver.candidates.refresh),
                         ("lists", solver._changed_nodes), ("lists", solver._rows_near),
                         ("energy", solver._contact_energy_now)):
        def wrapped(*a, _method=method, _name=name):
            start = time.perf_counter()
            try:
                return _method(*a)
            finally:
                spent[_name] += time.perf_counter() - start
        owner = solver.candidates if method.__name__ in ("build", "refresh") else solver
        setattr(owner, method.__name__, wrapped)
    contact_call_time(solver)           # compile the kernels outside the timings
    tenth = max(1, model.n_steps // 10)
    print(f"{args.deck.name}: {model.n_elements} elements, {model.n_steps} steps to {args.end_time} s")
    print(f"{'tenth':>5} {'t [ms]':>7} {'fragments':>9} {'boundary':>8} {'M el-steps/s':>12} "
          f"{'loop':>6} {'insert':>6} {'lists':>6} {'energy':>6} {'step [ms]':>9} {'bare':>6} {'in loop':>7} {'call':>6} "
          f"{'contact':>7}")
    for part in range(10):
        for name in spent:
            spent[name] = 0.0
        start = time.perf_counter()
        solver._advance(tenth)
        elapsed = time.perf_counter() - start
        with_contact, without, fraction = contact_fraction(solver)
        call = contact_call_time(solver) / with_contact
        contact = fraction * spent["loop"] + spent["lists"] + spent["energy"]
        print(f"{part + 1:>5} {solver.state.step * model.dt * 1e3:>7.2f} {solver.n_fragments:>9} "
              f"{solver.state.boundary_nodes.size:>8} {model.n_elements * tenth / elapsed / 1e6:>12.2f} "
              f"{spent['loop'] / elapsed:>6.0%} {spent['insert'] / elapsed:>6.0%} {spent['lists'] / elapsed:>6.0%} "
              f"{spent['energy'] / elapsed:>6.0%} "
              f"{with_contact * 1e3:>9.2f} {without * 1e3:>6.2f} {fraction:>7.0%} {call:>6.0%} {contact / elapsed:>7.0%}")


if __name__ == "__main__":
    main()
