"""What ``fragdem validate`` reports beyond the model summary: the cost of the run, the node
groups of a file mesh, and warnings about a deck that is valid but probably not meant.

- Cost: element-steps = elements x steps, and the wall time of the step loop at a stated rate
  (RATES), one measured on a 2-core machine (docs/performance.md), so the estimate is of the
  order of the run, not a promise: a loaded machine is slower. A deck that can fracture gets
  a range: crack insertion costs milliseconds per insertion whatever the mesh, which on a
  small mesh that breaks much is most of the run, and how many insertions a run makes is not
  known before it runs; the range ends where the run has as many as it can have
  (``max_insertions``), each at INSERTION_SECONDS.
- Loads: a model with no indenter, no moving platen and no gravity has nothing that moves it; it runs to the
  end at rest.
- A file mesh: its groups (from the file or from its bounding box, fragdem.mesh.read_mesh_file),
  and its extent against the sizes ``[geometry]`` gives for its kind (a layer's length and
  thickness, a block's width and height: ``EXTENT_KEYS``; a disc takes no mesh file, the deck
  refuses it) and against millimetres, the unit CAD and Gmsh files often use: fragdem reads
  mesh coordinates as metres.
- Cohesive cracks: a cohesive length the mesh does not resolve, and strengths at which the
  law cannot hold the fracture energy (``cohesive_warnings``).

Only numpy and the mesh reader are used, so validate stays fast.
"""

from __future__ import annotations

import numpy as np

RATES = {"fragmenting": 5e6, "elastic": 20e6}
"""Element-steps per second on 2 threads, measured on a 2-core machine (docs/performance.md):
the Fig. 3 case (brittle, 38,400 elements) runs at 3.6-5.9 M, the elastic step at 16-30 M;
these are round figures at the slow end of both."""
RATE_BASIS = "2 threads, measured on a 2-core machine"
INSERTION_SECONDS = 10e-3
"""Wall time of one crack insertion on 2 threads, measured on a shared 2-core machine
(docs/performance.md, "Crack insertion on small meshes"): medians of 1.7-11 ms on the 362
elements of cases/file-mesh.toml and the 2,400 of the Fig. 3 case at mesh.size = 0.2, means
of 2.5-6.6 ms on 9,600-153,600 elements; the first insertions of a process take more (loading
compiled code), and a loaded machine several times more."""
INSERTION_BASIS = "measured on 362 to 153,600 elements"
EXTENT_TOLERANCE = 1e-3
"""Relative difference between a file mesh's extent and [geometry] that is reported."""
MILLIMETRE_SPAN = 1000.0
"""A file mesh spanning this many metres or more with no [geometry] to compare is likely in mm."""


def _duration(seconds: float) -> str:
    if seconds < 1.0:
        return "under a second"
    if seconds < 120.0:
        return f"about {seconds:.0f} s"
    if seconds < 7200.0:
        return f"about {seconds / 60.0:.0f} min"
    return f"about {seconds / 3600.0:.1f} h"


def max_insertions(model) -> int:
    """The most crack insertions a run can make: one per step at most (an insertion puts in
    every crack of its step at once), and each cracks at least one interior edge, which
    stays cracked."""
    triangles = np.asarray(model.triangles)
    edges = np.sort(triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    return int(min(model.n_steps, np.count_nonzero(counts == 2)))


def cost_line(model) -> str:
    """Element-steps of the run and its time at the rate of its kind (RATES); for a deck that
    can fracture, a range up to the time of the most insertions it can make (``max_insertions``
    at INSERTION_SECONDS each)."""
    element_steps = model.n_elements * model.n_steps
    kind = "fragmenting" if model.fragmenting else "elastic"
    rate = RATES[kind]
    stepping = element_steps / rate
    what = "a fragmenting run" if model.fragmenting else "a run that does not fragment"
    text = (f"Cost:       {model.n_elements} elements x {model.n_steps} steps = {element_steps:.3g} element-steps; "
            f"{_duration(stepping)} at {rate / 1e6:g} M element-steps/s ({what}, {RATE_BASIS}")
    if model.fragmenting:
        insertions = max_insertions(model)
        inserting = insertions * INSERTION_SECONDS
        low, high = (_duration(t).removeprefix("about ") for t in (stepping, stepping + inserting))
        text += (f"), plus up to {_duration(inserting).removeprefix('about ')} of crack insertions (at most "
                 f"{insertions}, as many as the interior edges or the steps, whichever are fewer, at about "
                 f"{INSERTION_SECONDS * 1e3:g} ms each, {INSERTION_BASIS}): in all from {low} to {high}, nearer "
                 f"the first on a large mesh and the second on a small one that breaks much (")
    else:
        text += "; "
    return text + "more on a loaded machine, plus about a minute the first time, to compile the kernels)"


def load_warnings(model) -> list[str]:
    """Why nothing would move the model, if nothing does."""
    c = model.conditions
    loaded = c is not None and (c.has_loads or c.has_velocities or c.has_followers
                                or bool(c.rotated_value.any()))
    moving_platen = any(platen.servo or any(platen.velocity) for platen in model.platens)
    if (model.indenter is None and not any(model.gravity) and not loaded and model.initial_velocity is None
            and not moving_platen):
        return ["nothing loads the model: there is no [indenter], no moving [[platen]], no load or velocity in "
                "[[boundary.condition]], no initial velocity and solver.gravity is 0, so the body stays at rest for "
                "the whole run; add an [indenter] (width, velocity), give a platen a velocity, add a condition or "
                "an [initial] velocity, or set solver.gravity"]
    return []


def _group_text(name: str, ids: np.ndarray, source: str) -> str:
    where = {"file": "from the file", "file sides": "from the file's 'sides'",
             "bounding box": "from the bounding box"}.get(source, source)
    return f"{name} {ids.size} nodes ({where})"


def mesh_file_report(deck, model) -> tuple[list[str], list[str]]:
    """(lines, warnings) about a file mesh: its groups and its extent; ([], []) for a generated one."""
    if deck.mesh.kind != "file":
        return [], []
    from fragdem.mesh import MeshError, STANDARD_GROUPS, read_mesh_file

    try:
        sources = read_mesh_file(deck.mesh.file).group_sources
    except MeshError:          # the model was built from this file a moment ago
        sources = {}
    groups = model.mesh.groups
    standard = [_group_text(name, groups[name], sources.get(name, "?")) for name in STANDARD_GROUPS]
    # "sides" is used, split into left and right; other names are the file's own
    others = [f"{name} {groups[name].size} nodes" for name in groups if name not in (*STANDARD_GROUPS, "sides")]
    lines = [f"Groups:     {', '.join(standard)}"
             + (f"; also in the file, not used by the boundary conditions: {', '.join(others)}" if others else "")]
    warnings = []
    boxed = [name for name in STANDARD_GROUPS if sources.get(name) == "bounding box"]
    if boxed:
        warnings.append(f"the mesh file defines no physical line {', '.join(repr(n) for n in boxed)}: those sides "
                        f"were taken from the mesh's bounding box (nodes on its lines x = xmin, x = xmax, y = ymin, "
                        f"y = ymax); name the lines in the file if the body's sides are not straight")
    nodes = model.reference_nodes
    width, height = (float(v) for v in np.ptp(nodes, axis=0))
    lines.append(f"Extent:     {width:g} m x {height:g} m (x from {nodes[:, 0].min():g} to {nodes[:, 0].max():g} m, "
                 f"y from {nodes[:, 1].min():g} to {nodes[:, 1].max():g} m)")
    warnings += extent_warnings(width, height, geometry_extent(deck.geometry))
    return lines, warnings


EXTENT_KEYS = {"layer": ("length", "thickness"), "block": ("width", "height")}
"""The [geometry] keys of the x and y sizes of each kind that can take a mesh file."""


def geometry_extent(geometry) -> dict[str, float | None]:
    """{"geometry.<key>": size or None} of the x then the y size [geometry] gives its kind."""
    return {f"geometry.{key}": getattr(geometry, key) for key in EXTENT_KEYS[geometry.kind]}


def extent_warnings(width: float, height: float, given: dict[str, float | None]) -> list[str]:
    """A file mesh of ``width`` x ``height`` m against the x and y sizes of [geometry]
    (``geometry_extent``; None: not given): a mismatch, or a size that looks like millimetres
    read as metres."""
    warnings = []
    millimetres = ("; the file looks like it is in millimetres: fragdem reads mesh coordinates as metres, so "
                   "scale the mesh by 0.001 (in Gmsh: Mesh.ScalingFactor = 0.001, or gmsh -scale 0.001)")
    for (key, size), found in zip(given.items(), (width, height)):
        if size is None or abs(found - size) <= EXTENT_TOLERANCE * size:
            continue
        ratio = found / size
        hint = millimetres if abs(ratio / 1000.0 - 1.0) < 0.02 else (
            f"; the mesh sets the body, so correct {key} or the mesh file")
        warnings.append(f"{key} = {size:g} m but the mesh file spans {found:g} m ({ratio:.4g} times){hint}")
    if all(size is None for size in given.values()) and max(width, height) >= MILLIMETRE_SPAN:
        warnings.append(f"the mesh file spans {width:g} m x {height:g} m{millimetres}; ignore this if the body "
                        f"really is {max(width, height) / 1000.0:g} km across")
    return warnings


def validate_report(deck, model) -> tuple[list[str], list[str]]:
    """(lines, warnings) that ``fragdem validate`` prints after the model summary."""
    lines, warnings = mesh_file_report(deck, model)
    return [cost_line(model), *lines], [*warnings, *load_warnings(model), *cohesive_warnings(model)]


RESOLVING_ELEMENTS = 3
"""Elements a cohesive length must span (``cohesive_warnings``): fewer, and the softening zone
ahead of a crack tip is not resolved, so the dissipated energy depends on the mesh."""


def cohesive_warnings(model) -> list[str]:
    """What ``fragdem validate`` warns about a deck's cohesive cracks: a cohesive length
    E G_I / sigma_T^2 (sigma_T of the intact body) under RESOLVING_ELEMENTS elements, naming
    the mesh size that resolves it; and strengths, of the intact body or of the smallest
    fragment that can still crack, at which the law's elastic part sigma^2 / (2 K) already
    holds G_I, so those cracks drop to zero traction at the peak."""
    law = model.cohesive
    if law is None:
        return []
    warnings = []
    body = float(np.sum(model.area))
    intact = float(model.tensile_strength(np.array([body]))[0])
    edge = float(np.median(np.sqrt(2.0 * model.area)))      # the legs of a right triangle of that area
    length = law.cohesive_length(model.youngs_modulus, intact)
    if length < RESOLVING_ELEMENTS * edge:
        warnings.append(f"the cohesive length E G_I / sigma_T^2 = {length:.3g} m (sigma_T = {intact / 1e6:.4g} MPa of "
                        f"the intact body) spans {length / edge:.2g} elements of about {edge:.3g} m: fewer than "
                        f"{RESOLVING_ELEMENTS}, so the dissipated energy depends on the mesh; mesh.size = "
                        f"{length / RESOLVING_ELEMENTS:.3g} m resolves it (or raise fracture.cohesive.tensile_energy)")
    # a fragment is bounded by fully softened cracks, so the smallest that can still crack has
    # two elements
    strongest = float(model.tensile_strength(np.array([2.0 * float(np.min(model.area))]))[0])
    for what, sigma in (("the intact body", intact), ("a two-element fragment", strongest)):
        held = 0.5 * sigma * sigma / law.stiffness
        if held >= law.tensile_energy:
            warnings.append(f"at sigma_T = {sigma / 1e6:.4g} MPa ({what}) the cohesive law's elastic part "
                            f"sigma_T^2 / (2 K) = {held:.3g} J/m^2 already holds G_I = {law.tensile_energy:g} J/m^2: "
                            f"such cracks lose their traction at the peak; raise fracture.cohesive.stiffness "
                            f"(now {law.stiffness:g} Pa/m) or tensile_energy")
            break
    return warnings
