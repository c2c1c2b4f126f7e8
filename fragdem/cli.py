"""Command-line interface: ``fragdem run | validate | info | schema | render | plot``.

Exit codes: 0 success, 1 user error (bad deck, failed run), 2 usage error (typer),
3 run interrupted by Ctrl-C / SIGTERM after writing a checkpoint (``fragdem run --resume RUN``).
Heavy modules (numba kernels, pyvista) are imported inside the command that needs them,
so ``--help`` and ``validate`` stay fast.
"""

from __future__ import annotations

import json
from functools import partial
from pathlib import Path
from typing import List, Optional

import typer
from rich.console import Console

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="fragdem: 2-D deformable discrete elements for fragmenting geomaterials.",
)
console = Console()
err_console = Console(stderr=True)


def _fail(messages: list[str], header: str) -> None:
    err_console.print(f"[bold red]{header}[/bold red]")
    for message in messages:
        err_console.print(f"  - {message}", markup=False, highlight=False, soft_wrap=True)
    raise typer.Exit(code=1)


def _load_model(deck_path: Path, overrides: list[str]):
    from fragdem.deck import DeckError, load_deck

    try:
        deck = load_deck(deck_path, overrides)
    except DeckError as error:
        _fail(error.errors, f"Invalid deck {deck_path}:")
    from fragdem.model import ModelError, build_model

    try:
        model = build_model(deck, deck_path=deck_path)
    except ModelError as error:
        _fail(error.errors, f"Cannot build a model from {deck_path}:")
    return deck, model


SetOption = typer.Option(
    None, "--set", help="Override a deck value: dotted.key=value (repeatable)."
)


@app.command()
def validate(
    deck: Path = typer.Argument(..., help="TOML deck to check."),
    set_: Optional[List[str]] = SetOption,
) -> None:
    """Check a deck and print a summary of the model; nothing is run."""
    from fragdem.model import describe

    _, model = _load_model(deck, set_ or [])
    console.print(describe(model), markup=False, highlight=False, soft_wrap=True)
    console.print("[green]Deck is valid.[/green]")


@app.command()
def schema(
    out: Optional[Path] = typer.Option(None, "--out", help="Write the schema here instead of stdout."),
) -> None:
    """Print (or write) the JSON Schema of the deck."""
    from fragdem.deck import deck_json_schema

    text = json.dumps(deck_json_schema(), indent=2, sort_keys=True) + "\n"
    if out is None:
        typer.echo(text, nl=False)
    else:
        out.write_text(text, encoding="utf-8")
        console.print(f"Schema written to {out}")


@app.command()
def run(
    deck: Optional[Path] = typer.Argument(None, help="TOML deck to run (not with --resume)."),
    out: Optional[Path] = typer.Option(None, "--out", help="Run directory (default runs/<deck name>)."),
    set_: Optional[List[str]] = SetOption,
    threads: Optional[int] = typer.Option(None, "--threads", min=1, help="Number of threads."),
    overwrite: bool = typer.Option(False, "--overwrite", help="Replace an existing run directory."),
    quiet: bool = typer.Option(False, "--quiet", help="No progress bar."),
    resume: Optional[Path] = typer.Option(None, "--resume", help="Continue the run in this directory from its "
                                          "last checkpoint."),
) -> None:
    """Run a deck and write a VTU/PVD series, history.csv and summary.json (or resume a run)."""
    from fragdem.run import RunError, RunInterrupted

    if resume is not None:
        if deck is not None or set_ or out is not None or overwrite:
            _fail(["--resume RUN continues the run with the deck it was started with; give no DECK, --set, "
                   "--out or --overwrite with it"], "Cannot resume:")
        from fragdem.run import resume as resume_run

        run_dir = resume
        action = partial(resume_run, run_dir, threads=threads, quiet=quiet)
    else:
        if deck is None:
            _fail(["give the DECK to run, or --resume RUN to continue a run"], "Nothing to run:")
        deck_obj, model = _load_model(deck, set_ or [])
        run_dir = out if out is not None else Path("runs") / deck.stem
        from fragdem.run import execute

        action = partial(execute, deck_obj, model, run_dir, threads=threads, overwrite=overwrite, quiet=quiet)
    try:
        summary = action()
    except RunInterrupted as error:
        err_console.print(f"[bold yellow]Run interrupted:[/bold yellow] {error.errors[0]}", highlight=False,
                          soft_wrap=True)
        raise typer.Exit(code=3)
    except RunError as error:
        _fail(error.errors, "Run failed:")
    console.print(
        f"Finished {summary['steps']} steps in {summary['wall_time_s']:.1f} s "
        f"({summary['element_steps_per_s'] / 1e6:.2f} M element-steps/s); results in {run_dir}"
    )


@app.command()
def info(
    run_dir: Path = typer.Argument(..., help="Run directory written by 'fragdem run'."),
) -> None:
    """Status (running / finished / failed / interrupted), progress, deck and last checkpoint of a run."""
    from fragdem.report import InfoError, run_info

    try:
        text = run_info(run_dir)
    except InfoError as error:
        _fail(error.errors, "Cannot report:")
    console.print(text, markup=False, highlight=False, soft_wrap=True)


@app.command()
def render(
    run_dir: Path = typer.Argument(..., help="Run directory written by 'fragdem run'."),
    field: str = typer.Option("von_mises", "--field", help="Field to colour by."),
    frame: str = typer.Option("last", "--frame", help="Frame index or 'last'."),
    out: Optional[Path] = typer.Option(None, "--out", help="PNG file (default RUN/<field>_<frame>.png)."),
) -> None:
    """Render one frame to PNG off-screen (no display needed)."""
    from fragdem.render import RenderError, render_frame

    try:
        path = render_frame(run_dir, field=field, frame=frame, out=out)
    except RenderError as error:
        _fail(error.errors, "Cannot render:")
    console.print(f"Wrote {path}")


@app.command()
def plot(
    run_dirs: List[Path] = typer.Argument(..., help="Run directories written by 'fragdem run' (overlaid)."),
    out: Optional[Path] = typer.Option(None, "--out", help="Directory for the PNGs (default RUN/plots)."),
    label: Optional[List[str]] = typer.Option(None, "--label", help="Legend name of each run (repeat per run)."),
) -> None:
    """History figures as PNGs: force-displacement, energies, crack and fragment counts, fragment sizes."""
    from fragdem.plot import PlotError, plot_runs

    try:
        paths = plot_runs(run_dirs, out=out, labels=label or [])
    except PlotError as error:
        _fail(error.errors, "Cannot plot:")
    for path in paths:
        console.print(f"Wrote {path}")


if __name__ == "__main__":  # pragma: no cover
    app()
