"""checkpoint.npz is data only and belongs to the build that wrote it (fragdem/output/checkpoint.py
docstring): arrays read with allow_pickle=False and JSON metadata with a checksum, so a file
someone sends cannot run code; a checkpoint of another build, a damaged one, or one of the
earlier pickle format is refused with a clear message."""

import io
import json
import pickle
import zipfile

import numpy as np
import pytest

from fragdem.output.checkpoint import (CHECKPOINT_FILE, LEGACY_CHECKPOINT_FILE, META_ENTRY, CheckpointError,
                                       load_checkpoint, save_checkpoint, source_fingerprint)


class Marker:
    """Unpickling this creates a marker file: a stand-in for a payload that runs code."""

    path = None

    def __reduce__(self):
        return (open, (str(self.path), "w"))


def test_a_checkpoint_loads_in_the_build_that_wrote_it(tmp_path):
    arrays = {"state.x": np.arange(6.0).reshape(3, 2), "state.dof_kind": np.ones((3, 2), np.int8)}
    save_checkpoint(tmp_path, arrays, {"progress": {"step": 7, "max_error": float("inf")}})
    loaded, meta = load_checkpoint(tmp_path)
    assert sorted(loaded) == sorted(arrays)
    for name in arrays:
        np.testing.assert_array_equal(loaded[name], arrays[name])
        assert loaded[name].dtype == arrays[name].dtype
    assert meta["progress"] == {"step": 7, "max_error": float("inf")}
    assert meta["fragdem_sources"] == source_fingerprint()
    assert len(source_fingerprint()) == 16 and int(source_fingerprint(), 16) >= 0


def rewrite(path, change):
    """Rewrite the checkpoint at ``path`` with its meta passed through ``change``."""
    with np.load(path, allow_pickle=False) as archive:
        entries = {name: archive[name] for name in archive.files}
    meta = json.loads(entries.pop(META_ENTRY).tobytes())
    change(meta, entries)
    buffer = io.BytesIO()
    np.savez(buffer, **entries, **{META_ENTRY: np.frombuffer(json.dumps(meta).encode(), np.uint8)})
    path.write_bytes(buffer.getvalue())


@pytest.mark.parametrize("sources", [None, "0123456789abcdef"])
def test_a_checkpoint_of_another_build_is_refused_clearly(tmp_path, sources):
    save_checkpoint(tmp_path, {"a": np.zeros(3)}, {"progress": {}})

    def change(meta, entries):
        if sources is None:
            del meta["fragdem_sources"]
        else:
            meta["fragdem_sources"] = sources

    rewrite(tmp_path / CHECKPOINT_FILE, change)
    with pytest.raises(CheckpointError) as refused:
        load_checkpoint(tmp_path)
    message = str(refused.value)
    assert "another build of fragdem" in message and source_fingerprint() in message
    assert "start the run again" in message


def test_a_damaged_checkpoint_is_refused_by_its_checksum(tmp_path):
    save_checkpoint(tmp_path, {"a": np.zeros(3)}, {"progress": {}})
    rewrite(tmp_path / CHECKPOINT_FILE, lambda meta, entries: entries.update(a=np.ones(3)))
    with pytest.raises(CheckpointError, match="damaged"):
        load_checkpoint(tmp_path)


def test_a_crafted_npz_with_an_object_array_runs_nothing(tmp_path):
    marker = tmp_path / "ran"
    Marker.path = marker
    buffer = io.BytesIO()
    np.savez(buffer, payload=np.array([Marker()], dtype=object))
    (tmp_path / CHECKPOINT_FILE).write_bytes(buffer.getvalue())
    with pytest.raises(CheckpointError) as refused:
        load_checkpoint(tmp_path)
    assert not marker.exists()
    assert CHECKPOINT_FILE in str(refused.value) and "nothing in it was loaded" in str(refused.value)


def test_a_pickle_in_place_of_the_checkpoint_runs_nothing(tmp_path):
    """A pickle under either name: the npz name is not a zip archive, the legacy name is
    refused unread."""
    marker = tmp_path / "ran"
    Marker.path = marker
    (tmp_path / CHECKPOINT_FILE).write_bytes(pickle.dumps(Marker()))
    with pytest.raises(CheckpointError, match="not a readable checkpoint"):
        load_checkpoint(tmp_path)
    (tmp_path / CHECKPOINT_FILE).unlink()
    (tmp_path / LEGACY_CHECKPOINT_FILE).write_bytes(pickle.dumps(Marker()))
    with pytest.raises(CheckpointError, match="can run code when loaded: it is not read"):
        load_checkpoint(tmp_path)
    assert not marker.exists()


def test_an_archive_without_meta_is_not_a_checkpoint(tmp_path):
    with zipfile.ZipFile(tmp_path / CHECKPOINT_FILE, "w") as archive:
        archive.writestr("x.npy", b"not an array")
    with pytest.raises(CheckpointError):
        load_checkpoint(tmp_path)
    buffer = io.BytesIO()
    np.savez(buffer, x=np.zeros(2))
    (tmp_path / CHECKPOINT_FILE).write_bytes(buffer.getvalue())
    with pytest.raises(CheckpointError, match="not a fragdem checkpoint"):
        load_checkpoint(tmp_path)


def test_save_refuses_object_arrays(tmp_path):
    with pytest.raises(TypeError):
        save_checkpoint(tmp_path, {"a": np.array([object()])}, {})
