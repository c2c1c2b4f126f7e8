"""Cost of contact between bodies vs the number of faces: broad-phase build and narrow phase.

Worst case for contact: a crossed layer mesh (4 m x 1 m) shattered completely (every edge
cracked, every element its own fragment, so every element edge is a face and every corner a
boundary node), each element enlarged by 1 % about its centroid so that all crack faces
overlap and every boundary node is in contact. Prints medians of several repeats of
  - build:  build_candidates (cutoff = 2 depth_limit + skin, as the solver), on 1 thread and on all threads,
  - plan:   build_entry_plan of those lists (the solver builds it with them), on all threads,
  - narrow: face_contact (all threads), one call = one time step,
  - check:  the Verlet check moved_more_than (every step),
and the cost per face; O(N) shows as a flat ns/face column.

    python bench/bench_contact.py [--repeats 7]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numba
import numpy as np

from fragdem.contact.faces import (boundary_nodes_and_tributary, face_lengths, faces_from_local_edges,
                                   node_face_incidence)
from fragdem.contact.grid import build_candidates, moved_more_than
from fragdem.contact.nearest import contact_lanes, face_contact
from fragdem.contact.nearest_terms import force_quantum
from fragdem.contact.springs import empty_shear_history
from fragdem.contact.plan import ENTRY_MARGIN, build_entry_plan
from fragdem.mesh import layer_mesh
from fragdem.mesh import node_element_incidence
from fragdem.model import CONTACT_DEPTH_LIMIT, CONTACT_SKIN

SIZES = (0.1, 0.05, 0.025, 0.0125)    # mesh sizes [m] on 4 m x 1 m


def shattered_layer(size: float, expand: float = 0.01):
    """x (3m, 2), triangles (m, 3), faces (3m, 2), face_element (3m,) of a fully cracked layer."""
    mesh = layer_mesh(4.0, 1.0, size, "crossed")
    m = mesh.triangles.shape[0]
    corners = mesh.nodes[mesh.triangles]
    centroid = corners.mean(axis=1, keepdims=True)
    x = (centroid + (1.0 + expand) * (corners - centroid)).reshape(-1, 2)
    tri = np.arange(3 * m, dtype=np.int64).reshape(m, 3)
    face_element = np.repeat(np.arange(m, dtype=np.int64), 3)
    faces = faces_from_local_edges(tri, face_element, np.tile(np.arange(3), m))
    return x, tri, faces, face_element


def median_time(fn, repeats: int) -> float:
    fn()  # warm (compilation, caches)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    all_threads = numba.config.NUMBA_NUM_THREADS
    print(f"contact between bodies, shattered crossed layer 4 m x 1 m; medians of {args.repeats}; "
          f"threads: 1 and {all_threads}")
    print(f"{'size':>7} {'faces':>8} {'cand/node':>9} {'build 1t':>10} {f'build {all_threads}t':>10} "
          f"{'plan':>10} {'narrow':>10} {'check':>9} {'build ns/face':>14} {'narrow ns/face':>15}")
    for size in SIZES:
        x, tri, faces, face_element = shattered_layer(size)
        lengths = face_lengths(x, faces)
        nodes, _ = boundary_nodes_and_tributary(faces, lengths, x.shape[0])
        node_face_ptr, node_face_ids = node_face_incidence(faces, nodes)
        node_elem_ptr, node_elem_id, _ = node_element_incidence(tri, x.shape[0])
        node_elem_range = np.stack([node_elem_ptr[:-1], node_elem_ptr[1:]], axis=1)     # as the kernels take it
        depth_limit = CONTACT_DEPTH_LIMIT * lengths.min()     # as the model sets them
        skin = CONTACT_SKIN * lengths.min()
        cutoff = 2.0 * depth_limit + skin
        capacity = int(build_candidates(x, faces, face_element, tri, nodes, cutoff, 0)[0][-1])
        build = lambda: build_candidates(x, faces, face_element, tri, nodes, cutoff, capacity)  # noqa: E731
        builds = {}
        for threads in (1, all_threads):
            numba.set_num_threads(threads)
            builds[threads] = median_time(build, args.repeats)
        ptr, face_ids, overflow = build()
        assert not overflow
        body = np.arange(len(faces)) // 3
        plan_args = (x, faces, body, tri, node_elem_range, node_elem_id, nodes, ptr, face_ids,
                     (1.0 + ENTRY_MARGIN) * skin, all_threads, 1)
        t_plan = median_time(lambda: build_entry_plan(*plan_args), args.repeats)
        plan = build_entry_plan(*plan_args)
        slot_face, slot_spring = empty_shear_history(nodes.shape[0])
        force = np.zeros_like(x)
        face_ranges = np.stack([node_face_ptr[:-1], node_face_ptr[1:]], axis=1)     # the kernel takes row ranges
        candidate_ranges = np.stack([ptr[:-1], ptr[1:]], axis=1)
        lane_force = contact_lanes(x.shape[0], numba.get_num_threads())
        every = np.zeros(0, np.int64)       # every face and node (a call over every row)
        quantum = force_quantum(1e10, depth_limit, 0.0, float(lengths.max()))

        def narrow():
            force[:] = 0.0
            return face_contact(x, faces, body, nodes, face_ranges, node_face_ids, lengths, candidate_ranges, *plan,
                                1e10, 1e10, 0.577, 0.0, depth_limit, slot_face, slot_spring, force, lane_force,
                                quantum, every, every)

        t_narrow = median_time(narrow, args.repeats)
        reference = x[nodes].copy()
        t_check = median_time(lambda: moved_more_than(x, nodes, reference, 0.5 * skin), args.repeats)
        n_active = int(np.count_nonzero(slot_face[:, 0] >= 0))
        assert n_active > 0.9 * nodes.shape[0], n_active
        n_faces = faces.shape[0]
        print(f"{size:>7.4f} {n_faces:>8d} {ptr[-1] / nodes.shape[0]:>9.1f} {builds[1] * 1e3:>7.2f} ms "
              f"{builds[all_threads] * 1e3:>7.2f} ms {t_plan * 1e3:>7.2f} ms {t_narrow * 1e3:>7.2f} ms "
              f"{t_check * 1e6:>6.0f} us "
              f"{builds[1] / n_faces * 1e9:>14.0f} {t_narrow / n_faces * 1e9:>15.0f}")


if __name__ == "__main__":
    main()
