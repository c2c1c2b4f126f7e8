"""Property-based test of deck handling (hypothesis): a valid deck mutated at random (a value
of the wrong type, out of range or in the wrong units; a key or a section missing; an extra
key) either validates and then runs a few steps, or ``fragdem validate`` exits with code 1 and
a message naming the field it changed. Never a traceback."""

import math
import re
import tomllib

import numpy as np
import tomli_w
from hypothesis import given
from hypothesis import strategies as st
from typer.testing import CliRunner

from fragdem.cli import app
from tests.cli.test_bad_decks import BASE_DECK

runner = CliRunner(env={"COLUMNS": "1000"})
BASE = tomllib.loads(BASE_DECK.replace('end_time = "0.12 s"', 'end_time = "0.0005 s"'))
KEYS = [(section, key) for section, table in BASE.items() for key in table]
MAX_ELEMENTS = 20_000
"""Valid decks with more elements than this are only validated (mesh.size can be mutated small)."""

values = st.one_of(
    st.integers(min_value=-10**12, max_value=10**12),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, 1, -1, 0.0, 1e-300, 1e300, 0.5, 2, 100]),
    st.booleans(),
    st.text(max_size=12),
    st.sampled_from(["3 m", "0.2 m", "-1 m", "5 kg", "1e10 Pa/m", "10 MPa", "0.1 m/s", "30 deg", "2 s",
                     "1 parsec", "m", "nan m", "inf Pa", "abc", "", "auto", "bonded", "crossed"]),
    st.lists(st.integers(), max_size=3),
    st.dictionaries(st.text(min_size=1, max_size=5), st.integers(), max_size=2),
)

mutations = st.one_of(
    st.tuples(st.just("set"), st.sampled_from(KEYS), values),
    st.tuples(st.just("delete"), st.sampled_from(KEYS), st.none()),
    st.tuples(st.just("drop_section"), st.sampled_from(sorted(BASE)), st.none()),
    st.tuples(st.just("extra"), st.sampled_from(sorted(BASE) + ["bogus"]), values),
)


def _mutated(kind, target, value):
    deck = {section: dict(table) for section, table in BASE.items()}
    if kind == "set":
        deck[target[0]][target[1]] = value
        named = target[1]
    elif kind == "delete":
        del deck[target[0]][target[1]]
        named = target[1]
    elif kind == "drop_section":
        del deck[target]
        named = target
    else:
        named = "extra_key" if target in deck else target     # an unknown key, or an unknown section
        deck.setdefault(target, {})["extra_key"] = value
    return deck, named


def _finite(value):
    return not isinstance(value, float) or math.isfinite(value)


@given(mutation=mutations)     # examples, deadline, health checks: the profile (tests/conftest.py)
def test_a_mutated_deck_validates_and_runs_or_fails_naming_the_field(tmp_path_factory, mutation):
    kind, target, value = mutation
    deck, named = _mutated(kind, target, value)
    path = tmp_path_factory.mktemp("fuzz") / "deck.toml"
    path.write_text(tomli_w.dumps(deck), encoding="utf-8")
    result = runner.invoke(app, ["validate", str(path)])
    text = " ".join(result.output.split())
    assert "Traceback" not in result.output
    assert result.exception is None or isinstance(result.exception, SystemExit), repr(result.exception)
    if result.exit_code != 0:
        assert result.exit_code == 1, text
        assert named in text, f"{mutation}: {text}"
        return
    elements = int(re.search(r"(\d+) elements", text).group(1))
    if elements > MAX_ELEMENTS:
        return
    from fragdem.deck import load_deck
    from fragdem.model import build_model
    from fragdem.solver import Solver

    model = build_model(load_deck(path, []))
    snap = Solver(model).snapshot_at(min(3, model.n_steps))
    assert snap.finite and np.isfinite(snap.energy_error)
