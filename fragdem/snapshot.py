"""What a snapshot reports: the state at t_s, its energy balance and its output fields.

A snapshot at step s reports the state at t_s: positions x_s, velocities
v_s = (v_{s-1/2} + v_{s+1/2}) / 2, stress at x_s, and the energy balance

    W_ext = W_indenter + W_gravity + E_kinetic(t = 0) [+ W_loads + W_velocities] [+ E_strain(t = 0)] {+ W_platens}
    error = W_ext - (E_kinetic + E_strain + E_contact + D_damping + D_friction + D_viscoplastic + D_insertion
                     [+ D_absorbed] (+ E_cohesive + D_fracture))

(E_contact includes the springs of a disc's cushioned jaws, W_indenter their work on the
upper jaw's travel; the bracketed terms are those of the boundary conditions, fragdem.conditions:
the work of the tractions and pressures, of the prescribed velocities, and the energy the
absorbing dashpots took out, formed only for a model with conditions so that the balance of
one without is summed exactly as before; E_strain(t = 0) the strain energy of an initial
stress, fragdem.initial, added only for a model with one, whose relative error is then
formed against the energy exchanged since t = 0: the larger of the two sides less E_strain(t = 0),
or E_kinetic; the braced term, the work of the rigid platens, likewise only for a model with
platens; the parenthesised terms, the cohesive cracks' stored and dissipated energy, only for a
model with cohesive cracks), with the leapfrog kinetic energy E_kinetic = v_{s-1/2} . M v_{s+1/2} / 2,
the form for which central differences conserve the energy of a linear system exactly (it
differs from |v_s|^2 M / 2 by O((omega dt)^2), which matters for stiff contact springs near
the limit). Taking a snapshot needs step s itself (v_{s+1/2} comes out of it), so the solver
copies x and v just before that step and calls these functions after it. They read the
state and compute no physics of their own beyond these sums.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fragdem.fracture.cohesive import crack_damage
from fragdem.fracture.fragments import canonical_labels
from fragdem.fracture.topology import elements_with_edge
from fragdem.kernels.elements import strain_energy
from fragdem.kernels.enumerations import (ABSORBED_ENERGY, ABSORBED_POWER_PLUS, CONTACT_ENERGY, CRACK_SHEAR,
                                          CRACK_TENSILE, EXTERNAL_WORK, FRICTION_ENERGY, INDENTER_FX, INDENTER_FY,
                                          INDENTER_SPEED, INSERTION_ENERGY, INTACT, LOAD_POWER_PLUS, LOAD_WORK,
                                          PL_POWER_PLUS, PL_WORK, POWER_PLUS, TRAVEL, VELOCITY_POWER_PLUS,
                                          VELOCITY_WORK, VH_DISSIPATION, VH_EFFECTIVE, VH_TENSILE_FACTOR)
from fragdem.kernels.stress import element_rotations
from fragdem.kernels.viscoplastic import yield_values
from fragdem.platens import platen_fields

ROUNDOFF_STRAIN = 1e-8
"""Energy scales below that of this uniform strain over the body are round-off: the relative
energy error is not formed below them (reference coordinates alone carry ~1e-16 strains)."""


@dataclass(frozen=True)
class Snapshot:
    """State and energy balance at t_n. Arrays are copies; energies in J per metre thickness."""

    step: int
    time: float
    x: np.ndarray                 # (n, 2) [m]
    reference_x: np.ndarray       # (n, 2) [m]
    node_origin: np.ndarray       # (n,) int64 original mesh vertex of each node (a split copy: its parent's)
    velocity: np.ndarray          # (n, 2) [m/s]
    mass: np.ndarray              # (n,) [kg/m]
    triangles: np.ndarray         # (m, 3) current node ids
    stress: np.ndarray            # (m, 4) [Pa]
    indenter_travel: float        # [m]
    indenter_force: float         # downward push of the indenter on the layer [N/m]
    indenter_force_x: float       # [N/m]
    kinetic_energy: float
    strain_energy: float
    contact_energy: float
    damping_energy: float
    friction_energy: float
    viscoplastic_energy: float    # viscoplastic dissipation
    insertion_energy: float       # contact energy removed by crack insertions at fixed positions
    external_work: float
    energy_error: float           # W_ext - sum of the energies above
    relative_energy_error: float  # |error| / max(|W_ext|, sum of energies)
    finite: bool                  # every position, velocity and stress is finite
    fragment: np.ndarray          # (m,) int64 fragment id of each element
    n_fragments: int
    fragment_area: np.ndarray     # (n_fragments,) reference areas [m^2]
    tensile_strength: np.ndarray  # (m,) current sigma_T [Pa], softened after flow (nan for non-fragmenting schemes)
    compressive_strength: np.ndarray  # (m,) current sigma_c [Pa]
    element_state: np.ndarray     # (m,) int8: 0 intact, 1 cracked in tension, 2 in shear, 3 both
    cracks: dict                  # edge arrays of the cracked edges: nodes (c,2), mode, time, misfit[, damage]
    crack_counts: tuple[int, int]  # (tensile, shear)
    yield_function: np.ndarray    # (m,) Mohr-Coulomb F (eq 5) [Pa] (nan for schemes without flow)
    vp_effective_strain: np.ndarray  # (m,) effective viscoplastic strain
    vp_strain: np.ndarray         # (m, 4) viscoplastic strain (xx, yy, zz, xy), global frame
    yielding: np.ndarray          # (m,) int8 1 where the material flows (rate not zero)
    load_work: float = 0.0        # work of the tractions and pressures (part of external_work)
    velocity_work: float = 0.0    # work of the prescribed velocities (part of external_work)
    absorbed_energy: float = 0.0  # taken out by the absorbing dashpots
    strength_factor: np.ndarray | None = None   # (m,) Weibull factors on the strengths (None: uniform)
    cohesive_energy: float = 0.0  # stored in the cohesive cracks' springs
    fracture_energy: float = 0.0  # dissipated by the cohesive cracks' softening
    platen_work: float = 0.0      # work of the rigid platens (part of external_work)
    platen_force: np.ndarray | None = None         # (P, 2) force of each platen on the model [N/m]
    platen_displacement: np.ndarray | None = None  # (P, 2) each platen's displacement from t = 0 [m]
    velocity_force: tuple[float, float] = (0.0, 0.0)  # sum of the prescribed velocities' reactions [N/m]


def velocity_force(conditions, reaction: np.ndarray) -> tuple[float, float]:
    """The force of the prescribed velocities on the model at t_s, read after step s: the sum
    of the reactions of their dofs (``conditions`` the step's Conditions bundle, on the current
    node ids)."""
    node, dof = conditions.velocity_node, conditions.velocity_dof
    return (float(np.sum(reaction[node[dof == 0], 0])), float(np.sum(reaction[node[dof == 1], 1])))


def energy_floor(model) -> float:
    """The energy scale below which the relative energy error is not formed (ROUNDOFF_STRAIN)."""
    return 0.5 * model.youngs_modulus * ROUNDOFF_STRAIN ** 2 * float(np.sum(model.area))


def energy_balance(model, state, x_n, v_before, initial_energy: float, floor: float,
                   cohesive_energy: np.ndarray | None = None) -> dict:
    """The energy terms of the balance at t_s (module docstring), after step s: ``x_n``,
    ``v_before`` the positions x_s and velocities v_{s-1/2} copied before it, ``state`` the
    State after it (v_{s+1/2}, the running scalars), ``initial_energy`` the kinetic energy
    given at t = 0 and ``floor`` the round-off scale (``energy_floor``), ``cohesive_energy``
    the cohesive cracks' stored and dissipated energy after step s (None without). Returns the
    Snapshot's energy fields, ``velocity`` v_s and ``finite``."""
    m, s = model, state
    n = x_n.shape[0]
    mass = s.mass[:n]
    v_after = s.v[:n]
    sc = s.scalars
    kinetic = 0.5 * float(np.sum(mass * np.einsum("ij,ij->i", v_before, v_after)))
    strain = float(strain_energy(s.stress, m.area, m.youngs_modulus, m.poissons_ratio))
    # the mass damping of step s counts with v_{s-1/2} only, as the external work does
    pending = 0.5 * m.dt * m.alpha * float(np.sum(mass * np.einsum("ij,ij->i", v_before, v_after)))
    damping = float(np.sum(s.elem_damping) + np.sum(s.node_damping[:n])) - pending
    friction = float(sc[FRICTION_ENERGY])
    # a sum, not np.dot: a BLAS call wakes BLAS's worker threads, which then spin on the
    # cores the step kernel needs (fragdem.run._single_threaded_blas)
    viscoplastic = float(np.sum(s.vp_history[:, VH_DISSIPATION] * m.area))
    contact = float(sc[CONTACT_ENERGY])
    gravity_work = float(np.sum(mass[:, None] * (x_n - s.reference_x[:n]) * np.asarray(m.gravity)))
    indenter_work = float(sc[EXTERNAL_WORK] - 0.5 * m.dt * sc[POWER_PLUS])
    external = indenter_work + gravity_work + initial_energy
    if m.initial_stress is not None:
        external += m.initial_strain_energy
    insertion = float(sc[INSERTION_ENERGY])
    held = kinetic + strain + contact + damping + friction + viscoplastic + insertion
    ledger = {}
    if m.conditions is not None:
        half = 0.5 * m.dt
        book = s.ledger
        ledger = {"load_work": float(book[LOAD_WORK] - half * book[LOAD_POWER_PLUS]),
                  "velocity_work": float(book[VELOCITY_WORK] - half * book[VELOCITY_POWER_PLUS]),
                  "absorbed_energy": float(book[ABSORBED_ENERGY] - half * book[ABSORBED_POWER_PLUS])}
        external += ledger["load_work"] + ledger["velocity_work"]
        held += ledger["absorbed_energy"]
    if cohesive_energy is not None:
        ledger["cohesive_energy"] = float(cohesive_energy[0])
        ledger["fracture_energy"] = float(cohesive_energy[1])
        held += ledger["cohesive_energy"] + ledger["fracture_energy"]
    if m.platens:
        platens = s.platen_state
        ledger["platen_work"] = float(np.sum(platens[:, PL_WORK] - 0.5 * m.dt * platens[:, PL_POWER_PLUS]))
        external += ledger["platen_work"]
    error = external - held
    scale = max(abs(external), held)
    if m.initial_stress is not None:
        # against the energy exchanged since t = 0: E0 of a deep in-situ stress can dwarf it
        scale = max(abs(external - m.initial_strain_energy), abs(held - m.initial_strain_energy), kinetic)
    relative = abs(error) / scale if scale > floor else 0.0
    velocity = 0.5 * (v_before + v_after)
    finite = bool(np.isfinite(x_n).all() and np.isfinite(velocity).all() and np.isfinite(s.stress).all()
                  and np.isfinite(error))
    return {"velocity": velocity, "kinetic_energy": kinetic, "strain_energy": strain, "contact_energy": contact,
            "damping_energy": damping, "friction_energy": friction, "viscoplastic_energy": viscoplastic,
            "insertion_energy": insertion, "external_work": external, "energy_error": error,
            "relative_energy_error": relative, "finite": finite, **ledger}


def crack_fields(topo, n_elements: int) -> dict:
    """The cracked edges (their nodes, mode, time and misfit), the crack counts and each
    element's state (0 intact, 1 cracked in tension, 2 in shear, 3 both)."""
    cracked = np.flatnonzero(topo.edge_state != INTACT)
    crack_side = topo.edge_elements[cracked, 0]
    local = np.argmax(topo.element_edges[crack_side] == cracked[:, None], axis=1)
    crack_nodes = np.column_stack([topo.triangles[crack_side, local], topo.triangles[crack_side, (local + 1) % 3]])
    modes = topo.edge_state[cracked]
    state_flags = np.zeros(n_elements, dtype=np.int8)
    for value, flag in ((CRACK_TENSILE, 1), (CRACK_SHEAR, 2)):
        edge_has = topo.edge_state == value
        state_flags |= np.where(elements_with_edge(edge_has, topo.element_edges), flag, 0).astype(np.int8)
    return {"element_state": state_flags,
            "cracks": {"nodes": crack_nodes, "mode": modes.copy(), "time": topo.edge_time[cracked].copy(),
                       "misfit": topo.edge_misfit[cracked].copy()},
            "crack_counts": (int(np.count_nonzero(modes == CRACK_TENSILE)),
                             int(np.count_nonzero(modes == CRACK_SHEAR)))}


def viscoplastic_fields(model, state, triangles, x_n, viscoplastic) -> dict:
    """Cell data of the viscoplastic schemes; eps_vp rotated to the global frame with the
    rotation of the last force evaluation (the one its stress used). ``viscoplastic`` the
    Viscoplastic bundle (parameters and softening tables)."""
    s, m = state, model
    if not m.flows:
        nan = np.full(m.n_elements, np.nan)
        return {"yield_function": nan, "vp_effective_strain": np.zeros(m.n_elements),
                "vp_strain": np.zeros((m.n_elements, 4)), "yielding": np.zeros(m.n_elements, np.int8)}
    c, sn = element_rotations(x_n, triangles, m.grad_n)
    vp = s.vp_strain
    cc, ss, cs = c * c, sn * sn, c * sn
    rotated = np.column_stack([cc * vp[:, 0] - 2 * cs * vp[:, 3] + ss * vp[:, 1],
                               ss * vp[:, 0] + 2 * cs * vp[:, 3] + cc * vp[:, 1], vp[:, 2],
                               cs * (vp[:, 0] - vp[:, 1]) + (cc - ss) * vp[:, 3]])
    yield_function = np.empty(m.n_elements)
    b = viscoplastic
    yield_values(s.stress, s.vp_history, b.params, b.soft_strain, b.soft_cohesion, b.soft_friction, b.soft_tensile,
                 yield_function)
    return {"yield_function": yield_function, "vp_effective_strain": s.vp_history[:, VH_EFFECTIVE].copy(),
            "vp_strain": rotated, "yielding": (np.abs(s.vp_rate).sum(axis=1) > 0).astype(np.int8)}


def solver_crack_fields(solver) -> dict:
    """The snapshot's crack fields (``crack_fields``), with cohesive cracks each crack's
    damage (``crack_damage``: 1 once it bounds fragments)."""
    topo, law = solver.topology, solver.model.cohesive
    fields = crack_fields(topo, solver.model.n_elements)
    if law is not None:
        cracked = np.flatnonzero(topo.edge_state != INTACT)
        fields["cracks"]["damage"] = crack_damage(solver.cohesive.table, cracked, float(law.stiffness))
    return fields


def solver_snapshot(solver, step: int, x_n: np.ndarray, v_before: np.ndarray) -> Snapshot:
    """The Snapshot of a Solver at t_step, read after the step that followed it: ``x_n`` the
    positions at t_step and ``v_before`` v_{step-1/2}, saved before that step. The fragments
    are numbered canonically (by lowest element): the bodies, or with cohesive cracks the
    fragments bounded by fully softened cracks (``solver.separation``)."""
    m, s, topo = solver.model, solver.state, solver.topology
    n = x_n.shape[0]
    balance = energy_balance(m, s, x_n, v_before, solver.initial_energy, solver.energy_floor,
                             solver.cohesive.totals() if solver.cohesive.active else None)
    fr, labels = solver.fracture, solver.fracture.fragment
    if solver.cohesive.active:
        sep = solver.separation
        fragment, order = canonical_labels(sep.label, sep.count)
        n_fragments, fragment_area = sep.count, sep.quanta[order] * solver.area_quantum
    else:
        fragment, order = canonical_labels(labels, solver.n_fragments)
        n_fragments, fragment_area = solver.n_fragments, solver.fragment_area[order]
    sc = s.scalars
    return Snapshot(
        step=step, time=step * m.dt, x=x_n, reference_x=s.reference_x[:n].copy(),
        node_origin=topo.node_origin[:n].copy(),
        mass=s.mass[:n].copy(), triangles=topo.triangles.copy(),
        stress=s.stress.copy(), indenter_travel=float(sc[TRAVEL] - sc[INDENTER_SPEED] * m.dt),
        indenter_force=-float(sc[INDENTER_FY]), indenter_force_x=float(sc[INDENTER_FX]),
        fragment=fragment, n_fragments=int(n_fragments), fragment_area=fragment_area,
        tensile_strength=fr.tensile_strength[labels] * s.vp_history[:, VH_TENSILE_FACTOR] * fr.strength_factor,
        compressive_strength=fr.compressive_strength[labels] * fr.strength_factor,
        strength_factor=m.strength_factor, **platen_fields(s.platen_state, m.dt),
        velocity_force=velocity_force(solver.conditions, s.reaction),
        **balance, **solver_crack_fields(solver),
        **viscoplastic_fields(m, s, topo.triangles, x_n, solver.viscoplastic))
