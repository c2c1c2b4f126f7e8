"""What a validated deck amounts to: its fully resolved form, and the keys it does not use."""

from typing import Any

import fragdem
from fragdem.deck.models import Deck

# Keys read only by some fracture schemes: key -> the schemes that use it.
_SCHEME_KEYS = {
    "fracture.tensile_strength": ("brittle", "brittle-viscoplastic"),
    "fracture.compressive_strength": ("brittle", "brittle-viscoplastic"),
    "material.cohesion": ("brittle", "brittle-viscoplastic", "viscoplastic"),
    "material.friction_angle": ("brittle", "brittle-viscoplastic", "viscoplastic"),
    "material.viscoplastic": ("brittle-viscoplastic", "viscoplastic"),
    "material.softening": ("brittle-viscoplastic", "viscoplastic"),
}


def resolved_deck_dict(deck: Deck) -> dict[str, Any]:
    """The deck as plain TOML-serialisable data: SI floats, every default filled in.

    Keys whose value is None (optional, not given) are left out, since TOML has no null.
    ``meta.fragdem_version`` is the running version. ``boundary.sides`` is left out for a
    disc, which has no sides (and refuses the key), and ``boundary.condition`` when empty.
    Loading the TOML written from this dict gives a Deck equal to ``deck``.
    """
    data = deck.model_dump(mode="json", exclude_none=True)
    data["meta"]["fragdem_version"] = fragdem.__version__
    if deck.geometry.kind == "disc":
        del data["boundary"]["sides"]
    if not data["boundary"]["condition"]:
        del data["boundary"]["condition"]    # a deck without conditions resolves as before they existed
    return data


def unused_keys(deck: Deck) -> list[str]:
    """Notes on keys that were given but that this deck's configuration does not read."""
    notes = []
    scheme = deck.fracture.scheme
    for dotted, schemes in _SCHEME_KEYS.items():
        section, key = dotted.split(".")
        if getattr(getattr(deck, section), key) is not None and scheme not in schemes:
            notes.append(f"{dotted} is not used by scheme '{scheme}'")
    viscoplastic = deck.material.viscoplastic
    if scheme == "brittle-viscoplastic" and viscoplastic is not None and viscoplastic.tension_cutoff is not None:
        notes.append("material.viscoplastic.tension_cutoff is not used by scheme 'brittle-viscoplastic' "
                     "(tensile states fragment instead of flowing)")
    if deck.mesh.kind == "file" and deck.mesh.size is not None:
        notes.append("mesh.size is not used by mesh.kind 'file'")
    indenter = deck.indenter
    if (indenter is not None and indenter.cushion_stiffness is not None and indenter.contact != "cushioned"
            and deck.boundary.base != "cushioned"):
        notes.append(f"indenter.cushion_stiffness is not used: neither indenter.contact ('{indenter.contact}') nor "
                     f"boundary.base ('{deck.boundary.base}') is 'cushioned'")
    return notes
