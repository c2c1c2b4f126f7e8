"""Command-line interface: ``fragdem run | validate | info | sweep | schema | render | plot``.

Exit codes: 0 success, 1 user error (bad deck, failed run), 2 usage error (typer),
3 interrupted by Ctrl-C / SIGTERM: a run after writing a checkpoint (``fragdem run --resume
RUN``), a sweep with its finished members kept (the same command again finishes it).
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
from rich.markup import escape
from typer.core import TyperCommand, TyperGroup


def _bare_flags(params):
    """Boolean flags take no value, so their help shows no type (typer would print <bool>)."""
    for param in params:
        if getattr(param, "is_flag", False) and param.metavar is None:
            param.metavar = ""
    return params


class _Command(TyperCommand):
    def get_params(self, ctx):
        return _bare_flags(super().get_params(ctx))


class _Group(TyperGroup):
    def get_params(self, ctx):
        return _bare_flags(super().get_params(ctx))


EXIT_CODES = "Exit codes: 0 success, 1 user error ({}), 2 usage error"


INTERRUPTED = {"run": "3 interrupted by Ctrl-C or SIGTERM after writing a checkpoint",
               "sweep": "3 interrupted by Ctrl-C or SIGTERM (the same command again finishes the sweep)"}
"""The commands that exit with code 3, and what it means for each."""


def _epilog(examples: list[str], errors: str, interrupted: str | None = None) -> str:
    """The end of a command's --help: examples, one a line, and the exit codes (``interrupted``:
    what exit code 3 means, for a command that can be interrupted)."""
    codes = EXIT_CODES.format(errors)
    if interrupted:
        codes += f", {interrupted}"
    lines = "\n".join(f"  $ {example}" for example in examples)
    return f"Examples:\n\n{lines}\n\n{codes}."


app = typer.Typer(
    cls=_Group,
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
    help="fragdem: 2-D deformable discrete elements for fragmenting geomaterials.",
    epilog=_epilog(["fragdem validate cases/indentation.toml", "fragdem run cases/indentation.toml",
                    "fragdem render runs/indentation --field fragment", "fragdem run -h"],
                   "invalid deck, failed run, unreadable run directory",
                   interrupted="3 interrupted by Ctrl-C or SIGTERM (run, sweep)"),
)
console = Console()
err_console = Console(stderr=True)


def _version(value: bool) -> None:
    if value:
        from importlib.metadata import PackageNotFoundError, version

        try:
            number = version("fragdem")
        except PackageNotFoundError:        # a source tree that was never installed
            from fragdem import __version__ as number
        typer.echo(f"fragdem {number}")
        raise typer.Exit()


@app.callback()
def main(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                 help="Print the fragdem version and exit."),
) -> None:
    """fragdem: 2-D deformable discrete elements for fragmenting geomaterials."""


HELP_ENDS = {
    "validate": (["fragdem validate cases/indentation.toml",
                  'fragdem validate cases/indentation.toml --set mesh.size=0.1 --set solver.end_time="0.05 s"'],
                 "invalid deck, or one that cannot be built into a model"),
    "schema": (["fragdem schema", "fragdem schema --out schemas/deck.schema.json"], "the file cannot be written"),
    "run": (["fragdem run cases/indentation.toml",
             "fragdem run cases/indentation.toml --out runs/fine --set mesh.size=0.025",
             "fragdem run --resume runs/fine"], "invalid deck, run directory refused, failed run"),
    "info": (["fragdem info runs/indentation"], "not a run directory, or a damaged one"),
    "sweep": (["fragdem sweep cases/indentation.toml --seeds 1-8 --out sweeps/fig3",
               "fragdem sweep cases/indentation.toml --seeds 1,2 --grid interface.friction=0.3,0.577"],
              "invalid sweep or deck, a member failed"),
    "render": (["fragdem render runs/indentation --field fragment",
                "fragdem render runs/indentation --field von_mises --frame 10 --out fig.png",
                "fragdem render runs/indentation --field state --bounds 4,8,1,2 --size 1200x500",
                "fragdem render runs/indentation --field s_max --clim -2,2 --animate s_max.gif",
                "fragdem render runs/indentation --field fragment --animate fragments.mp4"],
               "not a run directory, unknown field, frame out of range, bad option value"),
    "plot": (["fragdem plot runs/indentation", "fragdem plot runs/a runs/b --label A --label B --out figures",
              "fragdem plot sweeps/fig3"], "not a run or sweep directory, or a damaged one"),
}
"""Per command: the examples and the user errors (exit code 1) its --help ends with."""


def _help_end(command: str) -> str:
    examples, errors = HELP_ENDS[command]
    return _epilog(examples, errors, interrupted=INTERRUPTED.get(command))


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


@app.command(cls=_Command, epilog=_help_end("validate"))
def validate(
    deck: Path = typer.Argument(..., help="TOML deck to check."),
    set_: Optional[List[str]] = SetOption,
) -> None:
    """Check a deck and print a summary of the model, the run's cost and any warning; nothing is run."""
    from fragdem.model_summary import describe
    from fragdem.preflight import validate_report

    deck_obj, model = _load_model(deck, set_ or [])
    lines, warnings = validate_report(deck_obj, model)
    console.print("\n".join([describe(model), *lines]), markup=False, highlight=False, soft_wrap=True)
    for warning in warnings:
        err_console.print(f"[bold yellow]Warning:[/bold yellow] {escape(warning)}", highlight=False, soft_wrap=True)
    console.print("[green]Deck is valid.[/green]")


@app.command(cls=_Command, epilog=_help_end("schema"))
def schema(
    out: Optional[Path] = typer.Option(None, "--out", help="Write the schema here instead of stdout."),
) -> None:
    """Print (or write) the JSON Schema of the deck."""
    from fragdem.deck import deck_json_schema

    text = json.dumps(deck_json_schema(), indent=2, sort_keys=True) + "\n"
    if out is None:
        typer.echo(text, nl=False)
    else:
        try:
            out.write_text(text, encoding="utf-8")
        except OSError as error:
            _fail([f"--out {out}: {error.strerror or error}; give a writable file path"], "Cannot write the schema:")
        console.print(f"Schema written to {out}")


@app.command(cls=_Command, epilog=_help_end("run"))
def run(
    deck: Optional[Path] = typer.Argument(None, help="TOML deck to run (not with --resume)."),
    out: Optional[Path] = typer.Option(None, "--out", help="Run directory (default runs/<deck name>)."),
    set_: Optional[List[str]] = SetOption,
    threads: Optional[int] = typer.Option(None, "--threads", min=1, help="Number of threads."),
    overwrite: bool = typer.Option(False, "--overwrite", help="Replace an existing run directory (only a "
                                   "fragdem run directory holding nothing else, and not while it runs)."),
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
        from fragdem.api import default_run_dir
        from fragdem.run import execute

        run_dir = out if out is not None else default_run_dir(deck)
        action = partial(execute, deck_obj, model, run_dir, threads=threads, overwrite=overwrite, quiet=quiet,
                         deck_path=deck)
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


@app.command(cls=_Command, epilog=_help_end("info"))
def info(
    run_dir: Path = typer.Argument(..., help="Run directory written by 'fragdem run'."),
) -> None:
    """Status (running / finished / failed / interrupted), progress, deck and last checkpoint of a run."""
    from fragdem.report import InfoError, run_info
    from fragdem.rundir import RunDirError

    try:
        text = run_info(run_dir)
    except (InfoError, RunDirError) as error:
        _fail(error.errors, "Cannot report:")
    console.print(text, markup=False, highlight=False, soft_wrap=True)


@app.command(cls=_Command, epilog=_help_end("sweep"))
def sweep(
    deck: Path = typer.Argument(..., help="TOML deck every member runs."),
    seeds: str = typer.Option("1", "--seeds", help="Seeds: a range first-last and/or a list, e.g. 1-32 or 1,5,9."),
    grid: Optional[List[str]] = typer.Option(None, "--grid", help="dotted.key=v1,v2,... (repeatable: every "
                                             "combination of the grids, each with every seed)."),
    workers: Optional[int] = typer.Option(None, "--workers", min=1, help="Workers of the embedded LocalCluster "
                                          "(default: one per core)."),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Address of an existing Dask scheduler "
                                            "(tcp://host:8786) instead of a LocalCluster."),
    out: Optional[Path] = typer.Option(None, "--out", help="Sweep directory (default sweeps/<deck name>)."),
    set_: Optional[List[str]] = SetOption,
    overwrite: bool = typer.Option(False, "--overwrite", help="Re-run members whose directory holds a run with "
                                   "other settings (another deck, --set, --grid, seed or fragdem version); "
                                   "without it such a sweep is refused."),
    quiet: bool = typer.Option(False, "--quiet", help="No progress bar."),
) -> None:
    """Run a deck over seeds and parameter grids on Dask; write sweep.csv and one run directory per member.

    Re-running a sweep into the same --out reuses a finished member only if it ran with the
    same resolved deck (overrides and seed included) and fragdem version, resumes unfinished
    ones from their checkpoints, and refuses members run with other settings unless
    --overwrite is given."""
    from fragdem.sweep import SweepError, members, parse_grid, parse_seeds, run_sweep

    try:
        seed_list, grid_list = parse_seeds(seeds), parse_grid(grid or [])
        members(grid_list, seed_list)         # bounded (sweep.MAX_MEMBERS) before any member is built
    except SweepError as error:
        _fail(error.errors, "Invalid sweep:")
    # every member's deck is checked before anything runs, so a typo fails at once
    from fragdem.deck import DeckError, load_deck

    problems = []
    fixed = list(set_ or [])
    for member in members(grid_list, seed_list[:1]):
        try:
            load_deck(deck, fixed + member.overrides)
        except DeckError as error:
            problems += [f"{', '.join(member.overrides)}: {message}" for message in error.errors]
    if problems:
        _fail(problems, f"Invalid deck {deck} for the sweep:")
    target = out if out is not None else Path("sweeps") / deck.stem
    from fragdem.run_start import sigterm_interrupts

    try:
        with sigterm_interrupts():
            rows = run_sweep(deck, seed_list, grid_list, target, fixed=fixed, workers=workers,
                             scheduler=scheduler, quiet=quiet, overwrite=overwrite)
    except SweepError as error:
        _fail(error.errors, f"Cannot run the sweep into {target}:")
    except KeyboardInterrupt:
        # sweep.csv holds the members that finished; each member's run directory is its result
        err_console.print(f"[bold yellow]Sweep interrupted:[/bold yellow] {escape(str(target / 'sweep.csv'))} "
                          f"lists the members that finished; run the same command again to finish the sweep "
                          f"(finished members are kept; unfinished ones resume from their checkpoints or run again)",
                          highlight=False, soft_wrap=True)
        raise typer.Exit(code=3)
    finished = sum(row["status"] == "finished" for row in rows)
    console.print(f"{finished} of {len(rows)} members finished; {target / 'sweep.csv'}")
    if finished < len(rows):
        for row in rows:
            if row["status"] != "finished":
                err_console.print(f"  - {row['run_dir']} (seed {row['seed']}): {row['status']}: {row.get('error', '')}",
                                  markup=False, highlight=False, soft_wrap=True)
        raise typer.Exit(code=1)


@app.command(cls=_Command, epilog=_help_end("render"))
def render(
    run_dir: Path = typer.Argument(..., help="Run directory written by 'fragdem run'."),
    field: str = typer.Option("von_mises", "--field", help="Field to colour by (an unknown one lists those of the "
                              "run); state, yielding and crack_mode get a legend of their classes."),
    frame: str = typer.Option("last", "--frame", help="Frame index (negative from the end) or 'last'."),
    out: Optional[Path] = typer.Option(None, "--out", help="PNG file (default RUN/<field>_<frame>.png)."),
    animate: Optional[Path] = typer.Option(None, "--animate", help="Draw every frame into this .gif or .mp4 "
                                           "instead (one colour range for all; MP4 needs fragdem[video])."),
    bounds: Optional[str] = typer.Option(None, "--bounds", metavar="XMIN,XMAX,YMIN,YMAX",
                                         help="Zoom on this box [m]; the colour range is that of the box."),
    clim: Optional[str] = typer.Option(None, "--clim", metavar="LO,HI",
                                       help="Colour range in the field's unit (MPa for stresses)."),
    log: bool = typer.Option(False, "--log", help="Log colour scale (positive fields only)."),
    size: Optional[str] = typer.Option(None, "--size", metavar="WxH", help="Image size in pixels (default: 1600 "
                                       "wide, as high as the view needs)."),
) -> None:
    """Render one frame to PNG off-screen (no display needed), or every frame to a GIF or MP4."""
    from fragdem.render import RenderError, animate_run, parse_bounds, parse_clim, parse_size, render_frame

    try:
        options = dict(field=field, bounds=parse_bounds(bounds), clim=parse_clim(clim), log=log,
                       window_size=parse_size(size))
        if animate is not None:
            if out is not None or frame != "last":
                raise RenderError(["--animate FILE draws every frame into FILE: give no --out or --frame with it"])
            path = animate_run(run_dir, animate, **options)
        else:
            path = render_frame(run_dir, frame=frame, out=out, **options)
    except RenderError as error:
        _fail(error.errors, "Cannot render:")
    console.print(f"Wrote {path}")


@app.command(cls=_Command, epilog=_help_end("plot"))
def plot(
    run_dirs: List[Path] = typer.Argument(..., help="Run directories written by 'fragdem run' (overlaid)."),
    out: Optional[Path] = typer.Option(None, "--out", help="Directory for the PNGs (default RUN/plots)."),
    label: Optional[List[str]] = typer.Option(None, "--label", help="Legend name of each run (repeat per run)."),
) -> None:
    """History figures as PNGs: force-displacement, energies, crack and fragment counts, fragment sizes
    (of a sweep directory: size distribution and force-displacement band over its seeds)."""
    from fragdem.plot import PlotError, plot_runs

    try:
        if len(run_dirs) == 1 and (run_dirs[0] / "sweep.csv").is_file():
            from fragdem.plot_sweep import plot_sweep

            paths = plot_sweep(run_dirs[0], out=out)
        else:
            paths = plot_runs(run_dirs, out=out, labels=label or [])
    except PlotError as error:
        _fail(error.errors, "Cannot plot:")
    for path in paths:
        console.print(f"Wrote {path}")


if __name__ == "__main__":  # pragma: no cover
    app()
