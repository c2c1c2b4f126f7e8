"""Python API for notebooks and scripts: run a deck, open a run directory.

::

    import fragdem
    run = fragdem.run_deck("cases/indentation-elastic.toml", overrides=["mesh.size=0.5"])
    run.history                # pandas DataFrame of history.csv
    run.frame(-1)              # pyvista mesh of the last frame

``run_deck`` goes through the code path of ``fragdem run``: the deck is loaded and built by
``fragdem.deck.load_deck`` and ``fragdem.model.build_model``, and run by
``fragdem.run.execute``, which holds BLAS to one thread while the run lasts (see
``fragdem.run_start.single_threaded_blas``) and writes the same run directory. ``open_run``
reads a run directory that any run wrote (finished, failed, interrupted or still running).

Errors are fragdem's own exceptions, each with ``errors``, a list of messages: ``DeckError``
(invalid deck), ``ModelError`` (a deck that cannot be built), ``RunError`` (a run that could
not start or stopped on a failed check; ``RunInterrupted`` after Ctrl-C, with a checkpoint),
and ``RunOpenError`` (a directory that is not a run, a frame out of range, a damaged file).

pandas (``.history``, ``.fragments``) is the optional extra ``fragdem[api]``; pyvista
(``.frame``) is a dependency of fragdem. Both are imported only when used, so importing
``fragdem`` stays light.
"""

from __future__ import annotations

import tomllib
from os import PathLike
from pathlib import Path
from typing import Iterable

DEFAULT_RUNS_FOLDER = Path("runs")
"""``run_deck(..., out=None)`` writes to ``runs/<deck name>`` under the current working
directory, as ``fragdem run`` does."""


class RunOpenError(Exception):
    """A run directory cannot be read as asked; ``errors`` holds one message per problem."""

    def __init__(self, errors: list[str]):
        super().__init__("; ".join(errors))
        self.errors = list(errors)


def default_run_dir(deck_path: str | PathLike) -> Path:
    """Where a run of ``deck_path`` goes when no ``out`` is given: ``runs/<deck file stem>``."""
    return DEFAULT_RUNS_FOLDER / Path(deck_path).stem


def _pandas():
    try:
        import pandas
    except ImportError:
        raise RunOpenError(["pandas is needed for Run.history and Run.fragments: install the extra "
                            "with pip install 'fragdem[api]'"]) from None
    return pandas


class Run:
    """A run directory written by ``fragdem run`` (or ``run_deck``), read on demand.

    ``path``: the directory (absolute); ``summary``, ``history``, ``times``, ``deck``: see each property;
    ``frame(i)`` and ``fragments(i)``: frame ``i`` (0 is t = 0; negative counts from the end,
    -1 the last). Every read goes to the files, so a run still going shows its progress."""

    def __init__(self, path: str | PathLike):
        # absolute, so a later change of the working directory (a notebook's %cd) keeps it
        self.path = Path(path).absolute()
        if not self.path.is_dir():
            raise RunOpenError([f"run directory {path} does not exist"])
        if not (self.path / "deck.resolved.toml").is_file():
            raise RunOpenError([f"{self.path} is not a run directory written by fragdem (it has no "
                                f"deck.resolved.toml); give the --out directory of a run"])

    def __repr__(self) -> str:
        return f"Run({str(self.path)!r})"

    def _file(self, name: str) -> Path:
        path = self.path / name
        if not path.is_file():
            raise RunOpenError([f"{path} does not exist yet: the run has not written it (see fragdem info "
                                f"{self.path})"])
        return path

    @property
    def summary(self) -> dict:
        """summary.json (status, steps, dt and its limits, wall time, final values)."""
        from fragdem.rundir import RunDirError, read_json

        try:
            return read_json(self._file("summary.json"))
        except RunDirError as error:
            raise RunOpenError(error.errors) from None

    @property
    def status(self) -> dict:
        """status.json: status, progress (step, time) and the last checkpoint, rewritten every frame."""
        from fragdem.rundir import RunDirError, read_json

        try:
            return read_json(self._file("status.json"))
        except RunDirError as error:
            raise RunOpenError(error.errors) from None

    @property
    def deck(self) -> dict:
        """The resolved deck (deck.resolved.toml) as a dict: every default filled in, SI units."""
        path = self._file("deck.resolved.toml")
        try:
            return tomllib.loads(path.read_text(encoding="utf-8"))
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
            raise RunOpenError([f"{path}: damaged ({error}); run the deck again"]) from None

    def _csv(self, name: str):
        pandas = _pandas()
        path = self._file(name)
        try:
            return pandas.read_csv(path)
        except (ValueError, UnicodeDecodeError) as error:   # pandas' parser errors are ValueErrors
            raise RunOpenError([f"{path}: damaged ({error}); run the deck again"]) from None

    @property
    def history(self):
        """history.csv as a pandas DataFrame: one row per history point (time, indenter
        displacement and force, the energies, the balance error, fragment and crack counts)."""
        return self._csv("history.csv")

    def _frames(self):
        from fragdem.render import RenderError, read_collection

        try:
            return read_collection(self._file("series.pvd"))
        except RenderError as error:
            raise RunOpenError(error.errors) from None

    @property
    def times(self) -> list[float]:
        """The time [s] of each frame written, in order (frame 0 is t = 0)."""
        return [entry.time for entry in self._frames()]

    def _frame_index(self, index: int) -> tuple[int, list]:
        from fragdem.render import RenderError, resolve_frame_index

        frames = self._frames()
        if isinstance(index, bool) or not isinstance(index, int):
            raise RunOpenError([f"frame index must be an integer, not {index!r}"])
        try:
            return resolve_frame_index(index, len(frames)), frames
        except RenderError as error:
            raise RunOpenError(error.errors) from None

    def frame(self, index: int = -1):
        """Frame ``index`` as a pyvista UnstructuredGrid in its deformed configuration: points
        at the current positions (the file's reference positions plus its ``displacement``,
        so a split node's copies lie apart and cracks are open), the reference positions in
        the point data ``reference_position``; point data also ``displacement``, ``velocity``,
        ``node_id`` and ``parent`` (the mesh vertex of each node), cell data the stresses,
        fragment, state, ... (a frame of an earlier version, written at the current
        positions, has no ``reference_position``)."""
        from fragdem.render import RenderError, read_frame_mesh

        position, frames = self._frame_index(index)
        try:
            return read_frame_mesh(frames[position].path)
        except RenderError as error:
            raise RunOpenError(error.errors) from None

    def fragments(self, index: int = -1):
        """The fragments of frame ``index`` as a pandas DataFrame: fragment id, area [m^2],
        size d = sqrt(4A/pi) [m], centroid, velocity and element count."""
        position, _ = self._frame_index(index)
        table = self._csv("fragments.csv")
        return table[table["frame"] == position].reset_index(drop=True)


def open_run(path: str | PathLike) -> Run:
    """The run directory ``path`` as a ``Run``; RunOpenError if it is not one."""
    return Run(path)


def run_deck(deck: str | PathLike, out: str | PathLike | None = None, overrides: Iterable[str] = (),
             threads: int | None = None, quiet: bool = True, overwrite: bool = False) -> Run:
    """Run the deck file ``deck`` as ``fragdem run`` does and return its ``Run``.

    ``out``: the run directory (default ``runs/<deck name>`` in the current working
    directory); ``overrides``: ``dotted.key=value`` strings, as ``--set``; ``threads``:
    numba's threads (default all cores); ``quiet``: no progress bar; ``overwrite``: replace
    an existing run directory (only a fragdem run directory, as ``--overwrite``).

    Raises DeckError, ModelError or RunError (fragdem.deck, fragdem.model, fragdem.run)."""
    from fragdem.deck import load_deck
    from fragdem.model import build_model
    from fragdem.run import execute

    deck_path = Path(deck)
    if isinstance(overrides, str):
        overrides = [overrides]        # one override given bare, not in a list
    loaded = load_deck(deck_path, list(overrides))
    model = build_model(loaded, deck_path=deck_path)
    run_dir = Path(out) if out is not None else default_run_dir(deck_path)
    execute(loaded, model, run_dir, threads=threads, overwrite=overwrite, quiet=quiet, deck_path=deck_path)
    return Run(run_dir)
