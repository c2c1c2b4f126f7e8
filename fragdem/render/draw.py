"""Drawing one frame off-screen: the mesh coloured by a field, its colour bar or class legend,
the time, the indenter and the cracks, seen from above in parallel projection.

Layout: a title band at the top and a band for the colour bar (or the legend) at the bottom,
both of fixed pixel heights, the view (the mesh's extent, or ``View.bounds``) filling the
rest with a small margin at the sides. Without ``View.size`` the window takes the view's
aspect (1600 pixels wide, or 1200 high for a tall view), so the picture has no empty bands.
pyvista is imported inside the functions that draw, so importing this module stays fast.
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fragdem.render.fields import (CRACK_MODE_FIELD, FieldStyle, check_log, color_limits, field_values)
from fragdem.render.series import RenderError, quiet_vtk, read_frame_mesh, read_matching_series

EDGE_CELL_LIMIT = 20_000
"""Element edges are drawn by default only for meshes with at most this many cells."""

INDENTER_COLOR = "#404040"
EDGE_COLOR = "#303030"
BACKGROUND_MESH_COLOR = "#e6e6e6"
CRACK_COLOR = "black"

TITLE_PX = 72           # top band kept free for the title
COLORBAR_PX = 144       # bottom band kept free for the colour bar (or the legend) and its labels
SIDE_MARGIN = 0.03      # left and right margin around the view, as a fraction of the width
AUTO_WIDTH, AUTO_MAX_HEIGHT, AUTO_MIN_WIDTH = 1600, 1200, 640
"""The window without View.size: this wide, unless the view is so tall that the window would
pass AUTO_MAX_HEIGHT; then that high, and at least AUTO_MIN_WIDTH wide (for the colour bar)."""
SIZE_STEP = 16
"""Automatic window sides are multiples of this (video encoders need even sides)."""

CATEGORY_COLOURS = 20
"""Colours of the qualitative map used for fragment ids."""
CATEGORY_STRIDE = 7
"""Consecutive ids (usually neighbours: ids follow the lowest element id) are spread over the
map by this stride, coprime with CATEGORY_COLOURS."""


@dataclass(frozen=True)
class View:
    """What to draw and how: the field; ``bounds`` (xmin, xmax, ymin, ymax) [m] to zoom on;
    ``clim`` (lo, hi) colour limits in the field's display unit; ``log`` colour scale;
    ``size`` (width, height) pixels (None: fitted to the view); ``show_edges`` (None: for
    meshes of at most EDGE_CELL_LIMIT cells)."""

    field: str = "von_mises"
    bounds: tuple[float, float, float, float] | None = None
    clim: tuple[float, float] | None = None
    log: bool = False
    size: tuple[int, int] | None = None
    show_edges: bool | None = None


@dataclass
class Scene:
    """One frame read and prepared for drawing."""

    mesh: object
    values: np.ndarray
    association: str
    style: FieldStyle
    indenter: object
    cracks: object
    extent: tuple[float, float, float, float]
    platens: object = None


def _clip(dataset, bounds):
    """The part of ``dataset`` inside ``bounds`` (cells cut at the box), or None if none is."""
    if dataset is None or bounds is None:
        return dataset
    z_low, z_high = dataset.bounds[4] - 1.0, dataset.bounds[5] + 1.0
    clipped = dataset.clip_box((*bounds, z_low, z_high), invert=False)
    return clipped if clipped.n_cells else None


def read_scene(run_dir: Path, frames, frame_index: int, view: View) -> Scene:
    """The frame's mesh (clipped to ``view.bounds``), its values, indenter, platens and cracks."""
    entry = frames[frame_index]
    with quiet_vtk():
        mesh = read_frame_mesh(entry.path)
        indenter = read_matching_series(run_dir / "indenter.pvd", entry.time, frame_index, len(frames))
        platens = read_matching_series(run_dir / "platens.pvd", entry.time, frame_index, len(frames))
        try:
            cracks = read_matching_series(run_dir / "cracks.pvd", entry.time, frame_index, len(frames))
        except RenderError:
            cracks = None   # a frame without cracks holds no cells: nothing to draw
        field_values(mesh, view.field, with_cracks=(run_dir / "cracks.pvd").is_file())   # an unknown field first
        if view.bounds is not None:
            whole = mesh.bounds
            mesh = _clip(mesh, view.bounds)
            if mesh is None:
                raise RenderError([f"--bounds {','.join(f'{b:g}' for b in view.bounds)}: no part of the mesh lies "
                                   f"there (it spans x {whole[0]:.4g}..{whole[1]:.4g} m, y {whole[2]:.4g}.."
                                   f"{whole[3]:.4g} m)"])
            indenter, cracks = _clip(indenter, view.bounds), _clip(cracks, view.bounds)
            platens = _clip(platens, view.bounds)
        values, association, style = field_values(mesh, view.field, with_cracks=(run_dir / "cracks.pvd").is_file())
    if view.bounds is not None:
        extent = tuple(view.bounds)
    else:       # the mesh and the indenter and platens around it
        parts = [mesh.bounds] + [rigid.bounds for rigid in (indenter, platens) if rigid is not None]
        extent = (min(b[0] for b in parts), max(b[1] for b in parts), min(b[2] for b in parts),
                  max(b[3] for b in parts))
    return Scene(mesh, values, association, style, indenter, cracks, extent, platens)


def window_for(extent, size: tuple[int, int] | None) -> tuple[int, int]:
    """The window (width, height) in pixels: ``size``, or fitted to the view's aspect."""
    if size is not None:
        return tuple(size)
    width_m = max(extent[1] - extent[0], 1e-12)
    height_m = max(extent[3] - extent[2], 1e-12)
    bands = TITLE_PX + COLORBAR_PX

    def height_for(width: float) -> float:
        return bands + width * (1.0 - 2 * SIDE_MARGIN) * height_m / width_m / 0.95

    width = float(AUTO_WIDTH)
    if height_for(width) > AUTO_MAX_HEIGHT:
        width = max(AUTO_MIN_WIDTH, (AUTO_MAX_HEIGHT - bands) * 0.95 * width_m / height_m / (1.0 - 2 * SIDE_MARGIN))
    height = min(height_for(width), AUTO_MAX_HEIGHT)

    def step(value: float) -> int:
        return int(SIZE_STEP * math.ceil(value / SIZE_STEP))

    return step(width), step(height)


def title_of(scene: Scene, view: View, time_text: str) -> str:
    style, values = scene.style, scene.values
    if style.categorical and view.field == "fragment":
        return f"{len(np.unique(values))} fragments at t = {time_text} s"
    if style.classes and view.field == CRACK_MODE_FIELD:
        count = 0 if scene.cracks is None else scene.cracks.n_cells
        return f"{style.label} at t = {time_text} s ({count} cracked edges{' shown' if view.bounds else ''})"
    return f"{style.label} at t = {time_text} s"


def draw_image(scene: Scene, view: View, title: str, window: tuple[int, int],
               clim: tuple[float, float] | None = None) -> np.ndarray:
    """The frame drawn off-screen as an (H, W, 3) uint8 array. ``clim``: colour limits to use
    when the view gives none (an animation's, over all its frames)."""
    import pyvista as pv

    limits = view.clim if view.clim is not None else clim
    if view.log:
        check_log(scene.values, scene.style, view.field, limits)
    show_edges = view.show_edges if view.show_edges is not None else scene.mesh.n_cells <= EDGE_CELL_LIMIT
    with quiet_vtk():
        plotter = pv.Plotter(off_screen=True, window_size=list(window))
        try:
            with _plain_text_rendering():
                _draw(plotter, scene, view, show_edges, title, window, limits)
                _fit_camera(plotter, scene.extent, window)
                return np.asarray(plotter.screenshot(return_img=True))[..., :3]
        finally:
            plotter.close()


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


def _class_colours(codes: np.ndarray, classes: dict) -> tuple[np.ndarray, list[str]]:
    """Index of each code's class (in the order of ``classes``) and the class colours; a code
    no class names gets a last, grey colour."""
    order = list(classes)
    index = np.full(codes.shape, len(order), dtype=float)
    for k, code in enumerate(order):
        index[codes == code] = k
    return index, [colour for _, colour in classes.values()] + ["#7f7f7f"]


def _draw_classes(plotter, mesh, codes, association, classes, window) -> None:
    """``mesh`` coloured by class and a legend naming each class with its count."""
    codes = np.rint(codes).astype(np.int64)
    index, colours = _class_colours(codes, classes)
    plotter.add_mesh(mesh, scalars=index, preference=association, cmap=colours, clim=(-0.5, len(colours) - 0.5),
                     n_colors=len(colours), lighting=False, show_scalar_bar=False)
    _legend(plotter, [(f"{name} ({np.count_nonzero(codes == code)})", colour)
                      for code, (name, colour) in classes.items()], window)


def _legend(plotter, entries, window) -> None:
    """The class legend, one class a line, centred in the bottom band."""
    height = 0.85 * COLORBAR_PX / window[1]
    width = min(0.9, 320.0 / window[0])
    legend = plotter.add_legend(labels=[[name, colour] for name, colour in entries], bcolor="white", border=False,
                                size=(width, height), loc="lower center", face="rectangle")
    legend.SetPosition(0.5 - width / 2, 0.08 * COLORBAR_PX / window[1])
    _use_font(legend.GetEntryTextProperty(), _font_file())


def _draw_cracks_by_mode(plotter, scene, classes, lift, window) -> None:
    """The mesh in grey with its cracked edges coloured by mode, and the legend."""
    plotter.add_mesh(scene.mesh, color=BACKGROUND_MESH_COLOR, lighting=False, show_scalar_bar=False)
    cracks = scene.cracks
    modes = (np.asarray(cracks.cell_data["mode"]).astype(np.int64) if cracks is not None and "mode" in cracks.cell_data
             else np.zeros(0, np.int64))
    if cracks is not None and cracks.n_cells:
        index, colours = _class_colours(modes, classes)
        plotter.add_mesh(cracks.translate((0.0, 0.0, 0.5 * lift), inplace=False), scalars=index, preference="cell",
                         cmap=colours, clim=(-0.5, len(colours) - 0.5), n_colors=len(colours), line_width=2.5,
                         lighting=False, show_scalar_bar=False)
    _legend(plotter, [(f"{name} ({np.count_nonzero(modes == code)})", colour)
                      for code, (name, colour) in classes.items()], window)


def _draw(plotter, scene: Scene, view: View, show_edges, title, window, clim) -> None:
    """Add the coloured mesh, colour bar or legend, indenter, cracks and title to ``plotter``."""
    plotter.set_background("white")
    mesh, values, association, style = scene.mesh, scene.values, scene.association, scene.style
    lift = 1e-3 * _diagonal(scene.extent)
    font_file = _font_file()
    if view.field == CRACK_MODE_FIELD:
        _draw_cracks_by_mode(plotter, scene, style.classes, lift, window)
    else:
        if scene.cracks is not None and scene.cracks.n_cells > 0:
            plotter.add_mesh(scene.cracks.translate((0.0, 0.0, 0.5 * lift), inplace=False), color=CRACK_COLOR,
                             line_width=1.5, lighting=False, show_scalar_bar=False)
        if style.classes:
            _draw_classes(plotter, mesh, values, association, style.classes, window)
        elif style.categorical:
            categories = (np.rint(values).astype(np.int64) * CATEGORY_STRIDE) % CATEGORY_COLOURS
            plotter.add_mesh(mesh, scalars=categories.astype(float), preference=association, cmap="tab20",
                             clim=(-0.5, CATEGORY_COLOURS - 0.5), n_colors=CATEGORY_COLOURS, lighting=False,
                             show_scalar_bar=False)
        else:
            _draw_field(plotter, scene, view, show_edges, window, clim, font_file)
    for rigid in (scene.indenter, scene.platens):
        if rigid is not None:
            # lifted slightly towards the camera so it is drawn over the mesh
            plotter.add_mesh(rigid.translate((0.0, 0.0, lift), inplace=False), color=INDENTER_COLOR,
                             lighting=False, show_scalar_bar=False)
    _use_font(plotter.add_text(title, position="upper_edge", font_size=14, color="black").GetTextProperty(),
              font_file)


def _draw_field(plotter, scene: Scene, view: View, show_edges, window, clim, font_file) -> None:
    style = scene.style
    limits = clim if clim is not None else color_limits(scene.values, style.signed, view.log)
    bar_title = style.bar_title + (" (log scale)" if view.log else "")
    height = window[1]
    plotter.add_mesh(
        scene.mesh, scalars=scene.values, preference=scene.association, cmap=style.cmap, clim=limits,
        log_scale=view.log, show_edges=show_edges, edge_color=EDGE_COLOR, line_width=0.5,
        lighting=False,  # flat 2-D colours, exactly those of the colour bar
        scalar_bar_args=dict(title=bar_title, vertical=False, position_x=0.25, position_y=18 / height, width=0.5,
                             height=102 / height, n_labels=5, fmt="%.3g", color="black", title_font_size=22,
                             label_font_size=18),
    )
    scalar_bar = plotter.scalar_bars[bar_title]
    _use_font(scalar_bar.GetTitleTextProperty(), font_file)
    _use_font(scalar_bar.GetLabelTextProperty(), font_file)
    scalar_bar.SetTextPositionToPrecedeScalarBar()  # labels and title below the bar, apart


def _fit_camera(plotter, extent, window_size) -> None:
    """Look down -z in parallel projection so the view fills the band between the title and
    the colour bar, with a small margin at the sides."""
    x_min, x_max, y_min, y_max = extent[:4]
    width_px, height_px = window_size
    aspect = width_px / height_px
    view_width = max(x_max - x_min, 1e-12)
    view_height_m = max(y_max - y_min, 1e-12)
    title_band, bar_band = TITLE_PX / height_px, COLORBAR_PX / height_px
    band = max(1.0 - title_band - bar_band, 0.05)
    # World height visible in the whole window, large enough for both directions to fit.
    view_height = max(view_height_m / (0.95 * band), view_width / ((1.0 - 2 * SIDE_MARGIN) * aspect))
    band_centre = bar_band + band / 2  # window fraction where the view's centre goes
    centre_x = (x_min + x_max) / 2
    centre_y = (y_min + y_max) / 2 - (band_centre - 0.5) * view_height
    distance = 10.0 * max(view_width, view_height_m)
    camera = plotter.camera
    camera.parallel_projection = True
    camera.focal_point = (centre_x, centre_y, 0.0)
    camera.position = (centre_x, centre_y, distance)
    camera.up = (0.0, 1.0, 0.0)
    camera.parallel_scale = view_height / 2
    plotter.renderer.ResetCameraClippingRange()


def _diagonal(extent) -> float:
    x_min, x_max, y_min, y_max = extent[:4]
    return math.hypot(x_max - x_min, y_max - y_min) or 1.0
