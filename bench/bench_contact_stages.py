"""Where the contact narrow phase's time goes at the end of the brittle indentation, stage by stage.

Runs cases/indentation.toml (or --deck) to --end-time, then times the body-contact kernel
(``fragdem.contact.nearest.face_contact``) on the state reached, whole and cut short after
each of its stages:

- ``rows``: the call's fixed work and nothing per boundary row (the face table, the lanes'
  force sums zeroed and added up, the energies summed);
- ``distances``: each row's distances to its candidate faces, with each near body's nearest
  face;
- ``entered``: the entered-body test of each near body within the depth limit;
- ``forces``: the whole kernel (tributary lengths, springs, forces and their reactions).

The cuts are made in the kernel's own source, at its ``# STAGE <name>`` comments: from
there the row stores what it found (so that the compiler keeps the work) and goes on to the
next row; the rest of the source is the kernel's. The ``entered`` cut's count of contacts is
checked against the contacts the whole kernel makes. Each figure is the median of --repeats
calls, the variants called in turn, on one thread and on all of them.

It then prints the 30% budget: the median time per step of the compiled loop without
contact between bodies (``bench_indentation.contact_fraction``), times 3 / 7, is what the
contact may take for it to be 30% of the step. Comparing that with the stages shows how much
of the kernel would have to go: a budget below the ``distances`` line cannot be met by
cheaper forces alone.

    python3 bench/bench_contact_stages.py [--mesh-size 0.05] [--end-time 0.12] [--repeats 25]

The defaults are the whole Fig. 3 case (a few minutes on 2 cores, most of it the run).
"""

from __future__ import annotations

import importlib.util
import inspect
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numba
import numpy as np

from fragdem.contact import nearest
from fragdem.solver import Solver

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_indentation import case_parser, case_solver, contact_fraction  # noqa: E402

CUTS = {
    "rows": ("row_contacts[k] = 0",),
    "distances": ("contact_stored[k, 0] = n_bodies", "row_contacts[k] = 1"),
    "entered": ("contact_stored[k, 0] = n_contacts", "row_contacts[k] = 1"),
}
"""What a row stores at each cut before it goes on to the next row (row_bad stays 0). The
stored 'energy' of a cut is then the number of near bodies or of contacts."""
MARKER = "# STAGE "
BUDGET_SHARE = 0.3


def cut_kernel(stage: str, where: Path):
    """fragdem.contact.nearest with ``_contact_rows`` stopped at ``# STAGE <stage>``, loaded as a
    module from ``where`` (compiled afresh: not cached)."""
    lines = inspect.getsource(nearest).split("\n")
    at = [k for k, line in enumerate(lines) if line.strip().startswith(MARKER + stage)]
    if len(at) != 1:
        raise SystemExit(f"fragdem.contact.nearest has {len(at)} '{MARKER}{stage}' markers, not one")
    indent = lines[at[0]][: len(lines[at[0]]) - len(lines[at[0]].lstrip())]
    cut = [indent + statement for statement in CUTS[stage]] + [indent + "continue"]
    lines[at[0] + 1:at[0] + 1] = cut
    imports = [k for k, line in enumerate(lines) if line.startswith("from fragdem.kernels.options import")]
    lines.insert(imports[-1] + 1, 'JIT_FLAGS = {**JIT_FLAGS, "cache": False}\n'
                                  'PARALLEL_JIT_FLAGS = {**PARALLEL_JIT_FLAGS, "cache": False}')
    path = where / f"nearest_cut_{stage}.py"
    path.write_text("\n".join(lines))
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def kernel_call(solver: Solver, kernel):
    """A call of ``kernel`` (a face_contact) on the solver's state, on copies of the shear
    history and a scratch force: returns (seconds, stored, slot_face after)."""
    s, m, c = solver.state, solver.model, solver.candidates
    n = s.n_nodes
    x = s.x[:n]

    def call():
        force = np.zeros((n, 2))
        slot_face, slot_spring = s.slot_face.copy(), s.slot_spring.copy()
        start = time.perf_counter()
        stored, _ = kernel(x, s.faces, s.face_body, s.boundary_nodes, s.node_face_ptr, s.node_face_ids,
                           s.face_length, c.ptr, *c.plan, m.normal_stiffness, m.shear_stiffness, m.friction,
                           m.adhesion, m.contact_depth_limit, slot_face, slot_spring, force,
                           solver.contact_lane_force, solver.contact_quantum)
        return time.perf_counter() - start, stored, slot_face
    return call


def main() -> None:
    parser = case_parser(__doc__.splitlines()[0], 0.05, 0.12)
    parser.add_argument("--repeats", type=int, default=25)
    args = parser.parse_args()
    solver = case_solver(args)
    model = solver.model
    start = time.perf_counter()
    solver._advance(model.n_steps)
    s = solver.state
    print(f"{args.deck.name}: {model.n_elements} elements, ran {model.n_steps} steps to {args.end_time} s in "
          f"{time.perf_counter() - start:.0f} s; {solver.n_fragments} fragments, {s.boundary_nodes.size} boundary "
          f"rows, {solver.candidates.n_candidates} candidates")
    if not solver.face_contact_on:
        raise SystemExit("no contact between bodies in this state: nothing to time")
    with tempfile.TemporaryDirectory() as where:
        calls = {stage: kernel_call(solver, cut_kernel(stage, Path(where)).face_contact) for stage in CUTS}
        calls["forces"] = kernel_call(solver, nearest.face_contact)
        _, _, slot_face = calls["forces"]()
        contacts = int(np.count_nonzero(slot_face >= 0))
        _, entered, _ = calls["entered"]()
        if round(entered) != contacts:
            raise SystemExit(f"the 'entered' cut found {entered:.0f} contacts, the whole kernel {contacts}")
        _, near, _ = calls["distances"]()
        print(f"{near:.0f} near bodies (within twice the depth limit), {contacts} contacts")
        threads = sorted({1, numba.config.NUMBA_NUM_THREADS})
        medians = {}
        for count in threads:
            numba.set_num_threads(count)
            for call in calls.values():
                call()
            times = {stage: [] for stage in calls}
            for _ in range(args.repeats):
                for stage, call in calls.items():
                    times[stage].append(call()[0])
            medians[count] = {stage: statistics.median(t) for stage, t in times.items()}
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    print(f"\n{'stage':<10} " + " ".join(f"{f'{t} thread(s) [ms]':>16} {'of it':>6}" for t in threads))
    previous = {t: 0.0 for t in threads}
    for stage in calls:
        cells = []
        for t in threads:
            cut = medians[t][stage]
            cells.append(f"{cut * 1e3:>16.3f} {(cut - previous[t]) / medians[t]['forces']:>6.0%}")
            previous[t] = cut
        print(f"{stage:<10} " + " ".join(cells))
    with_contact, without, fraction = contact_fraction(solver)
    budget = BUDGET_SHARE / (1.0 - BUDGET_SHARE) * without
    print(f"\ncompiled step ({threads[-1]} threads): {with_contact * 1e3:.3f} ms with contact between bodies, "
          f"{without * 1e3:.3f} ms without; contact {fraction:.0%} of the step")
    print(f"contact at {BUDGET_SHARE:.0%} of the step: at most {budget * 1e3:.3f} ms per step, "
          f"{budget / medians[threads[-1]]['forces']:.2f} of the whole kernel's call, "
          f"{budget / medians[threads[-1]]['distances']:.2f} of the call cut after the distances")


if __name__ == "__main__":
    main()
