"""Cohesive cracks ([fracture.cohesive], docs/model.md "Cohesive cracks"): a traction-separation
law on every cracked edge, so that a crack dissipates a fracture energy G per unit length
instead of releasing its element's stress at once and for good.

Kinematics. Edge j with ends a, b lies between elements e1 (its first, on the side where the
edge runs a -> b counter-clockwise) and e2. Each end has a node in each element (the same
node at a crack tip that has not split). With m_a, m_b the mid-points of the ends' two nodes,
t = (m_b - m_a) / |m_b - m_a| and n = (t_y, -t_x) (e1's outward normal, towards e2), the
opening at end p is delta_p = x_p(e2) - x_p(e1), with parts s_n = delta_p . n and
s_t = delta_p . t, and the effective opening is s = sqrt(<s_n>^2 + beta^2 s_t^2) (<.> = max(0, .)).

Law (per end). The effective strength sigma_c is the effective traction on the edge when it
cracked, sqrt(<T_n>^2 + T_t^2 / beta^2), T = (the mean of its two elements' stress) . n. The
traction rises with slope K to sigma_c at delta_0 = sigma_c / K, then softens along
sigma_c z(D), D = (s_max - delta_0) / w in [0, 1], s_max the largest s so far (damage never
heals): z = 1 - D (``linear``, Camacho & Ortiz 1996) or the Evans-Marathe curve of Munjiza's
Y2D (``munjiza``). Below s_max the traction runs back to the origin:
T = kappa (<s_n> n + beta^2 s_t t), kappa = K before the peak, t_env(s_max) / s_max after, so
the stiffness never exceeds K (the stable step counts it). In compression (s_n < 0) the
normal part is the contact penalty's; the sliding part stays until the crack has softened.
The width w makes the whole curve dissipate exactly G: sigma_c delta_0 / 2 + sigma_c w
int_0^1 z = G (w = 2 (G - sigma_c delta_0 / 2) / sigma_c for the linear law; none, a drop
to zero at the peak, where G <= sigma_c^2 / (2 K): fragdem validate warns). G follows the
mode mix of the failure traction: G = G_I cos^2 psi + G_II sin^2 psi,
psi = atan2(|T_t| / beta, <T_n>).

Why the traction starts at zero and not at sigma_c. A law that starts at the failure
traction needs the faces rigidly bound until they open; with an explicit step that can only
afford a stiffness of the order of the contact penalty's, that is a pre-stretch of the
faces' springs by sigma_c / K, whose energy sigma_c^2 / (2 K) per unit length appears from
nothing at each insertion and is given back wherever a crack closes or slides back. With
K = k_n = 1e10 Pa/m that is E L / (K A) times the strain energy of an element of area A at
failure (14 for a right triangle with 0.05 m legs): the brittle indentation at 0.2 m (sigma_T
a constant 0.5 MPa) with pre-stretched faces booked 4.4 kJ/m of it against
6.0 kJ/m of fracture dissipation, and broke into 20% more fragments than without cohesive
cracks. Starting at zero, the element's stress drops at the crack as in the paper's scheme,
but only until the faces have opened by delta_0 (50 um for 0.5 MPa), and the energy the drop
releases is real strain energy, part of which the law then dissipates.

Energy, per end (tributary length L/2 of the reference length L):
    stored      U = kappa s^2 / 2
    dissipated  D = 0 before the peak; sigma_c delta_0 / 2 + sigma_c w Z(D) - t_env(s_max) s_max / 2
                after it, Z(D) = int_0^D z: G once the end has fully softened.
The forces are the exact gradient of U in every node position (the frame n, t turns with
the ends), so unloading and reloading conserve energy.

Fully softened edges. Once both ends of an edge are at D = 1 (or it has no strength) it
carries nothing and never will: ``cohesive_forces`` counts such edges, the step ends, and the
solver moves them out of the list the law runs over (``retire_softened``, their dissipation G L
into a running sum) and splits the fragments they now bound (fragdem.fracture.separation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from fragdem.kernels.enumerations import (COH_LENGTH, COH_PEAK_A, COH_STRENGTH, COH_WIDTH, COHESIVE_LINEAR,
                                          N_COH)
from fragdem.kernels.options import JIT_FLAGS
from fragdem.kernels.options import unsigned as _u

MUNJIZA_A = 0.63
MUNJIZA_B = 1.8
MUNJIZA_C = 6.0
"""Parameters a, b, c of the Evans-Marathe softening curve as Y2D uses them (Munjiza 2004)."""

@dataclass(frozen=True)
class CohesiveLaw:
    """The model's [fracture.cohesive]: ``law`` (COHESIVE_LINEAR / COHESIVE_MUNJIZA), G_I and
    G_II [J/m^2], beta, the stiffness K [Pa/m] below the peak, and int_0^1 z (``softening_area``)."""

    law: int
    tensile_energy: float
    shear_energy: float
    beta: float
    stiffness: float
    area: float

    @property
    def name(self) -> str:
        return "linear" if self.law == COHESIVE_LINEAR else "munjiza"

    def cohesive_length(self, youngs_modulus: float, strength: float) -> float:
        """E G_I / sigma^2 [m]: the length of the softening zone ahead of a crack tip, which
        the mesh must resolve (a few elements) for the dissipated energy to converge."""
        return youngs_modulus * self.tensile_energy / strength ** 2


SOFTENING_POINTS = 4096
"""Intervals of the tabulated cumulative integral Z(D) of the munjiza curve (``softening_table``):
linear interpolation between them errs by ~1e-9 of G."""


def munjiza_curve(damage):
    """z(D) = [1 - (a + b - 1)/(a + b) exp(D (a + c b) / ((a + b)(1 - a - b)))] [a (1 - D) + b (1 - D)^c]:
    1 at D = 0, 0 at D = 1."""
    a, b, c = MUNJIZA_A, MUNJIZA_B, MUNJIZA_C
    damage = np.asarray(damage, dtype=np.float64)
    front = 1.0 - (a + b - 1.0) / (a + b) * np.exp(damage * (a + c * b) / ((a + b) * (1.0 - a - b)))
    return front * (a * (1.0 - damage) + b * (1.0 - damage) ** c)


def softening_table(law: int) -> np.ndarray:
    """(SOFTENING_POINTS + 1,) Z(D_k) = int_0^{D_k} z, D_k = k / SOFTENING_POINTS, for the munjiza
    law (Simpson's rule on each interval, with its mid-point); a placeholder for the linear law,
    whose Z = D - D^2 / 2 is exact."""
    if law == COHESIVE_LINEAR:
        return np.zeros(1)
    nodes = np.linspace(0.0, 1.0, SOFTENING_POINTS + 1)
    mids = 0.5 * (nodes[1:] + nodes[:-1])
    z, zm = munjiza_curve(nodes), munjiza_curve(mids)
    pieces = (z[:-1] + 4.0 * zm + z[1:]) / (6.0 * SOFTENING_POINTS)
    return np.concatenate([[0.0], np.cumsum(pieces)])


def softening_area(law: int) -> float:
    """int_0^1 z dD: 1/2 for the linear law, about 0.387 for the munjiza curve."""
    return 0.5 if law == COHESIVE_LINEAR else float(softening_table(law)[-1])


@njit(inline="always", **JIT_FLAGS)
def _envelope(law, damage, table):
    """(z(D), Z(D)) of the law at damage D in [0, 1]."""
    if law == COHESIVE_LINEAR:
        return 1.0 - damage, damage - 0.5 * damage * damage
    a = MUNJIZA_A
    b = MUNJIZA_B
    c = MUNJIZA_C
    front = 1.0 - (a + b - 1.0) / (a + b) * math.exp(damage * (a + c * b) / ((a + b) * (1.0 - a - b)))
    z = front * (a * (1.0 - damage) + b * (1.0 - damage) ** c)
    points = table.shape[0] - 1
    where = damage * points
    k = min(int(where), points - 1)
    frac = where - k
    return z, table[k] + frac * (table[k + 1] - table[k])


@njit(inline="always", **JIT_FLAGS)
def _end_stretch(x, p1, p2, nx, ny, tx, ty, beta):
    """(delta_x, delta_y, s_n, s_t, s) of one end: its opening, the opening's parts and the
    effective opening."""
    dx = x[_u(p2), 0] - x[_u(p1), 0]
    dy = x[_u(p2), 1] - x[_u(p1), 1]
    s_n = dx * nx + dy * ny
    s_t = dx * tx + dy * ty
    positive = max(s_n, 0.0)
    return dx, dy, s_n, s_t, math.sqrt(positive * positive + beta * beta * s_t * s_t)


@njit(inline="always", **JIT_FLAGS)
def _softened(peak, delta_0, width):
    """Whether an end whose largest effective opening is ``peak`` has fully softened (D >= 1;
    a law without width drops to zero traction as soon as it passes its peak)."""
    if peak <= delta_0:
        return False
    return width <= 0.0 or (peak - delta_0) / width >= 1.0


@njit(**JIT_FLAGS)
def cohesive_forces(x, triangles, edges, elements, corners, table, law, stiffness, beta, softening, force):
    """Add the cohesive forces of ``edges`` at positions x (n, 2) to force (n, 2); advance each
    end's s_max in ``table`` (E, N_COH) in place; return (stored, dissipated) [J/m] summed over
    the edges (module docstring) and how many of them have fully softened at both ends (an
    edge without strength counts: it carries nothing). Serial, in edge order, so the sums do
    not depend on the thread count."""
    stored = 0.0
    dissipated = 0.0
    separated = 0
    for q in range(edges.shape[0]):
        j = edges[q]
        e1 = elements[j, 0]
        e2 = elements[j, 1]
        a1 = triangles[e1, corners[j, 0]]
        b1 = triangles[e1, corners[j, 1]]
        a2 = triangles[e2, corners[j, 2]]
        b2 = triangles[e2, corners[j, 3]]
        strength = table[j, COH_STRENGTH]
        width = table[j, COH_WIDTH]
        half_length = 0.5 * table[j, COH_LENGTH]
        if not strength > 0.0:
            separated += 1
            continue
        delta_0 = strength / stiffness
        mx = 0.5 * (x[b1, 0] + x[b2, 0]) - 0.5 * (x[a1, 0] + x[a2, 0])
        my = 0.5 * (x[b1, 1] + x[b2, 1]) - 0.5 * (x[a1, 1] + x[a2, 1])
        span = math.sqrt(mx * mx + my * my)
        if not span > 0.0:
            continue
        tx = mx / span
        ty = my / span
        nx = ty
        ny = -tx
        gnx = 0.0               # dU/dn and dU/dt at fixed openings, for the frame's gradient
        gny = 0.0
        gtx = 0.0
        gty = 0.0
        softened_ends = 0
        for end in range(2):
            p1 = a1 if end == 0 else b1
            p2 = a2 if end == 0 else b2
            column = COH_PEAK_A + end
            dx, dy, s_n, s_t, s = _end_stretch(x, p1, p2, nx, ny, tx, ty, beta)
            peak = max(table[j, column], s)
            table[j, column] = peak
            if peak <= delta_0:                     # before the peak: elastic
                kappa = stiffness
            elif _softened(peak, delta_0, width):
                dissipated += half_length * _full_dissipation(law, strength, delta_0, width, softening)
                softened_ends += 1
                continue
            else:
                damage = (peak - delta_0) / width
                z, area = _envelope(law, damage, softening)
                envelope = strength * z
                kappa = envelope / peak
                dissipated += half_length * (0.5 * strength * delta_0 + strength * width * area - 0.5 * envelope * peak)
            stored += half_length * 0.5 * kappa * s * s
            # dU/d(delta) = (L/2) kappa (<s_n> n + beta^2 s_t t): - on the e2 node, + on the e1 node
            cn = half_length * kappa * max(s_n, 0.0)
            ct = half_length * kappa * beta * beta * s_t
            gx = cn * nx + ct * tx
            gy = cn * ny + ct * ty
            force[p2, 0] -= gx
            force[p2, 1] -= gy
            force[p1, 0] += gx
            force[p1, 1] += gy
            gnx += cn * dx
            gny += cn * dy
            gtx += ct * dx
            gty += ct * dy
        if softened_ends == 2:
            separated += 1
        # the frame turns with d = m_b - m_a: dt/dd = (I - t t) / |d|, n = R t with R v = (v_y, -v_x),
        # so dU/dd = (I - t t)(G_t + R^T G_n) / |d|, R^T v = (-v_y, v_x); d moves with half of each node
        vx = gtx - gny
        vy = gty + gnx
        along = vx * tx + vy * ty
        hx = 0.5 * (vx - along * tx) / span
        hy = 0.5 * (vy - along * ty) / span
        force[b1, 0] -= hx
        force[b1, 1] -= hy
        force[b2, 0] -= hx
        force[b2, 1] -= hy
        force[a1, 0] += hx
        force[a1, 1] += hy
        force[a2, 0] += hx
        force[a2, 1] += hy
    return stored, dissipated, separated


@njit(inline="always", **JIT_FLAGS)
def _full_dissipation(law, strength, delta_0, width, softening):
    """What an end dissipates per unit length once fully softened: sigma_c delta_0 / 2 +
    sigma_c w Z(1), G by the choice of w (``softening_width``)."""
    z, area = _envelope(law, 1.0, softening)
    return 0.5 * strength * delta_0 + strength * width * area


@njit(**JIT_FLAGS)
def retire_softened(live, count, table, law, stiffness, softening, separated):
    """Move the edges of ``live[:count]`` that have fully softened at both ends (or carry no
    strength) out of it, keeping the others' order, and write them, in order, to
    ``separated``. Returns (the live count after, how many moved, what they dissipated
    [J/m], summed in the order ``cohesive_forces`` sums it per edge)."""
    kept = 0
    moved = 0
    dissipated = 0.0
    for q in range(count):
        j = live[q]
        strength = table[j, COH_STRENGTH]
        width = table[j, COH_WIDTH]
        if strength > 0.0:
            delta_0 = strength / stiffness
            done = (_softened(table[j, COH_PEAK_A], delta_0, width)
                    and _softened(table[j, COH_PEAK_A + 1], delta_0, width))
            if done:
                per_end = 0.5 * table[j, COH_LENGTH] * _full_dissipation(law, strength, delta_0, width, softening)
                dissipated += per_end
                dissipated += per_end
        else:
            done = True
        if done:
            separated[moved] = j
            moved += 1
        else:
            live[kept] = j
            kept += 1
    return kept, moved, dissipated


def crack_damage(table: np.ndarray, edges: np.ndarray, stiffness: float) -> np.ndarray:
    """(k,) the damage of ``edges``' cracks, the smaller of their two ends' D = (s_max - delta_0) / w
    clipped to [0, 1]: 1 once the crack has fully softened (it then bounds fragments), 0 up to
    the peak. A crack without strength, or past a peak without width, is at 1."""
    rows = table[np.asarray(edges, dtype=np.int64)]
    strength, width = rows[:, COH_STRENGTH], rows[:, COH_WIDTH]
    delta_0 = strength / stiffness
    ends = []
    for column in (COH_PEAK_A, COH_PEAK_A + 1):
        past = rows[:, column] - delta_0
        with np.errstate(divide="ignore", invalid="ignore"):
            damage = np.where(width > 0.0, past / width, np.where(past > 0.0, 1.0, 0.0))
        ends.append(np.clip(damage, 0.0, 1.0))
    return np.where(strength > 0.0, np.minimum(ends[0], ends[1]), 1.0)


def edge_corners(vertex_of_corner: np.ndarray, edges: np.ndarray, element_edges: np.ndarray,
                 edge_elements: np.ndarray) -> np.ndarray:
    """(E, 4) int64 per edge with two elements: the corners of its ends a, b in its first element
    e1 (a -> b being e1's local edge, counter-clockwise), then in its second; -1 for boundary
    edges."""
    n_edges = edges.shape[0]
    out = np.full((n_edges, 4), -1, np.int64)
    inner = np.flatnonzero(edge_elements[:, 1] >= 0)
    e1, e2 = edge_elements[inner, 0], edge_elements[inner, 1]
    local = np.argmax(element_edges[e1] == inner[:, None], axis=1)
    out[inner, 0] = local
    out[inner, 1] = (local + 1) % 3
    vertex_a = vertex_of_corner[e1, local]
    vertex_b = vertex_of_corner[e1, (local + 1) % 3]
    out[inner, 2] = np.argmax(vertex_of_corner[e2] == vertex_a[:, None], axis=1)
    out[inner, 3] = np.argmax(vertex_of_corner[e2] == vertex_b[:, None], axis=1)
    return out


def open_cohesive_edges(new_edges: np.ndarray, table: np.ndarray, x: np.ndarray, triangles: np.ndarray,
                        elements: np.ndarray, corners: np.ndarray, stress: np.ndarray, reference_x: np.ndarray,
                        settings) -> None:
    """Fill the table rows of the edges that have just cracked: the effective strength and
    the mode mix from the traction of their elements' mean stress (m, 4) on them at positions
    x, the softening width that makes the law dissipate G (module docstring), no damage yet,
    and the reference length. ``settings``: the model's CohesiveLaw."""
    j = np.asarray(new_edges, dtype=np.int64)
    if j.size == 0:
        return
    e1, e2 = elements[j, 0], elements[j, 1]
    a = triangles[e1, corners[j, 0]]
    b = triangles[e1, corners[j, 1]]
    span = x[b] - x[a]
    t = span / np.linalg.norm(span, axis=1)[:, None]
    n = np.column_stack([t[:, 1], -t[:, 0]])
    mean = 0.5 * (stress[e1] + stress[e2])
    sxx, syy, sxy = mean[:, 0], mean[:, 1], mean[:, 3]
    traction = np.column_stack([sxx * n[:, 0] + sxy * n[:, 1], sxy * n[:, 0] + syy * n[:, 1]])
    t_n = np.einsum("ij,ij->i", traction, n)
    t_t = np.einsum("ij,ij->i", traction, t)
    beta = settings.beta
    opening = np.maximum(t_n, 0.0)
    # beta = 0: the law sees the normal opening only; sliding carries no cohesive traction
    sliding = np.abs(t_t) / beta if beta > 0.0 else np.zeros_like(t_t)
    strength = np.hypot(opening, sliding)
    mix = np.arctan2(sliding, opening)
    energy = settings.tensile_energy * np.cos(mix) ** 2 + settings.shear_energy * np.sin(mix) ** 2
    rows = np.zeros((j.size, N_COH))
    rows[:, COH_STRENGTH] = strength
    rows[:, COH_WIDTH] = softening_width(energy, strength, settings)
    ends = reference_x[b] - reference_x[a]
    rows[:, COH_LENGTH] = np.linalg.norm(ends, axis=1)
    table[j] = rows


def softening_width(energy, strength, settings):
    """w such that the law dissipates ``energy`` G at effective strength sigma_c:
    sigma_c^2 / (2 K) + sigma_c w int_0^1 z = G; 0 where the elastic part alone holds G or
    more (the traction then drops to zero at the peak)."""
    energy = np.asarray(energy, dtype=np.float64)
    strength = np.asarray(strength, dtype=np.float64)
    elastic = 0.5 * strength * strength / settings.stiffness
    with np.errstate(divide="ignore", invalid="ignore"):
        width = np.where(strength > 0.0, (energy - elastic) / (strength * settings.area), 0.0)
    return np.maximum(width, 0.0)
