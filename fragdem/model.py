"""Deck -> arrays. This module is the single consumer of the Deck object.

Everything the time loop needs is resolved here, before the loop: mesh, reference geometry,
lumped masses, degree-of-freedom kinds from the boundary conditions, indenter geometry,
strength laws, and the time step with the limit that governs it. Only numpy is used, so
``fragdem validate`` needs no compilation. (The topology-dependent lists - node incidence,
contact faces and candidates - change as the body cracks and live in the solver.)

A disc (geometry.kind = "disc", the Brazilian test) is loaded along its vertical diameter by
two rigid jaws on arcs of its boundary (fragdem.disc): the upper jaw is the indenter, moving
down at indenter.velocity, the lower jaw is boundary.base. A jaw is either bonded (the upper
arc's nodes DRIVEN, their reaction recorded as the indenter force; the lower arc FIXED, or on
rollers) or cushioned (the arc's nodes stay FREE and are joined to the jaw by compression-only
radial springs, the cushion of the ISRM test; the upper springs' force is the indenter
force). The mesh puts vertices at the arc ends, so the jaws hold exactly the arc of the deck.
Neither needs a second platen in the time loop; flat platens in contact would (the deck
refuses them for now).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fragdem.conditions import BoundaryConditions, build_conditions, shorthand_dof_kinds
from fragdem.fracture.size_laws import StrengthLaw
from fragdem.initial import (describe_initial, element_initial_stress, initial_strain_energy, stress_field,
                             velocity_field)
from fragdem.model_material import fracture_settings, viscoplastic_settings
from fragdem.model_mesh import (body_labels, build_mesh, outer_tributary_lengths, shape_gradients,
                                vertex_only_joints)
from fragdem.disc import Cushion, disc_cushion, disc_dof_kinds, disc_jaw_nodes
from fragdem.kernels.enumerations import DRIVEN
from fragdem.mesh import Mesh, MeshError, mesh_quality
from fragdem.mesh.quality import MeshQuality
from fragdem.platens import build_platens, with_servo_gains
from fragdem.timestep import max_element_frequency, p_wave_speed, time_step_limits, viscoplastic_limit

CONTACT_DEPTH_LIMIT = 0.25
"""Deepest node-to-face penetration taken as contact, as a fraction of the shortest edge
(fragdem.contact.nearest: genuine penetrations are sigma_n / k_n, ~1 mm; deeper is a false
pairing, e.g. with the other leg of a corner of the same body, safe down to 15 deg)."""

CONTACT_SKIN = 0.1
"""Verlet skin of the contact candidate lists, as a fraction of the shortest edge: the lists
are rebuilt when a node has moved half of it (fragdem.contact.grid). Smaller means fewer
candidates per node (the cutoff is twice the depth limit + skin) and more frequent rebuilds; in a
brittle run the lists are rebuilt after every crack insertion anyway."""

CONTACT_MULTIPLICITY = 4
"""Contact springs a fragment corner may feel at once, for the contact limit of the time step."""

MAX_STEPS = 200_000_000
"""Refuse decks whose step count is beyond any practical run (usually a mistyped unit)."""
DT_INPUTS = {
    "eq27": "material.youngs_modulus, material.density and mesh.size",
    "eq26": "material.youngs_modulus, material.density, damping.stiffness_proportional and mesh.size",
    "contact": "interface.normal_stiffness, interface.shear_stiffness, material.density and mesh.size",
    "eq21": "material.viscoplastic.fluidity, material.youngs_modulus and material.cohesion",
}
"""The deck values that set each time-step limit, named when a limit gives an absurd step."""
WAVE_SPEED_RANGE = (1e-3, 1e6)
"""P-wave speeds [m/s] a deck may give (geomaterials: 1-7 km/s): outside, a unit slip is far
likelier than a material, and the stiffness or the time step would leave floating point."""
GROUP_TOLERANCE = 1e-9
"""Relative tolerance (of the layer length) for selecting nodes under the indenter."""


class ModelError(Exception):
    """The deck is valid on its own but cannot be turned into a model."""

    def __init__(self, errors: list[str]):
        super().__init__("; ".join(errors))
        self.errors = errors


@dataclass(frozen=True)
class Indenter:
    """Rigid indenter moving down at constant speed (SI units): a rectangle on a layer, or the
    upper jaw of a Brazilian disc, whose face is the loaded arc of the disc (radius
    ``jaw_radius``, centre ``jaw_radius`` below ``bottom_y``)."""

    centre_x: float
    width: float
    height: float
    bottom_y: float          # initial y of the bottom face [m] (on the layer's top surface; a jaw: the top of the disc)
    speed: float             # downward speed [m/s]
    bonded: bool             # True: nodes under it are tied to it; False: penalty contact (or a cushion)
    stop_travel: float       # travel after which it holds still [m]; inf = never
    jaw_radius: float = math.inf   # radius of a curved jaw face [m]; inf = the flat face of a rectangle
    cushioned: bool = False  # a disc's upper jaw pressing through a cushion (Model.cushion); bonded is False

    def polygon(self, travel: float) -> np.ndarray:
        """(k, 2) corners, counter-clockwise, after ``travel`` metres of downward motion: the
        rectangle (k = 4), or a jaw (its face the loaded arc, its top ``height`` above the
        arc's top), for drawing."""
        x0, x1 = self.centre_x - 0.5 * self.width, self.centre_x + 0.5 * self.width
        y0 = self.bottom_y - travel
        if math.isinf(self.jaw_radius):
            return np.array([[x0, y0], [x1, y0], [x1, y0 + self.height], [x0, y0 + self.height]])
        half_angle = math.asin(0.5 * self.width / self.jaw_radius)
        angles = 0.5 * math.pi + np.linspace(half_angle, -half_angle, 17)   # the arc, left to right
        face = np.column_stack([self.centre_x + self.jaw_radius * np.cos(angles),
                                y0 - self.jaw_radius + self.jaw_radius * np.sin(angles)])
        return np.vstack([face, [[x1, y0 + self.height], [x0, y0 + self.height]]])


@dataclass(frozen=True)
class Model:
    """Arrays and constants of one simulation. Shapes: n nodes, m elements, k contact nodes."""

    title: str
    seed: int
    mesh: Mesh
    mesh_description: str
    reference_nodes: np.ndarray     # (n, 2) float64 [m]
    triangles: np.ndarray           # (m, 3) int64
    area: np.ndarray                # (m,) float64 reference areas [m^2]
    grad_n: np.ndarray              # (m, 3, 2) float64 reference shape-function gradients [1/m]
    mass: np.ndarray                # (n,) float64 lumped mass [kg per m thickness]
    dof_kind: np.ndarray            # (n, 2) int8 FREE / FIXED / DRIVEN / PRESCRIBED
    quality: MeshQuality            # element shape measures of the mesh
    density: float
    youngs_modulus: float
    poissons_ratio: float
    lam: float
    mu: float
    alpha: float                    # mass-proportional damping [1/s]
    beta: float                     # stiffness-proportional damping [s]
    gravity: tuple[float, float]    # gravity vector (g_x, g_y) [m/s^2]
    normal_stiffness: float         # [Pa/m]
    shear_stiffness: float          # [Pa/m]
    friction: float
    adhesion: float                 # [Pa]
    indenter: Indenter | None
    dt: float
    dt_limits: dict[str, float]
    dt_governing: str
    safety: float
    n_steps: int
    end_time: float
    frame_steps: np.ndarray         # (frames+1,) int64 steps at which frames are written
    history_interval: int
    energy_tolerance: float
    checkpoint_steps: np.ndarray    # int64 frame steps after which the checkpoint is written
    scheme: str = "elastic"
    tensile_strength: StrengthLaw | None = None     # sigma_T(A) (eq 10)
    compressive_strength: StrengthLaw | None = None  # sigma_c(A) (eq 7), from eq 8 if not given
    friction_angle: float = 0.0                     # phi [rad] of the shear planes (eqs 7, 9)
    max_crack_speed: float = math.inf               # [m/s] (fracture.max_crack_speed)
    crack_delay: np.ndarray | None = None           # (m,) [s] longest edge / max_crack_speed
    strength_factor: np.ndarray | None = None       # (m,) Weibull factors on sigma_T, sigma_c (None: uniform)
    heterogeneity: dict | None = None               # the factors' distribution, modulus, reference area, seed
    cohesive: "CohesiveLaw | None" = None           # [fracture.cohesive] (None: the paper's scheme)
    contact_depth_limit: float = 0.0                # deepest accepted node-to-face penetration [m]
    contact_skin: float = 0.0                       # Verlet skin of the contact candidate lists [m]
    viscoplastic_parameters: np.ndarray | None = None  # (N_VP,) fragdem.kernels.enumerations VP_* slots
    softening: tuple[np.ndarray, ...] | None = None    # (k,) x 4: eps_eff, c [Pa], phi [rad], sigma_T factor
    cushion: "Cushion | None" = None                   # springs of a disc's cushioned jaws
    conditions: BoundaryConditions | None = None       # [[boundary.condition]] (fragdem.conditions)
    initial_stress: np.ndarray | None = None           # (m, 4) in-situ stress S0 of each element [Pa] (fragdem.initial)
    initial_strain_energy: float = 0.0                 # its strain energy E0 [J/m], given at t = 0
    initial_velocity: np.ndarray | None = None         # (n, 2) velocity of the free dofs at t = 0 [m/s]
    initial_summary: list[str] = field(default_factory=list)   # lines of ``fragdem validate``
    platens: tuple = ()                                # [[platen]] (fragdem.platens.Platen)
    notes: list[str] = field(default_factory=list)

    @property
    def fragmenting(self) -> bool:
        return self.scheme in ("brittle", "brittle-viscoplastic")

    @property
    def flows(self) -> bool:
        """Viscoplastic schemes: the elements carry a viscoplastic strain."""
        return self.scheme in ("viscoplastic", "brittle-viscoplastic")

    @property
    def node_capacity(self) -> int:
        """Nodes preallocated: every corner its own node once fully fragmented (3m)."""
        return 3 * self.n_elements if self.fragmenting else self.n_nodes

    @property
    def element_initial_stress(self) -> np.ndarray:
        """(m, 4) the elements' initial stress, or (0, 4) without one (for the step's bundle)."""
        return self.initial_stress if self.initial_stress is not None else np.zeros((0, 4))

    @property
    def n_nodes(self) -> int:
        return int(self.reference_nodes.shape[0])

    @property
    def n_elements(self) -> int:
        return int(self.triangles.shape[0])


def build_model(deck, deck_path: Path | None = None, mesh: tuple[Mesh, str] | None = None) -> Model:
    """Turn a validated Deck into a Model; raise ModelError for inconsistent combinations.
    ``mesh``: the (mesh, description) to use instead of the deck's (a resumed run's, from its
    checkpoint, so that it needs no mesh file)."""
    try:
        mesh, mesh_description = build_mesh(deck) if mesh is None else mesh
    except MeshError as error:
        raise ModelError([f"mesh: {message}" for message in error.errors]) from None
    nodes, triangles = mesh.nodes, mesh.triangles
    area, grad_n = shape_gradients(nodes, triangles)
    mat = deck.material
    density, e_mod, nu = mat.density, mat.youngs_modulus, mat.poissons_ratio
    lam = e_mod * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))
    mu = e_mod / (2.0 * (1.0 + nu))
    mass = np.bincount(triangles.ravel(), weights=np.repeat(density * area / 3.0, 3), minlength=nodes.shape[0])
    disc = deck.geometry.kind == "disc"
    if disc:
        dof_kind = disc_dof_kinds(mesh, deck.boundary.base, deck.indenter.width if deck.indenter else None)
    else:
        dof_kind = shorthand_dof_kinds(mesh, deck.boundary.base, deck.boundary.sides)
    xmin = nodes[:, 0].min()
    xmax, ymax = nodes.max(axis=0)
    errors: list[str] = []

    indenter = None
    contact_omega_sq = 0.0
    spec = deck.indenter
    if spec is not None:
        centre = spec.position if spec.position is not None else 0.5 * (xmin + xmax)
        if centre - 0.5 * spec.width < xmin or centre + 0.5 * spec.width > xmax:
            errors.append(f"indenter: width {spec.width:g} m centred at x = {centre:g} m does not fit on "
                          f"the layer top [{xmin:g}, {xmax:g}] m; reduce indenter.width or move indenter.position")
        stop = spec.stop_displacement if spec.stop_displacement is not None else math.inf
        if disc:
            # the upper jaw of the Brazilian test, bonded to the loaded arc; its face is the arc of
            # the circle centred at (D/2, D/2) (the top of the polygon may lie a sagitta below D)
            indenter = Indenter(centre, spec.width, spec.height, deck.geometry.diameter, spec.velocity,
                                spec.contact == "bonded", stop, jaw_radius=0.5 * deck.geometry.diameter,
                                cushioned=spec.contact == "cushioned")
        else:
            indenter = Indenter(centre, spec.width, spec.height, float(ymax), spec.velocity,
                                spec.contact == "bonded", stop)
        if indenter.bonded:
            if disc:
                under, _ = disc_jaw_nodes(nodes, mesh.groups["boundary"], spec.width)
            else:
                top = mesh.groups["top"]
                under = top[np.abs(nodes[top, 0] - centre) <= 0.5 * spec.width + GROUP_TOLERANCE * (xmax - xmin)]
            if under.size == 0:
                errors.append("indenter: no mesh node lies under the bonded indenter; refine mesh.size")
            dof_kind[under, :] = DRIVEN
        elif not indenter.cushioned:
            contact_nodes, tributary = outer_tributary_lengths(nodes, triangles)
            contact_omega_sq = float(np.max(deck.interface.normal_stiffness * tributary / mass[contact_nodes]))

    initial = deck.initial
    stress_at = None
    if initial is not None and initial.stress is not None:
        stress_at = stress_field(initial.stress, density, deck.solver.gravity, nu)
    conditions, condition_errors = build_conditions(deck, mesh, dof_kind, density, lam, mu, stress_at)
    errors += condition_errors
    platens, platen_errors = build_platens(deck, nodes, triangles)
    errors += platen_errors
    if platens:
        # a platen presses as the rigid indenter does (the same bound)
        contact_nodes, tributary = outer_tributary_lengths(nodes, triangles)
        contact_omega_sq = max(contact_omega_sq,
                               float(np.max(deck.interface.normal_stiffness * tributary / mass[contact_nodes])))

    cushion = None
    if disc and spec is not None and (spec.contact == "cushioned" or deck.boundary.base == "cushioned"):
        cushion = disc_cushion(nodes, triangles, mesh.groups["boundary"], spec.width, spec.cushion_stiffness,
                               upper=spec.contact == "cushioned", lower=deck.boundary.base == "cushioned")
        if cushion.element.size == 0:
            errors.append("indenter: no boundary edge lies on the cushioned arcs; refine mesh.size")

    bodies = body_labels(triangles)
    joints = vertex_only_joints(triangles, bodies)
    if joints.size:
        errors.append(f"mesh: node(s) {', '.join(str(i) for i in joints[:8])}"
                      f"{' ...' if joints.size > 8 else ''} join bodies at a single vertex (no shared "
                      f"edge); give each body its own nodes there or connect them along an edge")
    fracture = fracture_settings(deck, area)
    if deck.fracture.scheme in ("brittle", "brittle-viscoplastic") or np.unique(bodies).size > 1:
        # bodies in contact (fragments, or several meshed bodies): once fragmented, a node may
        # be one element's corner (mass rho A / 3) pressed by faces over up to one edge length;
        # the two passes together give a spring k_n l between two such corners, whose relative
        # motion has omega^2 = k_n l (1/m_1 + 1/m_2). Where fragments meet, a corner is pressed
        # by several bodies at once and the tributary-length blend adds stiffness of the same
        # order, so the bound takes CONTACT_MULTIPLICITY such springs (fewer let the brittle
        # indentation blow up locally once it had broken into a few hundred fragments)
        max_edge = float(np.max(np.linalg.norm(nodes[triangles] - nodes[np.roll(triangles, -1, axis=1)], axis=2)))
        corner_mass = float(np.min(density * area / 3.0))
        contact_omega_sq = max(contact_omega_sq, CONTACT_MULTIPLICITY * 2.0 * deck.interface.normal_stiffness
                               * max_edge / corner_mass)
        bond = fracture.get("cohesive")
        if bond is not None:
            # a cohesive crack holds each end's two nodes by up to K L / 2 (fragdem.fracture.cohesive);
            # a corner is an end of its element's two edges, so it feels two such springs, added
            # to the contact springs that act with them where a crack closes
            contact_omega_sq += 2.0 * (bond.stiffness * 0.5 * max_edge) * 2.0 / corner_mass
    if cushion is not None and cushion.element.size:
        # a cushioned node may also be pressed by contact springs: the stiffnesses add
        fragmenting = deck.fracture.scheme in ("brittle", "brittle-viscoplastic")
        contact_omega_sq += cushion.omega_sq(triangles, mass, density * area / 3.0 if fragmenting else None)

    quality = mesh_quality(mesh)
    c_p = p_wave_speed(e_mod, nu, density)
    if not (WAVE_SPEED_RANGE[0] <= c_p <= WAVE_SPEED_RANGE[1] and math.isfinite(mass.sum())):
        raise ModelError([f"material: youngs_modulus = {e_mod:g} Pa, poissons_ratio = {nu:g} and density = "
                          f"{density:g} kg/m^3 give a P-wave speed of {c_p:g} m/s, outside "
                          f"[{WAVE_SPEED_RANGE[0]:g}, {WAVE_SPEED_RANGE[1]:g}] m/s (rocks and ice: 1-7 km/s); "
                          f"check the units of material.youngs_modulus and material.density"] + errors)
    limits = time_step_limits(
        min_altitude=quality.min_altitude, eta=deck.solver.eta, c_p=c_p,
        omega_elements=max_element_frequency(grad_n, area, lam, mu, density),
        alpha=deck.damping.mass_proportional, beta=deck.damping.stiffness_proportional,
        contact_omega_sq=contact_omega_sq)
    viscoplastic = deck.material.viscoplastic
    if deck.fracture.scheme in ("viscoplastic", "brittle-viscoplastic") and viscoplastic.omega < 0.5:
        limits["eq21"] = viscoplastic_limit(e_mod, nu, mat.cohesion, mat.friction_angle or 0.0,
                                            viscoplastic.fluidity, viscoplastic.flow_function, viscoplastic.exponent)
    governing = min(limits, key=limits.get)
    stable = limits[governing]
    requested = deck.solver.time_step
    if requested == "auto":
        dt = deck.solver.safety * stable
    else:
        dt = float(requested)
        governing = "deck"
        if dt > stable:
            errors.append(f"solver.time_step = {dt:g} s: above the stable limit {stable:g} s "
                          f"({min(limits, key=limits.get)}); use \"auto\" or a step below the limit")
    end_time = deck.solver.end_time
    n_steps = max(1, math.ceil(end_time / dt * (1.0 - 1e-12)))
    if n_steps > MAX_STEPS:
        errors.append(f"solver: time step {dt:g} s (limit '{governing}') needs {n_steps:.3g} steps to reach "
                      f"end_time = {end_time:g} s (more than {MAX_STEPS:.0e}); check the units of "
                      f"{DT_INPUTS.get(governing, 'solver.time_step')}"
                      + (f", and solver.safety = {deck.solver.safety:g} (the step is safety x the limit "
                         f"{stable:g} s)" if governing != "deck" else ""))
    if errors:
        raise ModelError(errors)
    dt = end_time / n_steps
    platens = with_servo_gains(platens, dt, deck.interface.normal_stiffness)
    min_edge = float(np.min(np.linalg.norm(nodes[triangles] - nodes[np.roll(triangles, -1, axis=1)], axis=2)))
    longest_edge = np.max(np.linalg.norm(nodes[triangles] - nodes[np.roll(triangles, -1, axis=1)], axis=2), axis=1)
    # a crack crosses an element in (longest edge) / max_crack_speed at the fastest
    crack_delay = longest_edge / fracture["max_crack_speed"] if "max_crack_speed" in fracture else None
    frame_steps = np.unique(np.round(np.linspace(0, n_steps, deck.output.frames + 1)).astype(np.int64))
    history_interval = max(1, n_steps // deck.output.history_points)
    every = deck.output.checkpoint_frames
    checkpoint_steps = frame_steps[every::every] if every > 0 else np.zeros(0, np.int64)

    from fragdem.deck import unused_keys

    initial_stress = element_initial_stress(stress_at, nodes, triangles) if stress_at is not None else None
    initial_velocity = (velocity_field(initial.velocity, nodes, dof_kind)
                        if initial is not None and initial.velocity is not None else None)

    return Model(
        title=deck.meta.title, seed=deck.meta.seed, mesh=mesh, mesh_description=mesh_description,
        reference_nodes=nodes, triangles=triangles, area=area, grad_n=grad_n, mass=mass,
        dof_kind=dof_kind, quality=quality,
        density=density, youngs_modulus=e_mod, poissons_ratio=nu, lam=lam, mu=mu,
        alpha=deck.damping.mass_proportional, beta=deck.damping.stiffness_proportional,
        gravity=(deck.solver.gravity * math.sin(deck.solver.gravity_tilt),
                 -deck.solver.gravity * math.cos(deck.solver.gravity_tilt)), normal_stiffness=deck.interface.normal_stiffness,
        shear_stiffness=deck.interface.shear_stiffness, friction=deck.interface.friction,
        adhesion=deck.interface.adhesion, indenter=indenter, dt=dt, dt_limits=limits,
        dt_governing=governing, safety=deck.solver.safety, n_steps=n_steps, end_time=end_time,
        frame_steps=frame_steps, history_interval=history_interval,
        checkpoint_steps=checkpoint_steps,
        energy_tolerance=deck.solver.energy_tolerance, contact_depth_limit=CONTACT_DEPTH_LIMIT * min_edge,
        contact_skin=CONTACT_SKIN * min_edge, notes=list(unused_keys(deck)), crack_delay=crack_delay,
        cushion=cushion, conditions=conditions, initial_stress=initial_stress, initial_velocity=initial_velocity,
        initial_strain_energy=(initial_strain_energy(initial_stress, area, e_mod, nu) if initial_stress is not None
                               else 0.0), initial_summary=describe_initial(deck), platens=platens,
        **fracture, **viscoplastic_settings(deck))
