"""The stable time step of a model (paper eqs 21, 26 and 27) and the refusal of a step above it.

References, all computed here by hand from the deck's numbers and the mesh coordinates,
independently of ``fragdem.timestep``:
  - eq 27: dt <= eta h_min / c_p, h_min the smallest element altitude (2 A / edge length),
    c_p = sqrt(E (1 - nu) / (rho (1 + nu) (1 - 2 nu))) the plane-strain P-wave speed;
  - eq 26: dt <= 2 (sqrt(1 + D^2) - D) / omega_max, D = alpha / (2 omega) + beta omega / 2, with
    omega_max the largest eigenfrequency of an element's stiffness over its lumped corner
    masses rho A / 3 (K_e assembled by tests/verification/static_fe.py), which bounds the
    assembled mesh's largest eigenfrequency from above (checked with scipy's eigsh);
  - eq 21 (Cormeau): dt <= 4 (1 + nu)(1 - 2 nu) c cos(phi) / (gamma (1 - 2 nu + sin^2 phi) E),
    divided by the flow function's slope N (power) or M e^M (exponential).
Tolerances are round-off (1e-12 relative) unless stated.
"""

import math

import meshio
import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.linalg import eigsh
from typer.testing import CliRunner

from fragdem.cli import app
from fragdem.model import ModelError
from tests.conftest import SMALL_DECK, load_model
from tests.verification import static_fe
from tests.verification.static_fe import stiffness_matrix

E, NU, RHO = 3500e6, 0.35, 2000.0
C_P = math.sqrt(E * (1 - NU) / (RHO * (1 + NU) * (1 - 2 * NU)))

# four triangles, one of them skewed, so that the altitudes differ
NODES = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [0.0, 0.5], [1.2, 0.5], [2.0, 0.5]])
TRIANGLES = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])

FILE_DECK = """\
[mesh]
kind = "file"
file = "block.vtu"
[material]
density = "2000 kg/m^3"
youngs_modulus = "3500 MPa"
poissons_ratio = 0.35
[boundary]
base = "bonded"
sides = "roller"
[damping]
mass_proportional = "{alpha} 1/s"
stiffness_proportional = "{beta} s"
[solver]
end_time = "1 ms"
eta = {eta}
"""


def block_model(tmp_path, alpha=0.0, beta=0.0, eta=1.0, overrides=()):
    meshio.write(tmp_path / "block.vtu", meshio.Mesh(np.column_stack([NODES, np.zeros(len(NODES))]),
                                                     [("triangle", TRIANGLES)]))
    return load_model(FILE_DECK.format(alpha=alpha, beta=beta, eta=eta), tmp_path, overrides)[1]


def element_frequencies(nodes, triangles):
    return static_fe.element_frequencies(nodes, triangles, E, NU, RHO)


def smallest_altitude(nodes, triangles):
    """min over elements and edges of 2 A / edge length [m]."""
    corners = nodes[triangles]
    edges = np.linalg.norm(corners - np.roll(corners, -1, axis=1), axis=2)
    d1, d2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    area = 0.5 * np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    return float(np.min(2 * area[:, None] / edges))


def eq26(omega, alpha, beta):
    d = alpha / (2 * omega) + beta * omega / 2
    return 2 * (math.sqrt(1 + d * d) - d) / omega


def test_eq27_is_eta_times_the_smallest_altitude_over_cp(tmp_path):
    """eq 27 on the four-element mesh: the smallest altitude by hand (2 A / edge, here the
    skewed element's), times eta = 0.7, over c_p."""
    model = block_model(tmp_path, eta=0.7)
    h_min = smallest_altitude(NODES, TRIANGLES)
    assert h_min < 0.5 * 0.9                      # the skewed element's, not a leg of a right triangle
    assert model.dt_limits["eq27"] == pytest.approx(0.7 * h_min / C_P, rel=1e-12)


@pytest.mark.parametrize(("alpha", "beta"), [(0.0, 0.0), (300.0, 0.0), (0.0, 2e-6), (300.0, 2e-6)])
def test_eq26_is_the_damped_limit_of_the_largest_element_frequency(tmp_path, alpha, beta):
    """eq 26 from the element frequencies of independently assembled K_e and lumped M_e, with
    mass, stiffness and both Rayleigh terms; the governing limit is the smallest and the step
    safety (0.8) times it, rounded down to a whole number of steps."""
    model = block_model(tmp_path, alpha=alpha, beta=beta)
    omega = element_frequencies(NODES, TRIANGLES).max()
    assert model.dt_limits["eq26"] == pytest.approx(eq26(omega, alpha, beta), rel=1e-12)
    stable = min(model.dt_limits.values())
    assert model.dt_governing == min(model.dt_limits, key=model.dt_limits.get)
    assert model.n_steps == math.ceil(1e-3 / (0.8 * stable) * (1 - 1e-12))
    assert model.dt == pytest.approx(1e-3 / model.n_steps, rel=1e-12) and model.dt <= 0.8 * stable


def test_element_bound_is_above_the_assembled_meshs_largest_frequency(tmp_path):
    """The largest eigenfrequency of the assembled, unconstrained mesh (K and lumped M
    assembled here, scipy eigsh) is at most the element bound behind eq 26 (the element
    eigenvalue inequality), and not far below it (within a factor 2 on this crossed mesh:
    measured 0.76), so the automatic step is not needlessly small."""
    _, model = load_model(SMALL_DECK, tmp_path, ["mesh.size=0.5"])
    nodes, triangles = model.reference_nodes, model.triangles
    k = stiffness_matrix(nodes, triangles, E, NU)
    corners = nodes[triangles]
    d1, d2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    area = 0.5 * np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    lumped = np.bincount(triangles.ravel(), weights=np.repeat(RHO * area / 3, 3), minlength=len(nodes))
    inverse_root = sp.diags(np.repeat(1 / np.sqrt(lumped), 2))
    largest = eigsh(inverse_root @ k @ inverse_root, k=1, which="LA", return_eigenvectors=False)[0]
    omega_mesh = math.sqrt(largest)
    omega_bound = 2.0 / model.dt_limits["eq26"]          # undamped: eq 26 is 2 / omega
    print(f"mesh omega_max {omega_mesh:.6g} rad/s, element bound {omega_bound:.6g} rad/s, "
          f"ratio {omega_mesh / omega_bound:.4f}")
    assert omega_bound == pytest.approx(element_frequencies(nodes, triangles).max(), rel=1e-12)
    assert 0.5 * omega_bound < omega_mesh <= omega_bound * (1 + 1e-12)


VISCOPLASTIC = SMALL_DECK.replace('poissons_ratio = 0.35', '''poissons_ratio = 0.35
cohesion = "1.5 MPa"
friction_angle = "30 deg"
[material.viscoplastic]
fluidity = "{gamma} 1/s"
flow_function = "{flow}"
exponent = {exponent}
omega = {omega}''').replace('scheme = "elastic"', 'scheme = "viscoplastic"')


@pytest.mark.parametrize(("flow", "exponent", "slope"), [("power", 1.0, 1.0), ("power", 2.0, 2.0),
                                                         ("exponential", 1.0, math.e)])
def test_eq21_cormeau_limit_of_explicit_viscoplasticity(tmp_path, flow, exponent, slope):
    """eq 21 by hand for Omega = 0 (explicit), divided by the flow function's slope at F = F0;
    with a high fluidity it governs the step. Omega = 1/2 (unconditionally stable) drops it."""
    gamma = 1e4
    text = VISCOPLASTIC.format(gamma=gamma, flow=flow, exponent=exponent, omega=0.0)
    _, model = load_model(text, tmp_path)
    phi = math.radians(30.0)
    expected = (4 * (1 + NU) * (1 - 2 * NU) * 1.5e6 * math.cos(phi)
                / (gamma * (1 - 2 * NU + math.sin(phi) ** 2) * E)) / slope
    assert model.dt_limits["eq21"] == pytest.approx(expected, rel=1e-12)
    assert model.dt_governing == "eq21" and model.dt == pytest.approx(0.8 * expected, rel=1e-3)
    _, implicit = load_model(VISCOPLASTIC.format(gamma=gamma, flow=flow, exponent=exponent, omega=0.5), tmp_path,
                             name="implicit.toml")
    assert "eq21" not in implicit.dt_limits


def test_a_time_step_above_the_stable_limit_is_refused(tmp_path):
    """solver.time_step above the smallest limit (here eq 26 of the four-element mesh, by hand)
    is refused with a message naming the limit, by the model build and by ``fragdem validate``;
    1% below it is taken as given (governing "deck")."""
    omega = element_frequencies(NODES, TRIANGLES).max()
    limit = float(min(2.0 / omega, smallest_altitude(NODES, TRIANGLES) / C_P))
    model = block_model(tmp_path)
    assert min(model.dt_limits.values()) == pytest.approx(limit, rel=1e-12)
    with pytest.raises(ModelError) as refused:
        block_model(tmp_path, overrides=[f"solver.time_step={1.01 * limit!r}"])
    message = " ".join(refused.value.errors)
    assert "solver.time_step" in message and "above the stable limit" in message
    assert model.dt_governing in message
    accepted = block_model(tmp_path, overrides=[f"solver.time_step={0.99 * limit!r}"])
    assert accepted.dt_governing == "deck" and accepted.dt <= 0.99 * limit * (1 + 1e-12)
    result = CliRunner().invoke(app, ["validate", str(tmp_path / "deck.toml"), "--set",
                                      f"solver.time_step={1.01 * limit!r}"])
    assert result.exit_code == 1 and "above the stable limit" in " ".join(result.output.split())
