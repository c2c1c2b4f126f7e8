"""Shared fixtures: small decks written as TOML text, the way users write them."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPOSITORY = Path(__file__).resolve().parents[1]
CASES = REPOSITORY / "cases"
"""The shipped decks; every test that runs one takes its path from here."""
CASE_DECKS = sorted(CASES.glob("*.toml"))
INDENTATION_CASE = CASES / "indentation.toml"
"""The paper's Fig. 3 case (brittle indentation)."""

# The suite runs on small meshes; keep numba's on-disk cache inside the checkout unless told.
os.environ.setdefault("NUMBA_CACHE_DIR", str(REPOSITORY / ".numba_cache"))

SMALL_DECK = """\
[meta]
title = "small elastic indentation"
seed = 1
[geometry]
kind = "layer"
length = "12 m"
thickness = "2 m"
[mesh]
kind = "crossed"
size = "0.5 m"
[material]
density = "2000 kg/m^3"
youngs_modulus = "3500 MPa"
poissons_ratio = 0.35
[fracture]
scheme = "elastic"
[interface]
normal_stiffness = "1e10 Pa/m"
shear_stiffness = "1e10 Pa/m"
friction = 0.577
adhesion = "0 Pa"
[indenter]
width = "2.4 m"
velocity = "0.1 m/s"
contact = "frictional"
[boundary]
base = "bonded"
sides = "roller"
[solver]
end_time = "0.004 s"
[output]
frames = 4
history_points = 50
"""


@pytest.fixture
def small_deck(tmp_path: Path) -> Path:
    """A valid elastic indentation deck on a coarse mesh (a few hundred elements)."""
    path = tmp_path / "small.toml"
    path.write_text(SMALL_DECK, encoding="utf-8")
    return path


# A 1 m Brazilian disc between bonded jaws of chord 0.1 m (deck and model tests)
DISC_DECK = """\
[geometry]
kind = "disc"
diameter = "1 m"
[mesh]
kind = "unstructured"
size = "0.05 m"
[material]
density = "2000 kg/m^3"
youngs_modulus = "3500 MPa"
poissons_ratio = 0.35
[indenter]
width = "10 cm"
velocity = "0.01 m/s"
contact = "bonded"
[solver]
end_time = "0.01 s"
"""


def load_model(text: str, tmp_path: Path, overrides=(), name: str = "deck.toml"):
    """Write ``text`` to a deck file, load and build it; return (deck, model)."""
    from fragdem.deck import load_deck
    from fragdem.model import build_model

    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    deck = load_deck(path, list(overrides))
    return deck, build_model(deck, deck_path=path)
