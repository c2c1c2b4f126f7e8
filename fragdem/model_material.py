"""The model builder's material sections: strength laws, the viscoplastic kernels' parameter
vector and softening tables, the fracture scheme's settings (part of ``fragdem.model``, the
Deck's one consumer; numpy only)."""

from __future__ import annotations

import math

import numpy as np

from fragdem.fracture.cohesive import CohesiveLaw, softening_area
from fragdem.fracture.heterogeneity import weibull_factors
from fragdem.fracture.size_laws import StrengthLaw
from fragdem.kernels.enumerations import COHESIVE_LINEAR, COHESIVE_MUNJIZA
from fragdem.kernels.enumerations import (FLOW_EXPONENTIAL, FLOW_POWER, N_VP, VP_COHESION, VP_COMPRESSIVE_ONLY,
                                          VP_COS_PHI, VP_CUTOFF, VP_EXPONENT, VP_F0, VP_FLOW, VP_FLUIDITY, VP_OMEGA,
                                          VP_SIN_PHI)
from fragdem.timestep import rayleigh_wave_speed


def strength_law(spec) -> StrengthLaw | None:
    """Deck size-law section -> StrengthLaw (None stays None)."""
    if spec is None:
        return None
    fields = {"constant": ("value",), "inverse-area": ("coefficient", "area_limit"),
              "power": ("reference", "reference_area", "exponent", "floor")}
    if spec.law == "table":
        return StrengthLaw("table", table_variable=spec.variable, table_x=tuple(x for x, _ in spec.points),
                           table_y=tuple(y for _, y in spec.points))
    return StrengthLaw(spec.law, **{name: getattr(spec, name) for name in fields[spec.law]})


def viscoplastic_vector(*, fluidity: float, flow_function: str, exponent: float, omega: float, cohesion: float,
                        friction_angle: float, tension_cutoff: float = math.inf,
                        compressive_only: bool = False) -> np.ndarray:
    """The (N_VP,) parameter vector of the viscoplastic kernels (fragdem.kernels.enumerations VP_*)."""
    params = np.zeros(N_VP)
    params[VP_FLUIDITY] = fluidity
    params[VP_FLOW] = FLOW_POWER if flow_function == "power" else FLOW_EXPONENTIAL
    params[VP_EXPONENT] = exponent
    params[VP_OMEGA] = omega
    params[VP_F0] = cohesion * math.cos(friction_angle)
    params[VP_CUTOFF] = tension_cutoff
    params[VP_COMPRESSIVE_ONLY] = 1.0 if compressive_only else 0.0
    params[VP_COHESION] = cohesion
    params[VP_SIN_PHI] = math.sin(friction_angle)
    params[VP_COS_PHI] = math.cos(friction_angle)
    return params


def viscoplastic_settings(deck) -> dict:
    """The kernel parameter vector and softening tables of a viscoplastic scheme."""
    if deck.fracture.scheme not in ("viscoplastic", "brittle-viscoplastic"):
        return {}
    mat, spec = deck.material, deck.material.viscoplastic
    c, phi = mat.cohesion, mat.friction_angle if mat.friction_angle is not None else 0.0
    brittle = deck.fracture.scheme == "brittle-viscoplastic"
    # tensile states fragment in brittle-viscoplastic, so its yield surface has no cut-off
    cutoff = spec.tension_cutoff if spec.tension_cutoff is not None and not brittle else math.inf
    params = viscoplastic_vector(fluidity=spec.fluidity, flow_function=spec.flow_function, exponent=spec.exponent,
                                 omega=spec.omega, cohesion=c, friction_angle=phi, tension_cutoff=cutoff,
                                 compressive_only=brittle)
    soft = mat.softening
    strain = np.array(soft.strain if soft is not None else [0.0])
    k = strain.size

    def table(values, peak):
        return np.array(values, dtype=float) if values is not None else np.full(k, peak)

    tables = (strain, table(soft and soft.cohesion, c), table(soft and soft.friction_angle, phi),
              table(soft and soft.tensile_strength_factor, 1.0))
    return {"viscoplastic_parameters": params, "softening": tables}


def fracture_settings(deck, area: np.ndarray) -> dict:
    """The Model's fracture fields of the deck's [fracture] section, for elements of reference
    areas ``area`` [m^2] (the heterogeneity factors depend on them)."""
    if deck.fracture.scheme not in ("brittle", "brittle-viscoplastic"):
        return {"scheme": deck.fracture.scheme}
    phi = deck.material.friction_angle
    compressive = strength_law(deck.fracture.compressive_strength)
    if compressive is None:
        # eq 8: uniaxial compressive strength of the Mohr-Coulomb material
        c = deck.material.cohesion
        compressive = StrengthLaw("constant", value=2.0 * c * math.cos(phi) / (1.0 - math.sin(phi)))
    speed = deck.fracture.max_crack_speed
    if speed == "auto":
        speed = rayleigh_wave_speed(deck.material.youngs_modulus, deck.material.poissons_ratio,
                                    deck.material.density)
    settings = {"scheme": deck.fracture.scheme, "tensile_strength": strength_law(deck.fracture.tensile_strength),
                "compressive_strength": compressive, "friction_angle": phi, "max_crack_speed": float(speed)}
    bond = deck.fracture.cohesive
    if bond is not None:
        code = COHESIVE_LINEAR if bond.law == "linear" else COHESIVE_MUNJIZA
        settings["cohesive"] = CohesiveLaw(
            law=code, tensile_energy=bond.tensile_energy,
            shear_energy=bond.tensile_energy if bond.shear_energy is None else bond.shear_energy, beta=bond.beta,
            stiffness=deck.interface.normal_stiffness if bond.stiffness is None else bond.stiffness,
            area=softening_area(code))
    spread = deck.fracture.heterogeneity
    if spread is not None:
        seed = deck.meta.seed if spread.seed is None else spread.seed
        settings["strength_factor"] = weibull_factors(seed, spread.modulus, area, spread.reference_area)
        settings["heterogeneity"] = {"distribution": spread.distribution, "modulus": spread.modulus,
                                     "reference_area": spread.reference_area, "seed": seed}
    return settings
