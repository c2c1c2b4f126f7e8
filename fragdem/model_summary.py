"""The summary of a Model that ``fragdem validate`` prints."""

from __future__ import annotations

import math

import numpy as np

from fragdem.conditions import describe_conditions
from fragdem.disc import jaw_half_angle
from fragdem.kernels.enumerations import (DRIVEN, FIXED, FLOW_POWER, VP_COMPRESSIVE_ONLY, VP_CUTOFF, VP_EXPONENT,
                                          VP_F0, VP_FLOW, VP_FLUIDITY, VP_OMEGA)


def describe(model) -> str:
    """Short human-readable summary printed by ``fragdem validate``."""
    quality = model.quality
    limits = ", ".join(f"{name} {value:.3e} s" for name, value in model.dt_limits.items())
    lines = [
        f"Title:      {model.title or '(untitled)'}  (seed {model.seed})",
        f"Mesh:       {model.mesh_description}: {model.n_nodes} nodes, {model.n_elements} elements, "
        f"min angle {quality.min_angle_deg:.1f} deg, min altitude {quality.min_altitude:.4g} m",
        f"Time step:  {model.dt:.4e} s, governed by {model.dt_governing} (safety {model.safety:g}); "
        f"limits: {limits}",
        f"Steps:      {model.n_steps} to t = {model.end_time:g} s; {len(model.frame_steps)} frames "
        f"(including t = 0); history every {model.history_interval} steps",
    ]
    if model.indenter is not None and math.isfinite(model.indenter.jaw_radius):
        ind = model.indenter
        two_alpha = 2.0 * math.degrees(jaw_half_angle(2.0 * ind.jaw_radius, ind.width))
        below = model.reference_nodes[:, 1] < ind.bottom_y - ind.jaw_radius
        fixed = np.count_nonzero((model.dof_kind[:, 1] == FIXED) & below)
        cushion = model.cushion
        if cushion is None:
            lines.append(f"Jaws:       bonded to arcs of 2 alpha = {two_alpha:.4g} deg (chord {ind.width:g} m) on the "
                         f"vertical diameter; the upper moves {ind.speed:g} m/s down "
                         f"({np.count_nonzero(model.dof_kind[:, 1] == DRIVEN)} nodes), the lower holds "
                         f"({fixed} nodes)")
        else:
            k = cushion.node_stiffness(model.triangles, model.n_nodes)
            on_lower = np.count_nonzero((k > 0) & below)
            upper = (f"cushioned ({np.count_nonzero(k) - on_lower} nodes)" if ind.cushioned else
                     f"bonded ({np.count_nonzero(model.dof_kind[:, 1] == DRIVEN)} nodes)")
            if cushion.upper.all():
                kind = "bonded" if np.any((model.dof_kind[:, 0] == FIXED) & below) else "on rollers"
                lower = f"{kind} ({fixed} nodes)"
            else:
                lower = f"cushioned ({on_lower} nodes)"
            lines.append(f"Jaws:       on arcs of 2 alpha = {two_alpha:.4g} deg (chord {ind.width:g} m) on the vertical "
                         f"diameter; the upper, {upper}, moves {ind.speed:g} m/s down, the lower, {lower}, holds; "
                         f"cushions of radial compression-only springs, k_c (1 - (s/a)^2) with "
                         f"k_c = {cushion.stiffness:.4g} Pa/m")
    elif model.indenter is not None:
        ind = model.indenter
        lines.append(f"Indenter:   width {ind.width:g} m at x = {ind.centre_x:g} m, {ind.speed:g} m/s down, "
                     f"{'bonded' if ind.bonded else 'penalty contact'}")
    for platen in model.platens:
        x0, x1, y0, y1 = platen.box
        history = "constant" if platen.history == ((0.0, 1.0),) else f"history of {len(platen.history)} points"
        if platen.servo:
            target = (f"force rate {platen.target_rate:.4g} N/m/s" if platen.target_rate
                      else f"force {platen.target_force:.4g} N/m ({history})")
            motion = (f"servo along ({platen.direction[0]:.3g}, {platen.direction[1]:.3g}) to a {target}, gain "
                      f"{platen.gain:.3g} m/s per N/m (alpha {platen.gain_factor:g}), at most {platen.max_speed:g} m/s")
        else:
            motion = f"velocity ({platen.velocity[0]:g}, {platen.velocity[1]:g}) m/s ({history})"
        lines.append(f"Platen:     {platen.name}: [{x0:g}, {x1:g}] x [{y0:g}, {y1:g}] m, {motion}, "
                     f"friction {platen.friction:g}")
    if model.fragmenting:
        lines.append(f"Fracture:   scheme {model.scheme}; sigma_T(A): {model.tensile_strength.describe()}; "
                     f"sigma_c(A): {model.compressive_strength.describe()}; "
                     f"phi = {math.degrees(model.friction_angle):g} deg; cracks run at most "
                     f"{model.max_crack_speed:.4g} m/s; up to {model.node_capacity} nodes")
        if model.cohesive is not None:
            bond = model.cohesive
            lines.append(f"Cohesive:   {bond.name} law, G_I = {bond.tensile_energy:g} J/m^2, G_II = "
                         f"{bond.shear_energy:g} J/m^2, beta = {bond.beta:g}, K = {bond.stiffness:g} Pa/m")
        if model.heterogeneity is not None:
            spread, factors = model.heterogeneity, model.strength_factor
            scaling = (f"mean (A_0 / A)^(1/m), A_0 = {spread['reference_area']:g} m^2"
                       if spread["reference_area"] is not None else "mean 1")
            lines.append(f"Strengths:  x Weibull factors, m = {spread['modulus']:g}, {scaling}, seed "
                         f"{spread['seed']}: {factors.min():.3g} to {factors.max():.3g} over the elements")
    else:
        lines.append(f"Fracture:   scheme {model.scheme} (no fragmentation)")
    if model.flows:
        p = model.viscoplastic_parameters
        flow = "power N" if p[VP_FLOW] == FLOW_POWER else "exponential M"
        cutoff = f"tension cut-off {p[VP_CUTOFF]:.4g} Pa" if math.isfinite(p[VP_CUTOFF]) else "no tension cut-off"
        where = "; flow only where both in-plane principal stresses are compressive" if p[VP_COMPRESSIVE_ONLY] else ""
        soft = model.softening
        softening = (f"softening over {soft[0].size} points to eps_eff = {soft[0][-1]:g}" if soft[0].size > 1
                     else "no softening")
        lines.append(f"Viscoplasticity: Perzyna, gamma = {p[VP_FLUIDITY]:g} 1/s, {flow} = {p[VP_EXPONENT]:g}, "
                     f"F0 = {p[VP_F0]:.4g} Pa, Omega = {p[VP_OMEGA]:g}; {cutoff}; {softening}{where}")
    lines += describe_conditions(model.conditions)
    lines += model.initial_summary
    lines += [f"Note:       {note}" for note in model.notes]
    return "\n".join(lines)
