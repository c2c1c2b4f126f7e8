"""A plate cracked along one prescribed line, pulled apart across it (mode I) or with its two
halves pressed together and slid along it (mode II), for the single-crack verification
(test_single_crack.py).

The plate [0, W] x [0, H] is meshed so that the line y = H / 2 is made of mesh edges: the
"crossed" grid, or a quality Delaunay triangulation by Triangle with the line as an interior
segment, written to a Gmsh file that the deck reads (mesh.kind = "file"). The elements above
the line that have an edge on it keep the deck's strength; every other element is a hundred
times stronger (strength factors), and ``LineCrackSolver`` makes the line's edge the one each
failing element cracks and makes an element as strong as the rest once it has cracked, so the
line's edges are the only cracks.

Everything the tests compare against is computed here from the node positions and the
elements' stresses, independently of fragdem.fracture.cohesive: the failure traction of each
edge when it cracks, its mode mix and fracture energy (G = G_I cos^2 psi + G_II sin^2 psi),
the softening width, the openings of the crack's ends, and the law's curve (elastic branch of
slope K up to sigma_c, then the softening envelope, linear or the Evans-Marathe curve).
"""

from __future__ import annotations

import dataclasses
import math

import meshio
import numpy as np
import triangle
from scipy.integrate import quad

from fragdem.fracture.cohesive import MUNJIZA_A, MUNJIZA_B, MUNJIZA_C, cohesive_forces
from fragdem.kernels.enumerations import COH_LENGTH, COH_PEAK_A, COH_STRENGTH, INTACT
from fragdem.solver import Solver
from tests.conftest import load_model

WIDTH = HEIGHT = 0.6            # plate [m]; the crack line is y = HEIGHT / 2, WIDTH long
LINE_Y = 0.5 * HEIGHT
TENSILE_STRENGTH = 0.5e6        # sigma_T of the line's elements [Pa]
G_I, G_II = 50.0, 250.0         # fracture energies [J/m^2]; unequal, so the mode mix shows
STIFFNESS = 1e10                # K [Pa/m], interface.normal_stiffness
BETA = 1.0
CLOSURE = 20e-6                 # mode II: the upper half pressed down by this much [m]
SIDE_GAP = 1e-3                 # mode II: the line's side nodes are this far from both halves' boxes [m]
STRONGER = 100.0                # strength factor of the elements that must not crack

DECK = """\
[meta]
seed = 1
[geometry]
kind = "block"
width = "{width} m"
height = "{height} m"
[mesh]
{mesh}
[material]
density = "2000 kg/m^3"
youngs_modulus = "3500 MPa"
poissons_ratio = 0.35
cohesion = "1.5 MPa"
friction_angle = "30 deg"
[fracture]
scheme = "brittle"
tensile_strength = {{ law = "constant", value = "{sigma_t} Pa" }}
compressive_strength = {{ law = "constant", value = "15 MPa" }}
[fracture.cohesive]
law = "{law}"
tensile_energy = "{g_i} J/m^2"
shear_energy = "{g_ii} J/m^2"
beta = {beta}
[interface]
normal_stiffness = "{stiffness} Pa/m"
shear_stiffness = "{stiffness} Pa/m"
friction = 0
[damping]
mass_proportional = "200 1/s"
[solver]
end_time = "{end_time} s"
{conditions}"""

TENSION = """\
[[boundary.condition]]
group = "base"
y = "fixed"
[[boundary.condition]]
group = {{ box = [{mid}, {mid}, 0, 0] }}
x = "fixed"
[[boundary.condition]]
group = "top"
y = {{ velocity = "{speed} m/s", history = {{ ramp = "1 ms" }} }}
"""
"""Mode I: base on rollers pinned at mid-base, the top pulled up at ``speed``."""

SHEAR = """\
[[boundary.condition]]
group = {{ box = [0, {width}, 0, {below}] }}
x = "fixed"
y = "fixed"
[[boundary.condition]]
group = {{ box = [0, {width}, {above}, {height}] }}
x = {{ velocity = "{speed} m/s", history = {{ ramp = "2 ms" }} }}
y = {{ velocity = "{closing} m/s", history = {{ table = [[0, 0], ["0.5 ms", 1], ["1 ms", 1], ["1.5 ms", 0]] }} }}
"""
"""Mode II: the outer boundary of the plate's lower half held, that of its upper half moved
as a rigid translation, first down by CLOSURE (over 1.5 ms) and then sideways at ``speed``
(ramped up over 2 ms); the nodes at the line's ends belong to neither half. Pressed together,
the halves keep the line in compression when it cracks and slides. With both halves' whole
boundaries prescribed the problem is symmetric under the point reflection about the plate's
centre and antisymmetric under the mirror x -> W - x for the sideways motion, so that motion
puts no normal stress on the line. Prescribing the sideways motion of the top alone (or of
the top and the upper half's sides) under a pressure left the couple of the shear forces to
the line, whose end at one side then cracked in tension."""

MODES = {"I": (TENSION, 0.05, 0.03), "II": (SHEAR, 0.2, 0.03)}
"""mode -> (conditions, speed of the driven boundary [m/s], end time [s]). The line cracks a
few ms into the run, several wave transits of the plate (0.36 ms for P waves) but not many:
the loading is not quasi-static, and neither the dissipated energy nor the law's curve
depends on that."""
CLOSING_TIME = 1e-3
"""int of the closing velocity's history [s]: the upper half moves down by speed x this."""


def line_mesh_file(path, size: float) -> None:
    """Write a Gmsh 2.2 file of the plate triangulated by Triangle (no angle below 30 deg, no
    area above that of an equilateral triangle of edge ``size``) with the crack line as an
    interior segment, so that it is made of mesh edges; the sides and the line are divided
    at ``size``, with a vertex at mid-base (the pin of mode I)."""
    n = round(WIDTH / size)
    m = round(HEIGHT / size)
    xs = np.linspace(0.0, WIDTH, n + 1)
    ys = np.linspace(0.0, HEIGHT, m + 1)
    loop = np.vstack([np.column_stack([xs[:-1], np.zeros(n)]), np.column_stack([np.full(m, WIDTH), ys[:-1]]),
                      np.column_stack([xs[:0:-1], np.full(n, HEIGHT)]), np.column_stack([np.zeros(m), ys[:0:-1]])])
    k = loop.shape[0]
    segments = [np.column_stack([np.arange(k), (np.arange(k) + 1) % k])]
    left = int(np.flatnonzero(np.isclose(loop[:, 0], 0.0) & np.isclose(loop[:, 1], LINE_Y))[0])
    right = int(np.flatnonzero(np.isclose(loop[:, 0], WIDTH) & np.isclose(loop[:, 1], LINE_Y))[0])
    inner = np.column_stack([xs[1:-1], np.full(n - 1, LINE_Y)])
    chain = np.concatenate([[left], k + np.arange(n - 1), [right]])
    segments.append(np.column_stack([chain[:-1], chain[1:]]))
    area = np.format_float_positional(math.sqrt(3.0) / 4.0 * size ** 2, trim="-")
    result = triangle.triangulate({"vertices": np.vstack([loop, inner]), "segments": np.vstack(segments)},
                                  f"pq30a{area}")
    points = np.column_stack([result["vertices"], np.zeros(len(result["vertices"]))])
    cells = np.asarray(result["triangles"])
    tags = [np.ones(len(cells), np.int64)]
    meshio.write(path, meshio.Mesh(points, [("triangle", cells)], cell_data={"gmsh:physical": tags,
                                                                            "gmsh:geometrical": tags}),
                 file_format="gmsh22", binary=False)


def line_plate(tmp_path, mode: str, mesh: str, size: float, law: str):
    """The model of the plate (``mesh``: "structured", the crossed grid, or "unstructured", the
    Triangle mesh of ``line_mesh_file``) with its strength factors set, and the mask of the
    line's elements that may crack."""
    conditions, speed, end_time = MODES[mode]
    if mesh == "structured":
        mesh_text = f'kind = "crossed"\nsize = "{size} m"'
    else:
        line_mesh_file(tmp_path / "plate.msh", size)
        mesh_text = 'kind = "file"\nfile = "plate.msh"'
    text = DECK.format(width=WIDTH, height=HEIGHT, mesh=mesh_text, sigma_t=TENSILE_STRENGTH, law=law, g_i=G_I,
                       g_ii=G_II, beta=BETA, stiffness=STIFFNESS, end_time=end_time,
                       conditions=conditions.format(mid=0.5 * WIDTH, speed=speed, closing=-CLOSURE / CLOSING_TIME,
                                                    width=WIDTH, height=HEIGHT, below=LINE_Y - SIDE_GAP,
                                                    above=LINE_Y + SIDE_GAP))
    _, model = load_model(text, tmp_path)
    corners = model.reference_nodes[model.triangles]
    on_line = np.sum(np.isclose(corners[:, :, 1], LINE_Y), axis=1) == 2
    crackable = on_line & (corners[:, :, 1].mean(axis=1) > LINE_Y)
    return dataclasses.replace(model, strength_factor=np.where(crackable, 1.0, STRONGER)), crackable


class LineCrackSolver(Solver):
    """A solver whose failing elements crack their edge on the line (the ideal plane is set to
    the line's direction before insertion; a line element's edge on it then fits exactly) and
    become as strong as the rest once cracked, and which records, for each edge as it cracks,
    the failure traction (T_n, T_t) on it from the mean stress of its two elements."""

    def __init__(self, model):
        super().__init__(model)
        self.failure_traction: dict[int, tuple[float, float]] = {}

    def insert_pending(self) -> None:
        fracture, topology, state = self.fracture, self.topology, self.state
        failing = np.flatnonzero(fracture.mode != 0)
        fracture.plane_angle[failing] = 0.0
        before = topology.edge_state.copy()
        stress = state.stress.copy()
        x = state.x.copy()
        triangles = topology.triangles.copy()
        super().insert_pending()
        for j in np.flatnonzero(topology.edge_state != before):
            self.failure_traction[int(j)] = edge_traction(j, topology, triangles, x, stress)
        cracked = np.any(topology.edge_state[topology.element_edges] != INTACT, axis=1)
        fracture.strength_factor[cracked] = STRONGER


def edge_frame(j, topology, triangles, x):
    """(t, n) of edge j at positions x: t along it, n its normal from its first element towards
    its second (by their centroids)."""
    e1, e2 = topology.edge_elements[j]
    ends = [end_nodes(j, vertex, topology, triangles) for vertex in topology.edges[j]]
    middle = [0.5 * (x[p1] + x[p2]) for p1, p2 in ends]
    t = (middle[1] - middle[0]) / np.linalg.norm(middle[1] - middle[0])
    n = np.array([t[1], -t[0]])
    if np.dot(x[triangles[e2]].mean(axis=0) - x[triangles[e1]].mean(axis=0), n) < 0.0:
        n = -n
    return t, n


def end_nodes(j, vertex, topology, triangles):
    """(node in the first element, node in the second) at the end of edge j on ``vertex``."""
    pair = []
    for e in topology.edge_elements[j]:
        corner = int(np.flatnonzero(topology.vertex_of_corner[e] == vertex)[0])
        pair.append(int(triangles[e, corner]))
    return pair


def edge_traction(j, topology, triangles, x, stress):
    """(T_n, T_t) [Pa] of the mean stress of edge j's two elements on it (t, n of ``edge_frame``)."""
    t, n = edge_frame(j, topology, triangles, x)
    mean = stress[topology.edge_elements[j]].mean(axis=0)
    sigma = np.array([[mean[0], mean[3]], [mean[3], mean[1]]])
    traction = sigma @ n
    return float(traction @ n), float(traction @ t)


def evans_marathe(damage):
    """The Evans-Marathe softening curve z(D) of Munjiza's Y2D with its a, b, c."""
    a, b, c = MUNJIZA_A, MUNJIZA_B, MUNJIZA_C
    front = 1.0 - (a + b - 1.0) / (a + b) * np.exp(damage * (a + c * b) / ((a + b) * (1.0 - a - b)))
    return front * (a * (1.0 - damage) + b * (1.0 - damage) ** c)


def softening_curve(law: str):
    """z(D) on [0, 1] and its area."""
    if law == "linear":
        return (lambda damage: 1.0 - damage), 0.5
    return evans_marathe, quad(evans_marathe, 0.0, 1.0, epsabs=1e-13, epsrel=1e-13)[0]


@dataclasses.dataclass(frozen=True)
class EdgeLaw:
    """The law one edge follows, from its failure traction: sigma_c, G of the mode mix, delta_0
    and the softening width w (sigma_c^2 / (2 K) + sigma_c w int z = G)."""

    strength: float
    energy: float
    delta_0: float
    width: float
    law: str

    @classmethod
    def from_failure(cls, traction, law: str) -> "EdgeLaw":
        t_n, t_t = traction
        opening, sliding = max(t_n, 0.0), abs(t_t) / BETA
        strength = math.hypot(opening, sliding)
        mix = math.atan2(sliding, opening)
        energy = G_I * math.cos(mix) ** 2 + G_II * math.sin(mix) ** 2
        area = softening_curve(law)[1]
        width = max(energy - 0.5 * strength ** 2 / STIFFNESS, 0.0) / (strength * area)
        return cls(strength, energy, strength / STIFFNESS, width, law)

    @property
    def full_opening(self) -> float:
        return self.delta_0 + self.width

    def traction(self, s, peak):
        """The effective traction [Pa] at effective opening s after a largest opening ``peak``."""
        if peak <= self.delta_0:
            return STIFFNESS * s
        damage = min((peak - self.delta_0) / self.width, 1.0) if self.width > 0.0 else 1.0
        return self.strength * softening_curve(self.law)[0](damage) * s / peak


def sample_ends(solver):
    """Per cracked edge end: (edge, end, s, the law's state s_max (the largest opening of the
    kernel's evaluations so far, the last at these positions), the effective traction [Pa]
    of the cohesive forces on its nodes, the traction's normal and tangential parts T_n, T_t
    and the openings' parts s_n, s_t). The openings come from the node positions and the
    frame of ``edge_frame``; the traction from the cohesive kernel applied to that edge alone,
    on a copy of its state, as half the difference of the forces on the end's two nodes (the
    forces from the frame's turning, the same on both, cancel) over the tributary length."""
    cohesive, topology, state = solver.cohesive, solver.topology, solver.state
    law = solver.model.cohesive
    n = state.n_nodes
    x, triangles = state.x[:n], topology.triangles
    rows = []
    for j in cohesive.edge_list[: cohesive.count]:
        t, normal = edge_frame(j, topology, triangles, x)
        force = np.zeros((n, 2))
        cohesive_forces(x, triangles, np.array([j], np.int64), topology.edge_elements, cohesive.corners,
                        cohesive.table.copy(), law.law, law.stiffness, law.beta, cohesive.softening, force)
        half = 0.5 * cohesive.table[j, COH_LENGTH]
        for end, vertex in enumerate(topology.edges[j]):
            p1, p2 = end_nodes(j, vertex, topology, triangles)
            delta = x[p2] - x[p1]
            s_n, s_t = float(delta @ normal), float(delta @ t)
            s = math.hypot(max(s_n, 0.0), BETA * s_t)
            traction = 0.5 * (force[p1] - force[p2]) / half
            t_n, t_t = float(traction @ normal), float(traction @ t)
            state_peak = cohesive.table[j, COH_PEAK_A + kernel_end(j, vertex, topology, cohesive)]
            effective = math.hypot(t_n, t_t / BETA) if BETA > 0.0 else t_n
            rows.append((int(j), end, s, state_peak, effective, t_n, t_t, s_n, s_t))
    return rows


def kernel_end(j, vertex, topology, cohesive) -> int:
    """Which of the law's two ends (a = 0, b = 1: COH_PEAK_A + end) lies on ``vertex``."""
    e1 = topology.edge_elements[j, 0]
    return 0 if topology.vertex_of_corner[e1, cohesive.corners[j, 0]] == vertex else 1


def line_strengths(solver) -> np.ndarray:
    """The law's sigma_c of the cracked edges (table), in crack order."""
    cohesive = solver.cohesive
    return cohesive.table[cohesive.edge_list[: cohesive.count], COH_STRENGTH]


@dataclasses.dataclass
class LineCrackRun:
    """What ``run_line_crack`` measured: the solver at the end, the snapshot taken when every
    end of the line had fully softened (None if they had not by the end time), the law of each
    cracked edge from its failure traction, and the samples of ``sample_ends`` as rows
    (time, edge, end, s, peak, effective traction, T_n, T_t, s_n, s_t)."""

    solver: LineCrackSolver
    snapshot: object
    laws: dict
    samples: np.ndarray
    line_edges: np.ndarray


SAMPLES = 250
"""Samples of the crack's ends over the run (every end_time / SAMPLES)."""


def run_line_crack(tmp_path, mode: str, mesh: str, size: float, law: str) -> LineCrackRun:
    """March the plate until every end of every line edge has opened past the full opening
    delta_0 + w of its law (``EdgeLaw``), sampling the ends on the way."""
    model, _ = line_plate(tmp_path, mode, mesh, size, law)
    solver = LineCrackSolver(model)
    topology = solver.topology
    ends_y = model.reference_nodes[topology.edges][:, :, 1]
    line_edges = np.flatnonzero(np.all(np.isclose(ends_y, LINE_Y), axis=1) & (topology.edge_elements[:, 1] >= 0))
    chunk = max(1, model.n_steps // SAMPLES)
    rows, laws, snapshot = [], {}, None
    while solver.state.step + chunk < model.n_steps:
        solver.advance(chunk)
        if solver.pending_failures:
            solver.insert_pending()
        laws.update({j: EdgeLaw.from_failure(traction, law) for j, traction in solver.failure_traction.items()
                     if j not in laws})
        sampled = sample_ends(solver)
        now = solver.state.step * model.dt
        rows.extend((now, *row) for row in sampled)
        if (solver.cohesive.count == line_edges.size
                and all(peak >= laws[j].full_opening for j, _, _, peak, *_ in sampled)):
            snapshot = solver.snapshot_at(solver.state.step)
            break
    return LineCrackRun(solver, snapshot, laws, np.array(rows), line_edges)
