"""Off-screen rendering of a run directory's frames (pyvista, no display needed).

:func:`render_frame` draws one frame to a PNG: the mesh coloured by one field (a colour bar
for values, a legend naming the classes of a categorical field), the time, the indenter in
dark grey and the cracks; :func:`animate_run` draws every frame into a GIF or an MP4. Every
problem the user can cause (missing directory, bad frame index, unknown field, a log scale of
non-positive values, unreadable file) is a :class:`RenderError` carrying readable messages,
never a traceback.

- ``series``: the PVD collections and frame files of a run directory;
- ``fields``: what a frame can be coloured by and the user's view options;
- ``draw``: the picture of one frame (layout, camera, colour bar, legend);
- ``files``: the PNG and the animations.

pyvista is imported inside the functions that draw, so importing this package (and running
``fragdem --help``) stays fast.
"""

from fragdem.render.draw import EDGE_CELL_LIMIT, View, window_for
from fragdem.render.fields import (CRACK_MODE_FIELD, FIELD_STYLES, FieldStyle, color_limits, field_style,
                                   field_values, parse_bounds, parse_clim, parse_size, renderable_fields)
from fragdem.render.files import ANIMATION_FORMATS, animate_run, default_output_path, render_frame
from fragdem.render.series import (FrameEntry, RenderError, format_time, read_collection, read_frame_mesh,
                                   resolve_frame_index, run_frames)

__all__ = ["ANIMATION_FORMATS", "CRACK_MODE_FIELD", "EDGE_CELL_LIMIT", "FIELD_STYLES", "FieldStyle", "FrameEntry",
           "RenderError", "View", "animate_run", "color_limits", "default_output_path", "field_style",
           "field_values", "format_time", "parse_bounds", "parse_clim", "parse_size", "read_collection",
           "read_frame_mesh", "render_frame", "renderable_fields", "resolve_frame_index", "run_frames",
           "window_for"]
