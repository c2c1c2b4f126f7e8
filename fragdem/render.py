"""Off-screen rendering of one frame of a run directory to PNG.

A run directory (see ``docs/contracts.md``, section "Output") holds ``series.pvd``,
a ParaView collection listing ``frames/frame_NNNN.vtu`` with their times, and
optionally ``indenter.pvd`` listing the rigid indenter polygon per frame.

:func:`render_frame` draws the mesh of one frame coloured by one field, seen from
above in parallel projection, with a horizontal colour bar, a title giving the
time, and the indenter in dark grey.  Every problem the user can cause (missing
directory, bad frame index, unknown field, unreadable file) is reported as a
:class:`RenderError` carrying human-readable messages, never as a traceback.

pyvista is imported inside :func:`render_frame` only, so importing this module
(and running ``fragdem --help``) stays fast.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ElementTree
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from fragdem.output.files import replacing

EDGE_CELL_LIMIT = 20_000
"""Element edges are drawn by default only for meshes with at most this many cells."""

INDENTER_COLOR = "#404040"
EDGE_COLOR = "#303030"

# Layout of the picture, as fractions of the window height / width.
TITLE_BAND = 0.12  # top band kept free for the title
COLORBAR_BAND = 0.24  # bottom band kept free for the colour bar and its labels
SIDE_MARGIN = 0.03  # left and right margin around the mesh


class RenderError(Exception):
    """A frame cannot be rendered; ``errors`` holds one message per problem."""

    def __init__(self, errors: Sequence[str]):
        self.errors = list(errors)
        super().__init__("; ".join(self.errors))


@dataclass(frozen=True)
class FieldStyle:
    """How a field is labelled and coloured."""

    label: str
    unit: str = ""
    scale: float = 1.0  # multiply the stored (SI) values by this for display
    signed: bool = False  # diverging colour map, symmetric about zero
    cmap: str = "viridis"
    categorical: bool = False  # integer labels: a qualitative map, no colour bar

    @property
    def bar_title(self) -> str:
        return f"{self.label} [{self.unit}]" if self.unit else self.label


_STRESS_MPA = dict(unit="MPa", scale=1e-6)
FIELD_STYLES: dict[str, FieldStyle] = {
    "von_mises": FieldStyle("von Mises stress", cmap="turbo", **_STRESS_MPA),
    "s_max": FieldStyle("Major principal stress", signed=True, cmap="coolwarm", **_STRESS_MPA),
    "s_min": FieldStyle("Minor principal stress", signed=True, cmap="coolwarm", **_STRESS_MPA),
    "stress_xx": FieldStyle("Stress xx", signed=True, cmap="coolwarm", **_STRESS_MPA),
    "stress_yy": FieldStyle("Stress yy", signed=True, cmap="coolwarm", **_STRESS_MPA),
    "stress_zz": FieldStyle("Stress zz", signed=True, cmap="coolwarm", **_STRESS_MPA),
    "stress_xy": FieldStyle("Shear stress xy", signed=True, cmap="coolwarm", **_STRESS_MPA),
    "fragment": FieldStyle("Fragments", cmap="tab20", categorical=True),
    "fragment_area": FieldStyle("Fragment area", unit="m^2"),
    "tensile_strength": FieldStyle("Tensile strength", cmap="viridis", **_STRESS_MPA),
    "compressive_strength": FieldStyle("Compressive strength", cmap="viridis", **_STRESS_MPA),
    "state": FieldStyle("Element state (0 intact, 1 tension crack, 2 shear crack, 3 both)", cmap="viridis"),
    "displacement": FieldStyle("|displacement|", unit="m"),
    "velocity": FieldStyle("|velocity|", unit="m/s"),
}
"""Known fields; any other array of the frame is shown under its raw name, no unit."""

TENSOR_COMPONENTS = ("stress_xx", "stress_yy", "stress_zz", "stress_xy", "von_mises", "s_max", "s_min")


def field_style(field: str, n_components: int = 1) -> FieldStyle:
    """Style of ``field``; unknown scalars fall back to the raw name, vectors to ``|name|``."""
    if field in FIELD_STYLES:
        return FIELD_STYLES[field]
    return FieldStyle(f"|{field}|" if n_components > 1 else field)


# --------------------------------------------------------------------------- series


@dataclass(frozen=True)
class FrameEntry:
    """One ``<DataSet>`` of a PVD collection: its time and the absolute file path."""

    time: float
    path: Path


def read_collection(pvd_path: Path) -> list[FrameEntry]:
    """Parse a ParaView ``.pvd`` collection into frames sorted by time."""
    try:
        root = ElementTree.parse(pvd_path).getroot()
    except (OSError, ElementTree.ParseError) as error:
        raise RenderError([f"cannot read {pvd_path}: {error}"]) from None
    entries = []
    for dataset in root.iter("DataSet"):
        file_name = dataset.get("file")
        if not file_name:
            raise RenderError([f"{pvd_path}: a <DataSet> has no 'file' attribute"])
        try:
            time = float(dataset.get("timestep", "0"))
        except ValueError:
            raise RenderError([f"{pvd_path}: bad timestep {dataset.get('timestep')!r} for {file_name}"]) from None
        entries.append(FrameEntry(time, pvd_path.parent / file_name))
    if not entries:
        raise RenderError([f"{pvd_path} lists no frames"])
    return sorted(entries, key=lambda entry: entry.time)


def resolve_frame_index(frame: int | str, n_frames: int) -> int:
    """Turn ``frame`` ("last", an int or an int-like string; negative counts from the end)
    into an index in ``range(n_frames)``."""
    valid = f"valid frames are 0..{n_frames - 1} (or -{n_frames}..-1, or 'last')"
    if isinstance(frame, str):
        text = frame.strip().lower()
        if text == "last":
            return n_frames - 1
        try:
            frame = int(text)
        except ValueError:
            raise RenderError([f"frame must be an integer or 'last', not {frame!r}; {valid}"]) from None
    if not -n_frames <= frame < n_frames:
        raise RenderError([f"frame {frame} is out of range: the run has {n_frames} frame(s); {valid}"])
    return frame % n_frames


def read_frame_mesh(path: Path):
    """Read one ``.vtu`` file with pyvista; an empty or broken file is a RenderError."""
    import pyvista as pv

    if not path.is_file():
        raise RenderError([f"frame file {path} does not exist"])
    try:
        mesh = pv.read(path)
    except Exception as error:  # readers raise many kinds of errors
        raise RenderError([f"cannot read frame file {path}: {error}"]) from None
    if mesh.n_cells == 0 or mesh.n_points == 0:
        raise RenderError([f"frame file {path} is empty or unreadable"])
    return mesh


# --------------------------------------------------------------------------- fields


def renderable_fields(mesh) -> dict[str, tuple[str, int]]:
    """Map field name -> (association "cell"/"point", number of components) for every
    scalar (1 component) or vector (2-3 components) array of the mesh."""
    fields: dict[str, tuple[str, int]] = {}
    for association, arrays in (("point", mesh.point_data), ("cell", mesh.cell_data)):
        for name in arrays.keys():
            values = np.asarray(arrays[name])
            n_components = 1 if values.ndim == 1 else values.shape[1]
            if n_components <= 3 and np.issubdtype(values.dtype, np.number):
                fields[name] = (association, n_components)  # cell data wins a name clash
    return dict(sorted(fields.items()))


def field_values(mesh, field: str) -> tuple[np.ndarray, str, FieldStyle]:
    """Values to colour by (scaled for display; vectors as magnitude), their
    association ("cell" or "point") and the field's style."""
    name = field.strip("|")  # accept "|displacement|" as well as "displacement"
    fields = renderable_fields(mesh)
    if name not in fields:
        raise RenderError([_unknown_field_message(mesh, name, fields)])
    association, n_components = fields[name]
    arrays = mesh.cell_data if association == "cell" else mesh.point_data
    values = np.asarray(arrays[name], dtype=float)
    if n_components > 1:
        values = np.linalg.norm(values, axis=1)
    style = field_style(name, n_components)
    return values * style.scale, association, style


def _unknown_field_message(mesh, name: str, fields: dict[str, tuple[str, int]]) -> str:
    available = ", ".join(
        f"{field} (magnitude)" if n_components > 1 else field for field, (_, n_components) in fields.items()
    )
    if name in mesh.cell_data or name in mesh.point_data:
        components = [field for field in TENSOR_COMPONENTS if field in fields] or list(fields)
        return (
            f"field '{name}' is a tensor and cannot be rendered directly; "
            f"render one of its components or invariants instead: {', '.join(components)}"
        )
    return f"unknown field '{name}'; available fields: {available or '(none)'}"


def color_limits(values: np.ndarray, signed: bool) -> tuple[float, float]:
    """Colour range of the finite values; symmetric about zero for signed fields,
    never of zero width."""
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return (0.0, 1.0)
    low, high = float(finite.min()), float(finite.max())
    if signed:
        bound = max(abs(low), abs(high))
        low, high = -bound, bound
    if high - low <= 1e-12 * max(abs(low), abs(high), 1e-300):
        pad = 0.01 * abs(high) if high != 0 else 1.0
        low, high = low - pad, high + pad
    return (low, high)


def format_time(time: float, frame_times: Sequence[float]) -> str:
    """Time with at least 4 decimals, more if needed to tell frames apart, the same
    format for every frame of a series (e.g. 0.06 s -> "0.0600")."""
    spacings = np.diff(np.unique(np.asarray(frame_times, dtype=float)))
    spacing = float(spacings.min()) if spacings.size else abs(time)
    if spacing <= 0 or not math.isfinite(spacing):
        return f"{time:.4f}"
    decimals = max(4, 1 - math.floor(math.log10(spacing)))
    if decimals > 7:
        return f"{time:.3e}"
    return f"{time:.{decimals}f}"


def default_output_path(run_dir: Path, field: str, frame_index: int) -> Path:
    safe_field = "".join(char if char.isalnum() or char in "-_" else "_" for char in field.strip("|"))
    return run_dir / f"{safe_field}_{frame_index:04d}.png"


# --------------------------------------------------------------------------- drawing


def render_frame(
    run_dir: str | Path,
    field: str = "von_mises",
    frame: int | str = "last",
    out: str | Path | None = None,
    window_size: tuple[int, int] = (1600, 600),
    show_edges: bool | None = None,
) -> Path:
    """Render ``field`` of one frame of ``run_dir`` to a PNG and return its path.

    ``frame`` is an index into the frames of ``series.pvd`` (negative counts from
    the end) or "last".  ``out`` defaults to ``run_dir/<field>_<frame:04d>.png``.
    ``show_edges`` defaults to drawing element edges for meshes of at most
    :data:`EDGE_CELL_LIMIT` cells.  Raises :class:`RenderError` on any user error.
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RenderError([f"run directory {run_dir} does not exist"])
    series_path = run_dir / "series.pvd"
    if not series_path.is_file():
        raise RenderError([f"{run_dir} has no series.pvd; is it a run directory written by 'fragdem run'?"])
    frames = read_collection(series_path)
    frame_index = resolve_frame_index(frame, len(frames))
    out_path = Path(out) if out is not None else default_output_path(run_dir, field, frame_index)
    if out_path.suffix == "":
        out_path = out_path.with_suffix(".png")
    if out_path.suffix.lower() != ".png":
        raise RenderError([f"output file {out_path} must end in .png"])

    import pyvista as pv

    entry = frames[frame_index]
    with _quiet_vtk():
        mesh = read_frame_mesh(entry.path)
        values, association, style = field_values(mesh, field)
        indenter = _read_matching_indenter(run_dir, entry.time, frame_index, len(frames))
        try:
            cracks = _read_matching_series(run_dir / "cracks.pvd", entry.time, frame_index, len(frames))
        except RenderError:
            cracks = None   # a frame without cracks holds no cells: nothing to draw
        if show_edges is None:
            show_edges = mesh.n_cells <= EDGE_CELL_LIMIT
        time_text = format_time(entry.time, [each.time for each in frames])
        title = f"{style.label} at t = {time_text} s"
        if style.categorical and field == "fragment":
            title = f"{len(np.unique(values))} fragments at t = {time_text} s"

        out_path.parent.mkdir(parents=True, exist_ok=True)
        plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
        try:
            with _plain_text_rendering():
                _draw(plotter, mesh, values, association, style, indenter, show_edges, title, cracks)
                _fit_camera(plotter, mesh.bounds, window_size)
                with replacing(out_path, suffix=".tmp.png") as tmp:   # never through a link at out_path
                    plotter.screenshot(str(tmp))
        finally:
            plotter.close()
    return out_path


@contextmanager
def _quiet_vtk():
    """Silence VTK warnings (e.g. "bad X server connection" under EGL) for a while."""
    from vtkmodules.vtkCommonCore import vtkObject

    warnings_were_shown = vtkObject.GetGlobalWarningDisplay()
    vtkObject.GlobalWarningDisplayOff()
    try:
        yield
    finally:
        vtkObject.SetGlobalWarningDisplay(warnings_were_shown)


@contextmanager
def _plain_text_rendering():
    """Render text with FreeType only: VTK otherwise hands strings containing '|'
    (as in "|displacement|") to matplotlib's MathText, which treats '|' as a column break."""
    from vtkmodules.vtkRenderingCore import vtkTextRenderer

    text_renderer = vtkTextRenderer.GetInstance()  # exists once a Plotter is made
    if text_renderer is None:
        yield
        return
    previous_backend = text_renderer.GetDefaultBackend()
    text_renderer.SetDefaultBackend(vtkTextRenderer.FreeType)
    try:
        yield
    finally:
        text_renderer.SetDefaultBackend(previous_backend)


def _font_file() -> str | None:
    """DejaVu Sans shipped with matplotlib (a pyvista dependency): VTK's built-in
    Arial draws '[' and ']' so that they look like parentheses."""
    try:
        import matplotlib
    except ImportError:
        return None
    path = Path(matplotlib.get_data_path()) / "fonts" / "ttf" / "DejaVuSans.ttf"
    return str(path) if path.is_file() else None


def _use_font(text_property, font_file: str | None) -> None:
    if font_file is not None:
        text_property.SetFontFamilyAsString("File")
        text_property.SetFontFile(font_file)


CATEGORY_COLOURS = 20
"""Colours of the qualitative map used for fragment ids."""
CATEGORY_STRIDE = 7
"""Consecutive ids (usually neighbours: ids follow the lowest element id) are spread over the
map by this stride, coprime with CATEGORY_COLOURS."""
CRACK_COLOR = "black"


def _draw_categories(plotter, mesh, values, association) -> None:
    categories = (np.rint(values).astype(np.int64) * CATEGORY_STRIDE) % CATEGORY_COLOURS
    plotter.add_mesh(mesh, scalars=categories.astype(float), preference=association, cmap="tab20",
                     clim=(-0.5, CATEGORY_COLOURS - 0.5), n_colors=CATEGORY_COLOURS, lighting=False,
                     show_scalar_bar=False)


def _draw(plotter, mesh, values, association, style, indenter, show_edges, title, cracks=None) -> None:
    """Add the coloured mesh, colour bar, indenter, cracks and title to ``plotter``."""
    plotter.set_background("white")
    lift = 1e-3 * _diagonal(mesh.bounds)
    if cracks is not None and cracks.n_cells > 0:
        plotter.add_mesh(cracks.translate((0.0, 0.0, 0.5 * lift), inplace=False), color=CRACK_COLOR,
                         line_width=1.5, lighting=False, show_scalar_bar=False)
    if style.categorical:
        _draw_categories(plotter, mesh, values, association)
        if indenter is not None:
            plotter.add_mesh(indenter.translate((0.0, 0.0, lift), inplace=False), color=INDENTER_COLOR,
                             lighting=False, show_scalar_bar=False)
        _use_font(plotter.add_text(title, position="upper_edge", font_size=14, color="black").GetTextProperty(),
                  _font_file())
        return
    plotter.add_mesh(
        mesh,
        scalars=values,
        preference=association,
        cmap=style.cmap,
        clim=color_limits(values, style.signed),
        show_edges=show_edges,
        edge_color=EDGE_COLOR,
        line_width=0.5,
        lighting=False,  # flat 2-D colours, exactly those of the colour bar
        scalar_bar_args=dict(
            title=style.bar_title,
            vertical=False,
            position_x=0.25,
            position_y=0.03,
            width=0.5,
            height=0.17,
            n_labels=5,
            fmt="%.3g",
            color="black",
            title_font_size=22,
            label_font_size=18,
        ),
    )
    if indenter is not None:
        # Lift it slightly towards the camera so it is drawn over the mesh.
        lifted = indenter.translate((0.0, 0.0, 1e-3 * _diagonal(mesh.bounds)), inplace=False)
        plotter.add_mesh(lifted, color=INDENTER_COLOR, lighting=False, show_scalar_bar=False)
    title_actor = plotter.add_text(title, position="upper_edge", font_size=14, color="black")
    font_file = _font_file()
    _use_font(title_actor.GetTextProperty(), font_file)
    scalar_bar = plotter.scalar_bars[style.bar_title]
    _use_font(scalar_bar.GetTitleTextProperty(), font_file)
    _use_font(scalar_bar.GetLabelTextProperty(), font_file)
    scalar_bar.SetTextPositionToPrecedeScalarBar()  # labels and title below the bar, apart


def _fit_camera(plotter, bounds, window_size) -> None:
    """Look down -z in parallel projection so the mesh fills the band between the
    title and the colour bar, with a small margin at the sides."""
    x_min, x_max, y_min, y_max = bounds[:4]
    width_px, height_px = window_size
    aspect = width_px / height_px
    mesh_width = max(x_max - x_min, 1e-12)
    mesh_height = max(y_max - y_min, 1e-12)
    band = 1.0 - TITLE_BAND - COLORBAR_BAND
    # World height visible in the whole window, large enough for both directions to fit.
    view_height = max(mesh_height / (0.95 * band), mesh_width / ((1.0 - 2 * SIDE_MARGIN) * aspect))
    band_centre = COLORBAR_BAND + band / 2  # window fraction where the mesh centre goes
    centre_x = (x_min + x_max) / 2
    centre_y = (y_min + y_max) / 2 - (band_centre - 0.5) * view_height
    distance = 10.0 * max(mesh_width, mesh_height)
    camera = plotter.camera
    camera.parallel_projection = True
    camera.focal_point = (centre_x, centre_y, 0.0)
    camera.position = (centre_x, centre_y, distance)
    camera.up = (0.0, 1.0, 0.0)
    camera.parallel_scale = view_height / 2
    plotter.renderer.ResetCameraClippingRange()


def _read_matching_indenter(run_dir: Path, time: float, frame_index: int, n_frames: int):
    """The indenter polygon of the frame, or None if there is none."""
    return _read_matching_series(run_dir / "indenter.pvd", time, frame_index, n_frames)


def _read_matching_series(pvd_path: Path, time: float, frame_index: int, n_frames: int):
    """The dataset of a companion series (indenter, cracks) for this frame: same index if it
    has as many frames as the series, otherwise the one closest in time; None if absent."""
    if not pvd_path.is_file():
        return None
    entries = read_collection(pvd_path)
    if len(entries) == n_frames:
        entry = entries[frame_index]
    else:
        entry = min(entries, key=lambda each: abs(each.time - time))
    return read_frame_mesh(entry.path)


def _diagonal(bounds) -> float:
    x_min, x_max, y_min, y_max = bounds[:4]
    return math.hypot(x_max - x_min, y_max - y_min) or 1.0
