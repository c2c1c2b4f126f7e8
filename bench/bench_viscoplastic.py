"""Throughput of the viscoplastic element step against the elastic one: element-steps per second.

Runs the step of cases/indentation-viscoplastic.toml with scheme "viscoplastic" (no
fragmentation, so only the element kernel differs) on one mesh, for the elastic scheme and
for Omega = 0, 1/2 and 1, each from the same loaded state: the indenter has pushed for
``--preload`` seconds with a weak cohesion, so a share of the elements flows (printed). The
Omega > 0 step solves eq 17 with H by central differences, 8 extra rate evaluations per
flowing element. Medians of several batches; the ratios are measured in the same run.

    python bench/bench_viscoplastic.py [--size 0.05] [--repeats 5] [--seconds 1.0]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from fragdem.deck import load_deck
from fragdem.model import build_model
from fragdem.solver import Solver

from bench_elastic import measure       # median element-steps per second over timed batches

CASE = Path(__file__).resolve().parents[1] / "cases" / "indentation-viscoplastic.toml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=float, default=0.05)
    parser.add_argument("--preload", type=float, default=0.01, help="simulated seconds before timing")
    parser.add_argument("--cohesion", default="0.2 MPa", help="weak cohesion, so that elements flow")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=1.0)
    args = parser.parse_args()
    print(f"viscoplastic vs elastic element step, crossed mesh size {args.size} m, after {args.preload} s "
          f"of indentation with c = {args.cohesion}; medians of {args.repeats} batches")
    print(f"{'scheme':>22} {'flowing':>8} {'M el-steps/s':>13} {'vs elastic':>11}")
    elastic_rate = None
    for label, overrides in (("elastic", ["fracture.scheme='elastic'"]),
                             ("viscoplastic Omega=0", ["material.viscoplastic.omega=0.0"]),
                             ("viscoplastic Omega=0.5", ["material.viscoplastic.omega=0.5"]),
                             ("viscoplastic Omega=1", ["material.viscoplastic.omega=1.0"])):
        deck = load_deck(CASE, [f"mesh.size={args.size}", "fracture.scheme='viscoplastic'",
                                f"material.cohesion='{args.cohesion}'", *overrides])
        model = build_model(deck, deck_path=CASE)
        solver = Solver(model)
        solver.warm_up()
        solver.advance(int(round(args.preload / model.dt)))
        flowing = float(np.mean(np.abs(solver.state.vp_rate).sum(axis=1) > 0)) if model.flows else 0.0
        rate = measure(solver, model.n_elements, args.seconds, args.repeats)
        elastic_rate = elastic_rate or rate
        print(f"{label:>22} {100 * flowing:>7.1f}% {rate / 1e6:>13.2f} {rate / elastic_rate:>11.2f}")


if __name__ == "__main__":
    main()
