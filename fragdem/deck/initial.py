"""The [initial] section: the state the run starts from, a velocity field and an in-situ stress.

    v(x) = uniform + L (x - centre),  L = [[xx, xy], [xy, yy]] (strain_rate) or r I (expansion_rate)

    sxx(y) = xx + dsxx/dy (y - datum_y),  dsxx/dy = gradient_xx, or lateral_ratio rho g
    syy(y) = yy + rho g (y - datum_y),    sxy = xy,  szz = nu (sxx + syy)

The vertical stress grows with depth by the weight of the material (rho g from
material.density and solver.gravity), the only gradient of syy that is in equilibrium with
gravity (d syy/dy = rho g); without gravity syy is uniform. The horizontal stress may grow
with depth at any rate, which the deck gives directly (gradient_xx) or as a lateral stress
ratio K0 of the vertical gradient (lateral_ratio). szz is the plane-strain value of a stress
built up elastically with eps_zz = 0. Which combinations the deck allows is checked with the
other sections (``initial_problems``).
"""

from typing import Optional

from pydantic import BaseModel, Field, model_validator

from fragdem.deck.base import SECTION_CONFIG, raise_problems
from fragdem.deck.units import Quantity


class InitialVelocity(BaseModel):
    """The velocity every node starts with (constrained degrees of freedom keep theirs: zero
    when fixed, the prescribed or indenter velocity when driven)."""

    model_config = SECTION_CONFIG

    uniform: Optional[list[Quantity("m/s")]] = Field(
        None, min_length=2, max_length=2, json_schema_extra={"minItems": 2, "maxItems": 2},
        description="[vx, vy]: a uniform velocity (a rigid translation).")
    strain_rate: Optional[list[Quantity("1/s")]] = Field(
        None, min_length=3, max_length=3, json_schema_extra={"minItems": 3, "maxItems": 3},
        description="[xx, yy, xy]: a uniform rate of deformation L about centre, v = L (x - centre) (added to "
        "uniform).")
    expansion_rate: Optional[Quantity("1/s")] = Field(
        None, description="A uniform expansion about centre, v = rate (x - centre) (strain_rate [rate, rate, 0]); "
        "negative contracts.")
    centre: Optional[list[Quantity("m")]] = Field(
        None, min_length=2, max_length=2, json_schema_extra={"minItems": 2, "maxItems": 2},
        description="[x, y] of the point that the strain rate or expansion leaves at rest (plus uniform); required "
        "with them.")

    @model_validator(mode="after")
    def _consistent(self) -> "InitialVelocity":
        problems = []
        if self.strain_rate is not None and self.expansion_rate is not None:
            problems.append(("expansion_rate", "give strain_rate or expansion_rate, not both (an expansion is "
                             "strain_rate = [rate, rate, 0])"))
        rate_given = self.strain_rate is not None or self.expansion_rate is not None
        if rate_given and self.centre is None:
            problems.append(("centre", 'required with a strain rate or expansion rate: the point left at rest, e.g. '
                             'centre = ["0.5 m", "0.5 m"]'))
        if self.centre is not None and not rate_given:
            problems.append(("centre", "only read with strain_rate or expansion_rate: remove it, or give one"))
        if not rate_given and self.uniform is None:
            problems.append(("uniform", 'the velocity is empty: give uniform = ["1 m/s", "0 m/s"], strain_rate or '
                             "expansion_rate, or remove [initial.velocity]"))
        raise_problems(problems)
        return self

    def rate_tensor(self) -> tuple[float, float, float]:
        """(xx, yy, xy) of L [1/s] (zero without a rate)."""
        if self.expansion_rate is not None:
            return self.expansion_rate, self.expansion_rate, 0.0
        if self.strain_rate is not None:
            return tuple(self.strain_rate)
        return 0.0, 0.0, 0.0


class InitialStress(BaseModel):
    """An in-situ stress the elements start with (module docstring); tension positive, so a
    rock mass under compression has negative values. It is the elements' stress at zero
    displacement: hold it with ``initial_traction`` conditions (or supports) on the boundary."""

    model_config = SECTION_CONFIG

    xx: Quantity("Pa") = Field(0.0, description="Horizontal stress sxx at y = datum_y (uniform without gradients).")
    yy: Quantity("Pa") = Field(0.0, description="Vertical stress syy at y = datum_y (uniform without gravity).")
    xy: Quantity("Pa") = Field(0.0, description="Shear stress sxy (uniform).")
    datum_y: Optional[Quantity("m")] = Field(
        None, description="Height at which sxx = xx and syy = yy (the ground surface, or the top of the model "
        "with yy its overburden); required under gravity and with a horizontal gradient.")
    gradient_xx: Optional[Quantity("Pa/m")] = Field(
        None, description="d sxx / dy, the growth of the horizontal stress with height (positive: less "
        "compressive upwards); default 0, or lateral_ratio rho g.")
    lateral_ratio: Optional[float] = Field(
        None, ge=0, description="K0: the horizontal stress grows with depth at K0 times the vertical "
        "(d sxx/dy = K0 rho g); needs solver.gravity > 0. Not with gradient_xx.")

    @model_validator(mode="after")
    def _one_gradient(self) -> "InitialStress":
        problems = []
        if self.gradient_xx is not None and self.lateral_ratio is not None:
            problems.append(("lateral_ratio", "give lateral_ratio or gradient_xx, not both (lateral_ratio sets "
                             "gradient_xx = K0 rho g)"))
        raise_problems(problems)
        return self


class InitialSection(BaseModel):
    """The state at t = 0: a velocity field and an in-situ stress (each optional)."""

    model_config = SECTION_CONFIG

    velocity: Optional[InitialVelocity] = Field(None, description="Initial velocity field; omit for rest.")
    stress: Optional[InitialStress] = Field(None, description="Initial (in-situ) stress; omit for none.")


def initial_problems(deck) -> list[tuple[str, str]]:
    """What an in-situ stress needs from the rest of the deck: a datum under gravity or with a
    gradient, gravity for a lateral ratio, vertical gravity, an elastic element kernel; and
    initial_traction conditions need an initial stress to take their traction from."""
    problems = []
    stress = deck.initial.stress if deck.initial is not None else None
    for k, condition in enumerate(deck.boundary.condition):
        if condition.initial_traction is not None and stress is None:
            problems.append((f"boundary.condition[{k}].initial_traction", "takes the traction of the initial stress, "
                             "and the deck has none: add [initial.stress] (xx, yy, xy), or remove the key"))
    if stress is None:
        return problems
    gravity, solver = deck.solver.gravity, deck.solver
    rho_g = deck.material.density * gravity
    if stress.datum_y is None:
        if gravity > 0:
            problems.append(("initial.stress.datum_y", f"required under gravity (solver.gravity = {gravity:g} "
                             f"m/s^2): syy grows by rho g = {rho_g:g} Pa/m downwards from it, e.g. the top of the "
                             "model with yy its overburden; or set solver.gravity = 0 for a uniform stress"))
        elif stress.gradient_xx is not None:
            problems.append(("initial.stress.datum_y", "required with gradient_xx: the height at which sxx = xx"))
    if stress.lateral_ratio is not None and gravity == 0:
        problems.append(("initial.stress.lateral_ratio", "needs gravity (d sxx/dy = K0 rho g, and solver.gravity is "
                         "0): set solver.gravity, or give gradient_xx (or nothing, for a uniform sxx)"))
    if gravity > 0 and solver.gravity_tilt != 0:
        problems.append(("solver.gravity_tilt", "an initial stress in equilibrium with tilted gravity is not built "
                         "(the stress grows with y only): set gravity_tilt = 0, or remove [initial.stress]"))
    if deck.fracture.scheme in ("viscoplastic", "brittle-viscoplastic"):
        problems.append(("initial.stress", f'not built for scheme "{deck.fracture.scheme}" yet (the viscoplastic '
                         'element kernel has no initial stress): use scheme "elastic" or "brittle", or remove '
                         "[initial.stress]"))
    return problems
