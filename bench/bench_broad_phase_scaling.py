"""CPU time of the broad phase (build_candidates) at two mesh sizes ten times apart in faces.

A fully shattered crossed layer (4 m x 1 m; every element its own fragment, enlarged by 1 %
about its centroid so the crack faces overlap), cutoff 0.3 h. Prints the best of several
builds on one thread (process CPU time, which another job on the machine stretches less than
wall time), the size and time ratios and the candidates per boundary node: an O(N) broad
phase shows a time ratio close to the size ratio. (This used to be an assertion in the unit
tests; timings on a shared machine belong here, where they are printed, not asserted.)

    python bench/bench_broad_phase_scaling.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import time

import sys
from pathlib import Path

import numba
import numpy as np

from fragdem.contact.grid import build_candidates

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_contact import shattered_layer  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    rows = []
    try:
        for h in (0.1, 0.1 / np.sqrt(10.0)):
            x, tri, faces, face_element = shattered_layer(h)
            nodes = np.unique(faces)
            cutoff = 0.3 * h
            ptr, _, _ = build_candidates(x, faces, face_element, tri, nodes, cutoff, 20 * len(nodes))  # compile/warm
            best = np.inf
            for _ in range(args.repeats):
                t0 = time.process_time()
                build_candidates(x, faces, face_element, tri, nodes, cutoff, 20 * len(nodes))
                best = min(best, time.process_time() - t0)
            rows.append((len(faces), best, ptr[-1] / len(nodes)))
    finally:
        numba.set_num_threads(before)
    for faces, seconds, per_node in rows:
        print(f"{faces:8d} faces  {seconds * 1e3:8.2f} ms  {seconds / faces * 1e9:7.1f} ns/face  "
              f"{per_node:.2f} candidates/node")
    print(f"size ratio {rows[1][0] / rows[0][0]:.1f}, time ratio {rows[1][1] / rows[0][1]:.1f}")


if __name__ == "__main__":
    main()
