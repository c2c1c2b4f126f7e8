"""The optional tables of [fracture]: strength heterogeneity and cohesive cracks."""

from typing import Literal, Optional

from pydantic import BaseModel, Field

from fragdem.deck.base import SECTION_CONFIG
from fragdem.deck.units import Quantity


class HeterogeneitySection(BaseModel):
    """Strength heterogeneity: each element's sigma_T and sigma_c times a factor drawn from a
    Weibull distribution (fragdem.fracture.heterogeneity; docs/model.md)."""

    model_config = SECTION_CONFIG

    distribution: Literal["weibull"] = Field(
        "weibull", description='Distribution of the factors: "weibull" (the only one).'
    )
    modulus: float = Field(
        gt=0, le=100, description="Weibull modulus m: the smaller, the wider the spread of the factors "
        "(coefficient of variation 0.36 at m = 3, 0.12 at m = 10; rocks about 5-20)."
    )
    reference_area: Optional[Quantity("m^2", gt=0)] = Field(
        None, description="Reference area A_0 of Weibull's size scaling: an element of area A has mean "
        "factor (A_0 / A)^(1/m). Omit: mean 1 for every element."
    )
    seed: Optional[int] = Field(
        None, ge=0, lt=2 ** 63, description="Seed of the factors (counter-based: each element's factor depends "
        "on the seed and its number only). Omit: meta.seed."
    )


class CohesiveSection(BaseModel):
    """Cohesive cracks: a cracked edge's faces stay bound by a traction that starts at the
    failure traction and softens to zero as the crack opens, dissipating the fracture energy
    (fragdem.fracture.cohesive; docs/model.md). Without the section: the paper's scheme (a
    crack releases its traction at once)."""

    model_config = SECTION_CONFIG

    law: Literal["linear", "munjiza"] = Field(
        "linear", description='Softening curve: "linear" (Camacho-Ortiz) or "munjiza" (the Evans-Marathe '
        "curve of Y2D), each scaled to dissipate exactly the fracture energy.",
    )
    tensile_energy: Quantity("J/m^2", gt=0) = Field(description="Mode I fracture energy G_I.")
    shear_energy: Optional[Quantity("J/m^2", gt=0)] = Field(
        None, description="Mode II fracture energy G_II. Omit: G_I."
    )
    beta: float = Field(
        1.0, ge=0, le=10, description="Weight of the sliding in the effective opening "
        "sqrt(delta_n^2 + beta^2 delta_t^2) (Camacho-Ortiz); 0: the normal opening only.",
    )
    stiffness: Optional[Quantity("Pa/m", gt=0)] = Field(
        None, description="Slope K of the law below its peak (unloading and the faces' pre-stretch "
        "sigma_c / K); it enters the stable time step. Omit: interface.normal_stiffness.",
    )
