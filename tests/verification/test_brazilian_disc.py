"""Brazilian (indirect tension) test of a disc between jaws, bonded or cushioned (verification).

References. Hondros (1959): a disc of diameter D loaded by a radial pressure over two
opposite arcs of half-angle a, of resultant P per unit thickness, has at its centre

    sigma_xx = 2 P / (pi D) f,   sigma_yy = -2 P / (pi D) (sin 2a + a) / sin a,
    f = (sin 2a - a) / sin a

(tension positive; the superposition of diametral point-load pairs at angles phi in
[-a, a], each giving (2 dP / (pi D)) (2 cos 2 phi - 1) at the centre, with
dP = p R cos(phi) dphi; Hondros writes P = p a D, which changes f by a / sin a - 1 = 0.17%
here). For any distribution of radial forces F_i at angles phi_i the same superposition gives
f = sum F_i (2 cos 2 phi_i - 1) / sum F_i cos phi_i. A rigid jaw does not press uniformly: its
pressure rises towards the arc ends (the rigid-punch singularity), and with the whole load at
the ends f would be 2 cos 2a - 1, so the centre stress of a rigid jaw lies between the two. The
disc splits at the centre when sigma_xx = sigma_T, at P = sigma_T pi D / (2 f) (= sigma_T pi D / 2
for a point load).

Bonded jaws (the first two tests). The disc (D = 1 m, unstructured mesh of size D/40) is
loaded through jaws bonded to arcs of chord 0.1 m (2a = 11.5 deg): the upper one is the
indenter, the lower one boundary.base. The elements beside the jaw edges carry the rigid jaw's
stress singularity: in the static solution their s_max is 3.4, 6.1 and 4.4 times Hondros'
centre stress on meshes of D/40, D/60 and D/80 (it does not converge), so they reach sigma_T
first, at 0.30, 0.16 and 0.23 of the Brazilian load, and cracks run in from the jaw edges
before the centre is loaded to sigma_T. The tests check the parts that are right: the elastic
field, and that the first crack forms exactly where and when the static solution says.

Cushioned jaws (the other tests): each arc node pressed by a compression-only radial spring
whose stiffness tapers as k_c (1 - (s/a)^2) along the chord (fragdem.kernels.cushion), a
parabolic pressure that vanishes at the arc ends. On the 0.1 m arcs that is not enough on a
uniform mesh: the jaw pressure is about 24 times the centre stress (p_0 / sigma_c = 3 pi D / (8 a)),
and the CST elements just outside the arc ends and under the jaws carry a few per cent of it as
spurious tension, s_max = 1.6, 1.5, 1.7 and 1.5 times the centre value in the static solution
on D/40, D/30, D/60 and D/80 meshes (first crack beside a jaw at 0.63 of the Brazilian load on
D/40; the disc then splits at 0.65 of it). Arcs of chord 0.2 m (2a = 23.1 deg, the angle at
which the flattened Brazilian disc of Wang et al. 2004 is recommended to start cracking at the
centre) halve the pressure and quarter its gradient: the near-jaw elements fall to 0.57-0.84 of
the centre value and the largest s_max lies on the loaded diameter. What is left is the
element criterion's own scatter along the diameter, where Hondros' sigma_xx stays within 5% of
its centre value up to r = D/5 (and 10% up to D/4): the weakest element is 1.11, 1.10 and 1.05
times the mean centre stress on D/30, D/40 and D/60 meshes, off the centre (r = 0.21, 0.23 and
0.15 m).
"""

import math
import time

import numpy as np
import pytest

from fragdem.kernels.enumerations import CU_NX, CU_NY, CU_STIFFNESS, CU_UPPER, DRIVEN, FIXED, INTACT
from fragdem.solver import Solver
from fragdem.kernels.enumerations import INDENTER_FY, TIME, TRAVEL
from tests.conftest import load_model
from tests.verification.static_fe import driven_supports, solve_cushioned, solve_prescribed, stiffness_matrix

DIAMETER = 1.0
JAW_WIDTH = 0.1
TENSILE_STRENGTH = 1e6
HALF_ANGLE = math.asin(JAW_WIDTH / DIAMETER)
HONDROS = (math.sin(2 * HALF_ANGLE) - HALF_ANGLE) / math.sin(HALF_ANGLE)   # uniform pressure over the arc
END_LOADED = 2 * math.cos(2 * HALF_ANGLE) - 1                             # all of it at the arc ends

DISC = """\
[meta]
seed = 1
[geometry]
kind = "disc"
diameter = "{diameter} m"
[mesh]
kind = "unstructured"
size = "{size} m"
[material]
density = "2000 kg/m^3"
youngs_modulus = "3500 MPa"
poissons_ratio = 0.35
cohesion = "10 MPa"
friction_angle = "30 deg"
[fracture]
scheme = "{scheme}"
tensile_strength = {{ law = "constant", value = "{sigma_t} Pa" }}
compressive_strength = {{ law = "constant", value = "100 MPa" }}
[indenter]
width = "{width} m"
velocity = "{velocity} m/s"
contact = "{contact}"
{cushion}
{stop}
[boundary]
base = "{contact}"
[damping]
mass_proportional = "{alpha} 1/s"
stiffness_proportional = "{beta} s"
[solver]
end_time = "{end_time} s"
"""


def disc_model(tmp_path, scheme="brittle", size=0.025, velocity=0.02, alpha=0.0, beta=5e-7, end_time=0.05,
               stop=None, width=JAW_WIDTH, cushion=None):
    """The disc between two bonded jaws, or two cushioned ones of stiffness ``cushion`` [Pa/m]."""
    text = DISC.format(diameter=DIAMETER, size=size, scheme=scheme, sigma_t=TENSILE_STRENGTH, width=width,
                       velocity=velocity, stop="" if stop is None else f'stop_displacement = "{stop} m"',
                       alpha=alpha, beta=beta, end_time=end_time,
                       contact="bonded" if cushion is None else "cushioned",
                       cushion="" if cushion is None else f'cushion_stiffness = "{cushion:g} Pa/m"')
    return load_model(text, tmp_path)[1]


def centroids(model):
    """Element centroids relative to the disc centre, (m, 2) [m]."""
    return model.reference_nodes[model.triangles].mean(axis=1) - 0.5 * DIAMETER


def point_load_sxx(xy, force):
    """sigma_xx [Pa] of the diametral point-load solution (Frocht) at xy (k, 2), for a load
    ``force`` [N/m] on the vertical diameter (tension positive)."""
    x, y, r = xy[:, 0], xy[:, 1], 0.5 * DIAMETER
    above, below = x * x + (r - y) ** 2, x * x + (r + y) ** 2
    return 2 * force / (math.pi * DIAMETER) - 2 * force / math.pi * (x * x * (r - y) / above ** 2
                                                                      + x * x * (r + y) / below ** 2)


@pytest.mark.slow
def test_centre_stress_under_bonded_jaws_is_hondros(tmp_path):
    """Elastic disc, jaws driven 20 um and held, heavy mass damping until static
    (KE < 1e-10 of the strain energy): over the central elements (r < R/10), sigma_xx
    relative to the point-load field at the same centroids (which carries the -1% fall of
    sigma_xx along the horizontal diameter) is the factor f, between the rigid jaw's limits
    2 cos 2a - 1 = 0.960 and Hondros' uniform pressure 0.988, with 1% for the mesh (D/40,
    D/60 and D/80 give 0.960, 0.963, 0.964); sigma_yy / sigma_xx is Hondros' -3.03 within 3%
    (measured -3.07). The lower jaw's reaction balances the upper jaw's force."""
    model = disc_model(tmp_path, scheme="elastic", velocity=0.05, alpha=1500.0, beta=0.0, end_time=0.03, stop=2e-5)
    solver = Solver(model)
    snap = solver.snapshot_at(model.n_steps)
    assert snap.kinetic_energy < 1e-10 * snap.strain_energy
    force = snap.indenter_force
    xy = centroids(model)
    central = np.hypot(xy[:, 0], xy[:, 1]) < 0.05 * DIAMETER
    area = model.area[central]
    sxx = np.sum(area * snap.stress[central, 0]) / area.sum()
    syy = np.sum(area * snap.stress[central, 1]) / area.sum()
    factor = sxx / (np.sum(area * point_load_sxx(xy[central], force)) / area.sum())
    fixed = np.flatnonzero(model.dof_kind[:, 1] == FIXED)
    base_reaction = solver.state.reaction[fixed, 1].sum()
    print(f"P = {force:.5g} N/m; centre factor {factor:.4f} (rigid-jaw limits {END_LOADED:.4f} to "
          f"{HONDROS:.4f}); syy/sxx {syy / sxx:.4f} (Hondros {-(math.sin(2 * HALF_ANGLE) + HALF_ANGLE) / (math.sin(2 * HALF_ANGLE) - HALF_ANGLE):.4f}); "
          f"base reaction {base_reaction:.5g} N/m over {central.sum()} central elements")
    assert force > 0
    assert END_LOADED - 0.01 <= factor <= HONDROS + 0.01
    hondros_ratio = -(math.sin(2 * HALF_ANGLE) + HALF_ANGLE) / (math.sin(2 * HALF_ANGLE) - HALF_ANGLE)
    assert syy / sxx == pytest.approx(hondros_ratio, rel=0.03)
    assert base_reaction == pytest.approx(force, rel=1e-6)


def element_stresses(model, displacement):
    """Small-strain plane-strain stresses (xx, yy, xy) of each element, (m, 3) [Pa], from nodal
    displacements (2n,) [m] (written here, independently of the fragdem kernels)."""
    e, nu = model.youngs_modulus, model.poissons_ratio
    p = model.reference_nodes[model.triangles]
    x, y = p[..., 0], p[..., 1]
    two_area = (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0])
    b = np.stack([y[:, 1] - y[:, 2], y[:, 2] - y[:, 0], y[:, 0] - y[:, 1]], axis=1) / two_area[:, None]
    c = np.stack([x[:, 2] - x[:, 1], x[:, 0] - x[:, 2], x[:, 1] - x[:, 0]], axis=1) / two_area[:, None]
    ux, uy = displacement[2 * model.triangles], displacement[2 * model.triangles + 1]
    exx, eyy, gxy = (b * ux).sum(1), (c * uy).sum(1), (c * ux + b * uy).sum(1)
    lam, mu = e * nu / ((1 + nu) * (1 - 2 * nu)), e / (2 * (1 + nu))
    return np.column_stack([lam * (exx + eyy) + 2 * mu * exx, lam * (exx + eyy) + 2 * mu * eyy, mu * gxy])


@pytest.mark.slow
def test_first_crack_where_and_when_the_static_solution_reaches_sigma_t(tmp_path):
    """Brittle disc, upper jaw driven at 0.02 m/s (the first crack comes after about 20
    transits of the P wave across the disc; light stiffness damping): the first crack forms
    in the element whose static s_max per unit load is the largest (an independent static
    FE solve on the same mesh with the same jaws, scipy sparse), at the load that brings it
    to sigma_T, within 3% (the dynamic overshoot of the started jaw: rho c_p v = 0.07 MPa,
    7% of sigma_T at the wave front, damped and spread by the time it is reached). That
    element lies beside a jaw edge, and the load is about 0.3 of sigma_T pi D / (2 f)."""
    model = disc_model(tmp_path, velocity=0.02)
    k = stiffness_matrix(model.reference_nodes, model.triangles, model.youngs_modulus, model.poissons_ratio)
    travel = 1e-4
    prescribed, driven = driven_supports(model.dof_kind, FIXED, DRIVEN, travel)
    u, reaction = solve_prescribed(k, prescribed)
    static_force = -reaction[2 * driven + 1].sum()
    stress = element_stresses(model, u)
    s_max = 0.5 * (stress[:, 0] + stress[:, 1]) + np.hypot(0.5 * (stress[:, 0] - stress[:, 1]), stress[:, 2])
    weakest = int(np.argmax(s_max))
    predicted = TENSILE_STRENGTH * static_force / s_max[weakest]

    solver = Solver(model)
    # no crack up to 90% of the predicted travel (the force is linear in it), then step by step
    onset_steps = travel * predicted / static_force / model.indenter.speed / model.dt
    solver.advance(int(0.9 * onset_steps))
    assert solver.crack_count == 0 and not solver.pending_failures
    force = None
    for _ in range(model.n_steps - solver.state.step):
        solver.advance(1)
        if solver.pending_failures:
            force = -solver.state.scalars[INDENTER_FY]
            break
    assert force is not None, "no crack within the run"
    failing = np.flatnonzero(solver.fracture.mode != 0)
    where = centroids(model)[weakest]
    brazilian = TENSILE_STRENGTH * math.pi * DIAMETER / (2 * HONDROS)
    print(f"first crack at {force:.5g} N/m, static prediction {predicted:.5g} N/m ({force / predicted - 1:+.2%}), "
          f"{force / brazilian:.3f} of the Brazilian load; static weakest element {weakest} at ({where[0]:.4f}, "
          f"{where[1]:.4f}) m, failing {failing.tolist()}")
    assert force == pytest.approx(predicted, rel=0.03)
    assert weakest in failing
    # beside a jaw edge, not at the centre: the rigid jaw's singularity, not the Brazilian stress
    assert abs(abs(where[0]) - 0.5 * JAW_WIDTH) < 0.05 * DIAMETER and abs(where[1]) > 0.4 * DIAMETER


# --- cushioned jaws ------------------------------------------------------------------------

CUSHION_WIDTH = 0.2             # chord of the cushioned arcs [m] (2a = 23.1 deg)
CUSHION_STIFFNESS = 1e10        # k_c [Pa/m]: half of E / ((1 - nu^2) width), softer than the disc under the jaw
CUSHION_SIZE = 1 / 30           # mesh size [m]
CUSHION_SPEED = 0.1             # jaw speed [m/s]: the peak comes at 34 ms, seven periods of the disc's bounce on
                                # the cushions (4.8 ms) and 100 P-wave transits
CUSHION_BETA = 5e-6             # stiffness damping [s], see cushioned_run


def cushion_data(solver):
    """(nodes, data, spring forces on the disc (c, 2) [N/m]) of the cushions at the current state."""
    s = solver.state
    nodes, data = solver.loading.cushion_nodes, solver.loading.cushion
    normal = data[:, [CU_NX, CU_NY]]
    displacement = s.x[nodes] - s.reference_x[nodes]
    jaw = np.zeros((nodes.size, 2))
    jaw[data[:, CU_UPPER] > 0, 1] = -s.scalars[TRAVEL]
    closure = np.einsum("ij,ij->i", displacement - jaw, normal)
    return nodes, data, -(data[:, CU_STIFFNESS] * np.maximum(closure, 0.0))[:, None] * normal


def hondros_factor(force, normal):
    """f = sum F_i (2 cos 2 phi_i - 1) / sum F_i cos phi_i of radial forces of magnitude F_i at
    angles phi_i from the vertical (module docstring); force, normal (c, 2)."""
    magnitude = np.hypot(force[:, 0], force[:, 1])
    phi = np.arctan2(normal[:, 0], np.abs(normal[:, 1]))
    return float(np.sum(magnitude * (2 * np.cos(2 * phi) - 1)) / np.sum(magnitude * np.cos(phi)))


@pytest.fixture(scope="module")
def cushioned_run(tmp_path_factory):
    """One brittle run between cushioned jaws (about 20 s), and the independent static solve of
    the same model.

    Static: K u + sum_i k_i ((u_i - u_jaw) . n_i) n_i = 0 with the upper jaw moved down 1 mm
    (tests.verification.static_fe.solve_cushioned), its element stresses and the weakest element
    (largest s_max per unit load), which predicts the first crack and its load.

    Dynamic: the jaw moves at 0.1 m/s; sampled every 20 steps until the disc has come apart (the
    two largest fragments each hold more than a quarter of it). Stiffness damping beta = 5e-6 s:
    this fragmentation model has no fracture energy, so an inserted crack releases its element's
    stress at once; with the beta = 5e-7 s of the other cases the release waves break the band of
    elements that stand within 10% of sigma_T at the peak (|x| < 0.1 m) into hundreds of fragments,
    the jaws unload as the band under them crumbles, and the cushions' stored energy (twice the
    disc's) then shatters the whole disc within a millisecond. beta = 5e-6 s damps the mesh-scale
    waves of the crack openings (omega ~ c_p / h = 5e4 rad/s: 13% of critical) and hardly touches
    the disc's lowest modes (period about 3 ms: 0.5%) or the loading (the peak load changes by
    0.1%); the disc then splits in two halves with a crushed band between them. It costs a 2.6
    times smaller time step (eq 26)."""
    model = disc_model(tmp_path_factory.mktemp("cushioned"), size=CUSHION_SIZE, velocity=CUSHION_SPEED,
                       alpha=100.0, beta=CUSHION_BETA, end_time=0.045, width=CUSHION_WIDTH,
                       cushion=CUSHION_STIFFNESS)
    result = {"model": model}
    nodes, data = model.cushion.node_arrays(model.triangles, model.reference_nodes)
    upper = data[:, CU_UPPER] > 0
    jaw = np.zeros((nodes.size, 2))
    jaw[upper, 1] = -1e-3
    k = stiffness_matrix(model.reference_nodes, model.triangles, model.youngs_modulus, model.poissons_ratio)
    u, closure, spring = solve_cushioned(k, model.reference_nodes, (0.5 * DIAMETER, 0.5 * DIAMETER), nodes,
                                         data[:, CU_STIFFNESS], data[:, [CU_NX, CU_NY]], jaw)
    static_force = -spring[upper, 1].sum()
    stress = element_stresses(model, u)
    s_max = 0.5 * (stress[:, 0] + stress[:, 1]) + np.hypot(0.5 * (stress[:, 0] - stress[:, 1]), stress[:, 2])
    xy = centroids(model)
    central = np.hypot(xy[:, 0], xy[:, 1]) < 0.05 * DIAMETER
    result.update(static_closure=closure, static_force=static_force, static_s_max=s_max,
                  static_f=hondros_factor(spring[upper], data[upper][:, [CU_NX, CU_NY]]),
                  static_centre=np.sum(model.area[central] * stress[central, 0]) / model.area[central].sum(),
                  weakest=int(np.argmax(s_max)),
                  predicted=TENSILE_STRENGTH * static_force / s_max.max())

    solver = Solver(model)
    topo = solver.topology
    peak, first, errors = 0.0, None, []
    start = time.perf_counter()
    while solver.state.step < model.n_steps - 1:
        if solver.state.step % 2000 < 20:
            errors.append(solver.snapshot_at(solver.state.step + 1).relative_energy_error)
        solver.advance(20)
        force = -solver.state.scalars[INDENTER_FY]
        if first is None and solver.crack_count:
            cracked = np.flatnonzero(topo.edge_state != INTACT)
            earliest = cracked[topo.edge_time[cracked] == topo.edge_time[cracked].min()]
            _, jaw_data, jaw_force = cushion_data(solver)
            lower = jaw_data[:, CU_UPPER] == 0
            # the elements on either side of the first cracked edges (one of them failed)
            first = dict(force=force, lower_force=jaw_force[lower, 1].sum(),
                         where=model.reference_nodes[topo.edges[earliest[0]]].mean(axis=0) - 0.5 * DIAMETER,
                         failing=np.unique(topo.edge_elements[earliest]))
        if force > peak:
            _, jaw_data, jaw_force = cushion_data(solver)
            on_top = jaw_data[:, CU_UPPER] > 0
            peak, peak_f = force, hondros_factor(jaw_force[on_top], jaw_data[on_top][:, [CU_NX, CU_NY]])
            peak_lower, peak_time = jaw_force[~on_top, 1].sum(), solver.state.scalars[TIME]
        if solver.n_fragments > 1 and np.sort(solver.fragment_area)[-2] > 0.25 * solver.fragment_area.sum():
            break
    snap = solver.snapshot_at(solver.state.step)
    errors.append(snap.relative_energy_error)
    result.update(first=first, peak=peak, peak_f=peak_f, peak_lower=peak_lower, peak_time=peak_time, snap=snap,
                  errors=errors, seconds=time.perf_counter() - start)
    return result


@pytest.mark.slow
def test_cushioned_first_crack_where_and_when_the_static_solution_reaches_sigma_t(cushioned_run):
    """Brittle disc between cushioned jaws (arcs of 0.2 m, D/30 mesh): every spring of the static
    solution is squeezed (the compression-only law is linear there); the centre stress per unit
    load is 2 P f / (pi D) within 2% (measured -1.2%, with f from the static spring forces, 0.967;
    the mesh, as for the bonded jaws); the first crack forms in the element whose static s_max per
    unit load is the largest, at the load that brings it to sigma_T, within 2% (measured -0.05%);
    that element lies on the loaded diameter (|x| < 1.5 element sizes), within D/4 of the centre
    (measured 0.21 m: the criterion's scatter, module docstring); no jaw edge fails first. The
    lower jaw's reaction then is the upper's within 1% (measured -0.14%: the disc's drag and
    inertia)."""
    run, model = cushioned_run, cushioned_run["model"]
    first, xy = run["first"], centroids(model)
    weakest = run["weakest"]
    factor = run["static_centre"] / (2 * run["static_force"] * run["static_f"] / (math.pi * DIAMETER))
    print(f"static: closure {run['static_closure'].min():.4g} to {run['static_closure'].max():.4g} m, f = "
          f"{run['static_f']:.4f}, centre sxx / (2 P f / (pi D)) = {factor:.4f}; weakest element {weakest} at "
          f"{xy[weakest]} m, {run['static_s_max'][weakest] / run['static_centre']:.4f} of the centre stress, "
          f"predicted first crack at {run['predicted']:.5g} N/m; first crack at {first['force']:.5g} N/m "
          f"({first['force'] / run['predicted'] - 1:+.2%}), lower jaw {first['lower_force']:.5g} N/m, first "
          f"cracked edge at {first['where']} m, beside elements {first['failing'].tolist()}")
    assert np.all(run["static_closure"] > 0)
    assert factor == pytest.approx(1.0, abs=0.02)
    assert first["force"] == pytest.approx(run["predicted"], rel=0.02)
    assert weakest in first["failing"]
    assert abs(xy[weakest][0]) < 1.5 * CUSHION_SIZE and np.hypot(*xy[weakest]) < DIAMETER / 4
    assert abs(first["where"][0]) < 1.5 * CUSHION_SIZE and np.hypot(*first["where"]) < DIAMETER / 4
    assert first["lower_force"] == pytest.approx(first["force"], rel=0.01)


@pytest.mark.slow
def test_disc_splits_along_the_loaded_diameter_near_sigma_t_pi_d_over_2f(cushioned_run):
    """Acceptance, between cushioned jaws: the peak jaw force P_max against the Brazilian load
    sigma_T pi D / (2 f), f from the springs' forces at the peak (0.967, against 0.953 for a
    uniform pressure over the arc and 0.972 for the parabolic one on a smooth arc), is 0.919
    (measured): the first crack comes when the weakest element, 1.11 times the mean centre stress
    (the element criterion's scatter on a D/30 mesh; 1.05 on D/60), reaches sigma_T, and the peak
    follows 0.85% later; the FE centre stress is 1.2% below Hondros'; dynamic effects are below 1%
    (the lower jaw's force is 0.4% below the upper's at the peak). Hence 0.88 <= P_max / (sigma_T
    pi D / (2 f)) <= 1.02 (the upper bound allows for a finer mesh's smaller scatter), and P_max
    within 2% above the static first-crack prediction. Then the disc splits along the loaded
    diameter: 0.7 ms after the peak the two largest fragments lie on either side of it (centroids
    at -0.251 and 0.253 m, beyond D/8), each holding more than 35% of the disc (measured 39.7% and
    39.4%) and together more than 75%, with the crushed band between them; the cracked edges then
    lie along the diameter (mean |x - x_c| < D/10, measured 0.086 m). The run's energy balance
    closes within 1% (measured 0.19%; before the first crack it closes to round-off)."""
    run, model, snap = cushioned_run, cushioned_run["model"], cushioned_run["snap"]
    peak, f = run["peak"], run["peak_f"]
    brazilian = TENSILE_STRENGTH * math.pi * DIAMETER / (2 * f)
    area = snap.fragment_area
    largest = np.argsort(area)[::-1][:2]
    xy = centroids(model)
    side = [np.sum(model.area[snap.fragment == k] * xy[snap.fragment == k, 0]) / area[k] for k in largest]
    share = area[largest] / area.sum()
    midpoints = snap.reference_x[snap.cracks["nodes"]].mean(axis=1) - 0.5 * DIAMETER
    spread = np.abs(midpoints[:, 0]).mean()
    print(f"peak {peak:.5g} N/m at {run['peak_time'] * 1e3:.3f} ms (lower jaw {run['peak_lower']:.5g}) = "
          f"{peak / brazilian:.4f} of sigma_T pi D / (2 f) "
          f"= {brazilian:.5g} N/m, f = {f:.4f}; {peak / run['predicted'] - 1:+.2%} from the static first-crack "
          f"load; at t = {snap.time * 1e3:.3f} ms: {snap.n_fragments} fragments, the two largest {share.round(4)} of "
          f"the disc, centroids at x - x_c = {np.round(side, 4)} m; {midpoints.shape[0]} cracked edges, mean "
          f"|x - x_c| {spread:.4f} m; energy error at most {max(run['errors']):.2e}; {run['seconds']:.1f} s")
    assert 0.88 <= peak / brazilian <= 1.02
    assert 1.0 <= peak / run["predicted"] <= 1.02
    assert np.all(share > 0.35) and share.sum() > 0.75
    assert min(side) < -DIAMETER / 8 and max(side) > DIAMETER / 8
    assert spread < DIAMETER / 10
    assert max(run["errors"]) < 0.01
