"""Fracture: crack insertion along element edges, node splitting, fragments, size laws.

Public API (docs/contracts.md, "Fracture topology")::

    from fragdem.fracture.topology import Topology, build_topology, contact_faces, face_nodes
    from fragdem.fracture.split import insert_cracks, insert_cracks_into, processing_order
    from fragdem.fracture.fragments import fragment_labels, fragment_areas, fragment_properties

The submodules are not imported here: ``topology`` is numpy only and the model build (and
``fragdem validate``) should be able to use it without importing numba.
"""
