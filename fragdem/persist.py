"""A Solver as data: its arrays and counters out to a checkpoint, and back into a Solver of
the same model, so a resumed run continues bit for bit.

What is saved: every array and plain value (bool, int, float, str, None, a dict of floats) of
the solver and of the objects it owns: the State, the fracture Topology, the fracture bundle,
the contact lists and their candidate lists (with the entered-body plan's buffers). What is
not: what the model determines (the model itself, the step parameters, the contact law, the
viscoplastic parameters) and what follows from the saved state (the loading and condition
arrays, the contact force lanes, the plan's views of its buffers), which are made again. An
attribute of any other type makes ``solver_arrays`` raise, so a new kind of state cannot be
dropped from checkpoints unnoticed.
"""

from __future__ import annotations

from pathlib import Path

import numba
import numpy as np

from fragdem.conditions import condition_bundle
from fragdem.contact.nearest import contact_lanes
from fragdem.kernels.bundles import Fracture
from fragdem.output.checkpoint import CheckpointError

REMADE = {"solver": {"model", "params", "vp_params", "softening", "loading", "conditions", "state", "topology",
                     "contact", "fracture", "cohesive", "separation", "area_quanta", "search_region", "search_edge_rank", "insertion_touched"},
          "contact": {"law", "candidates", "lane_force", "_undo", "row_grid", "energy_force"},
          "candidates": {"plan"},
          "fracture": {"strength_factor"},
          "cohesive": {"law", "corners", "softening"}}
"""Attributes made again on restore (from the model or the saved state), per owner (the
fracture bundle's strength factors are the model's, drawn from the deck's seed)."""



def _owners(solver) -> dict:
    return {"solver": solver, "state": solver.state, "topology": solver.topology, "contact": solver.contact,
            "candidates": solver.contact.candidates, "cohesive": solver.cohesive,
            "separation": solver.separation}


def _plain(value) -> bool:
    if value is None or isinstance(value, (bool, int, float, str)):
        return True
    return isinstance(value, dict) and all(isinstance(k, str) and isinstance(v, (int, float)) for k, v in value.items())


def solver_arrays(solver) -> tuple[dict[str, np.ndarray], dict]:
    """(arrays, values): the solver's state as named arrays ('owner.attribute') and plain values."""
    arrays, values = {}, {}
    for owner, obj in _owners(solver).items():
        for name, value in vars(obj).items():
            if name in REMADE.get(owner, ()):
                continue
            key = f"{owner}.{name}"
            if isinstance(value, np.ndarray):
                arrays[key] = value
            elif isinstance(value, np.generic):
                values[key] = value.item()
            elif _plain(value):
                values[key] = value
            else:
                raise TypeError(f"{key}: a {type(value).__name__} cannot go into a checkpoint; save it as arrays "
                                f"or list it among the attributes made again (fragdem.persist.REMADE)")
    for name in Fracture._fields:
        value = getattr(solver.fracture, name)
        if isinstance(value, np.ndarray) and name not in REMADE["fracture"]:
            arrays[f"fracture.{name}"] = value
    values["plan"] = solver.contact.candidates.plan is not None
    return arrays, values


def restore_solver(solver, arrays: dict[str, np.ndarray], values: dict) -> None:
    """Put the saved state into ``solver`` (a fresh Solver of the same model) in place."""
    owners = _owners(solver)
    for key, value in list(arrays.items()) + list(values.items()):
        owner, _, name = key.partition(".")
        if owner in owners:
            current = getattr(owners[owner], name, None)
            if isinstance(current, np.ndarray) and not (isinstance(value, np.ndarray) and value.dtype == current.dtype
                                                       and value.ndim == current.ndim):
                raise ValueError(f"checkpoint entry {key}: {getattr(value, 'dtype', type(value).__name__)} does not "
                                 f"fit the solver's {current.dtype} array of {current.ndim} dimensions")
            setattr(owners[owner], name, value)
    # the fracture bundle's arrays are filled in place: the bundle is a tuple
    for name in Fracture._fields:
        target = getattr(solver.fracture, name)
        if isinstance(target, np.ndarray) and name not in REMADE["fracture"]:
            target[...] = arrays[f"fracture.{name}"]
    candidates = solver.contact.candidates
    candidates.plan = candidates.views() if values.get("plan") else None
    solver.contact.remake_row_grid(solver.state.x[: solver.state.n_nodes])
    state = solver.state
    solver.loading = solver._loading()
    topology, n = solver.topology, state.n_nodes
    solver.conditions = condition_bundle(solver.model.conditions, topology.triangles, topology.node_origin[:n],
                                         state.dof_kind[:n])
    solver.contact.lane_force = contact_lanes(state.n_nodes, numba.get_num_threads())


def checkpoint_contents(solver) -> tuple[dict[str, np.ndarray], dict]:
    """(arrays, meta) of a run's checkpoint: the solver's state (``solver_arrays``) and the
    model's mesh (``mesh.nodes``, ``mesh.triangles``, ``mesh.group.<name>``), so that a resumed
    run needs no mesh file."""
    arrays, values = solver_arrays(solver)
    mesh = solver.model.mesh
    arrays.update({"mesh.nodes": np.asarray(mesh.nodes), "mesh.triangles": np.asarray(mesh.triangles)})
    arrays.update({f"mesh.group.{name}": np.asarray(nodes) for name, nodes in mesh.groups.items()})
    return arrays, {"solver": values, "mesh_description": solver.model.mesh_description}


def solver_from_checkpoint(run_dir: Path, arrays: dict[str, np.ndarray], meta: dict):
    """The Solver of a checkpoint (``checkpoint_contents``): the model built again from the
    run's deck.resolved.toml and the checkpoint's mesh, the saved state put back into a fresh
    solver. CheckpointError if they do not fit together."""
    from fragdem.deck import DeckError, load_deck
    from fragdem.mesh import Mesh, MeshError
    from fragdem.model import ModelError, build_model
    from fragdem.solver import Solver

    deck_file = Path(run_dir) / "deck.resolved.toml"
    arrays = dict(arrays)
    groups = {name[len("mesh.group."):]: arrays.pop(name) for name in list(arrays) if name.startswith("mesh.group.")}
    try:
        mesh = Mesh(arrays.pop("mesh.nodes"), arrays.pop("mesh.triangles"), groups)
        model = build_model(load_deck(deck_file), mesh=(mesh, meta["mesh_description"]))
        solver = Solver(model)
        restore_solver(solver, arrays, meta["solver"])
    except (DeckError, MeshError, ModelError, KeyError, ValueError, TypeError) as error:
        raise CheckpointError(f"{Path(run_dir) / 'checkpoint.npz'}: does not fit the run's {deck_file.name} "
                              f"({type(error).__name__}: {error}); start the run again") from None
    return solver
