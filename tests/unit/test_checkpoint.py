"""checkpoint.pkl belongs to the build that wrote it (fragdem/output/checkpoint.py docstring).

A checkpoint pickles the solver with its internal arrays, so a checkpoint from another build
(the same version number, other sources, e.g. before the narrow phase took its entered-body
plan) must be refused with a clear message instead of failing inside the resumed run."""

import pickle

import pytest

from fragdem.output.checkpoint import (CHECKPOINT_FILE, CheckpointError, load_checkpoint, save_checkpoint,
                                       source_fingerprint)


def test_a_checkpoint_loads_in_the_build_that_wrote_it(tmp_path):
    save_checkpoint(tmp_path, {"solver": [1, 2, 3], "progress": {"step": 7}})
    payload = load_checkpoint(tmp_path)
    assert payload["solver"] == [1, 2, 3] and payload["progress"] == {"step": 7}
    assert payload["fragdem_sources"] == source_fingerprint()
    assert len(source_fingerprint()) == 16 and int(source_fingerprint(), 16) >= 0


@pytest.mark.parametrize("sources", [None, "0123456789abcdef"])
def test_a_checkpoint_of_another_build_is_refused_clearly(tmp_path, sources):
    save_checkpoint(tmp_path, {"solver": None, "progress": {}})
    path = tmp_path / CHECKPOINT_FILE
    payload = pickle.loads(path.read_bytes())
    if sources is None:
        del payload["fragdem_sources"]          # written before builds were fingerprinted
    else:
        payload["fragdem_sources"] = sources
    path.write_bytes(pickle.dumps(payload))
    with pytest.raises(CheckpointError) as refused:
        load_checkpoint(tmp_path)
    message = str(refused.value)
    assert "another build of fragdem" in message and source_fingerprint() in message
    assert "start the run again" in message
