"""``fragdem render``: one frame to a PNG, or every frame to an animated GIF or an MP4.

An animation keeps one colour range and one window over its frames (the range of the field
over every frame, or ``--clim``; the window fitted to the extent the mesh reaches over the
run, or ``--bounds``), so its frames compare. GIFs are written with imageio (the extra
``fragdem[video]``), MP4s through imageio-ffmpeg too (the same extra, which ships an ffmpeg).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from fragdem.output.files import replacing
from fragdem.render.draw import View, draw_image, read_scene, title_of, window_for
from fragdem.render.fields import CRACK_MODE_FIELD, check_log
from fragdem.render.series import RenderError, format_time, resolve_frame_index, run_frames

ANIMATION_FORMATS = (".gif", ".mp4")
FRAMES_PER_SECOND = 5
"""Frames per second of an animation (a run's 60 frames: 12 s)."""
VIDEO_EXTRA = "pip install 'fragdem[video]'"


def default_output_path(run_dir: Path, field: str, frame_index: int) -> Path:
    safe_field = "".join(char if char.isalnum() or char in "-_" else "_" for char in field.strip("|"))
    return run_dir / f"{safe_field}_{frame_index:04d}.png"


def _write_png(path: Path, image: np.ndarray) -> None:
    import matplotlib.image

    with replacing(path, suffix=".tmp.png") as tmp:   # never through a link at path
        matplotlib.image.imsave(tmp, np.ascontiguousarray(image))


def render_frame(
    run_dir: str | Path,
    field: str = "von_mises",
    frame: int | str = "last",
    out: str | Path | None = None,
    window_size: tuple[int, int] | None = None,
    show_edges: bool | None = None,
    bounds: tuple[float, float, float, float] | None = None,
    clim: tuple[float, float] | None = None,
    log: bool = False,
) -> Path:
    """Render ``field`` of one frame of ``run_dir`` to a PNG and return its path.

    ``frame`` is an index into the frames of ``series.pvd`` (negative counts from the end)
    or "last". ``out`` defaults to ``run_dir/<field>_<frame:04d>.png``. ``window_size``:
    (width, height) pixels, default fitted to the view (fragdem.render.draw.window_for).
    ``bounds`` (xmin, xmax, ymin, ymax) [m] zooms; ``clim`` (lo, hi) in the field's display
    unit; ``log`` a log colour scale. Raises :class:`RenderError` on any user error."""
    run_dir = Path(run_dir)
    frames = run_frames(run_dir)
    frame_index = resolve_frame_index(frame, len(frames))
    out_path = Path(out) if out is not None else default_output_path(run_dir, field, frame_index)
    if out_path.suffix == "":
        out_path = out_path.with_suffix(".png")
    if out_path.suffix.lower() != ".png":
        hint = " (an animation: --animate FILE.gif or FILE.mp4)" if out_path.suffix.lower() in ANIMATION_FORMATS else ""
        raise RenderError([f"output file {out_path} must end in .png{hint}"])
    view = View(field=field, bounds=bounds, clim=clim, log=log, size=window_size, show_edges=show_edges)
    scene = read_scene(run_dir, frames, frame_index, view)
    title = title_of(scene, view, format_time(frames[frame_index].time, [each.time for each in frames]))
    image = draw_image(scene, view, title, window_for(scene.extent, view.size))
    out_path.parent.mkdir(parents=True, exist_ok=True)
    _write_png(out_path, image)
    return out_path


def _writer(path: Path):
    """imageio for ``path``'s format; RenderError naming the extra if it is missing."""
    try:
        import imageio.v2 as imageio
    except ImportError:
        raise RenderError([f"--animate {path.name}: writing animations needs imageio; install the extra: "
                           f"{VIDEO_EXTRA}"]) from None
    if path.suffix.lower() == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401  (the ffmpeg that imageio's FFMPEG format runs)
        except ImportError:
            raise RenderError([f"--animate {path.name}: MP4 needs imageio-ffmpeg; install the extra: {VIDEO_EXTRA} "
                               f"(or write a GIF: --animate {path.with_suffix('.gif').name})"]) from None
    return imageio


def animate_run(run_dir: str | Path, out: str | Path, field: str = "von_mises", window_size=None,
                show_edges: bool | None = None, bounds=None, clim=None, log: bool = False,
                fps: int = FRAMES_PER_SECOND) -> Path:
    """Every frame of ``run_dir`` in one animation ``out`` (.gif or .mp4), at ``fps`` frames
    per second; the other arguments as for :func:`render_frame`. Returns the path."""
    run_dir, out_path = Path(run_dir), Path(out)
    if out_path.suffix.lower() not in ANIMATION_FORMATS:
        raise RenderError([f"--animate {out_path}: the file must end in .gif or .mp4"])
    imageio = _writer(out_path)
    frames = run_frames(run_dir)
    view = View(field=field, bounds=bounds, clim=clim, log=log, size=window_size, show_edges=show_edges)
    # a first pass over the frames: one colour range and one window for all of them
    scenes_extent, low, high = None, np.inf, -np.inf
    for index in range(len(frames)):
        scene = read_scene(run_dir, frames, index, view)
        if log:
            check_log(scene.values, scene.style, field, clim)
        finite = scene.values[np.isfinite(scene.values)]
        if finite.size:
            low, high = min(low, float(finite.min())), max(high, float(finite.max()))
        e = scene.extent
        scenes_extent = e if scenes_extent is None else (min(scenes_extent[0], e[0]), max(scenes_extent[1], e[1]),
                                                         min(scenes_extent[2], e[2]), max(scenes_extent[3], e[3]))
    style = scene.style
    shared_clim = None
    if clim is None and not style.categorical and field != CRACK_MODE_FIELD and low < high:
        bound = max(abs(low), abs(high))
        shared_clim = (low, high) if (log or not style.signed) else (-bound, bound)
    extent = tuple(bounds) if bounds is not None else scenes_extent
    window = window_for(extent, view.size)
    if out_path.suffix.lower() == ".mp4":
        window = (window[0] // 2 * 2, window[1] // 2 * 2)     # H.264 needs even sides
    times = [each.time for each in frames]
    images = []
    for index in range(len(frames)):
        scene = read_scene(run_dir, frames, index, view)
        scene.extent = extent
        images.append(draw_image(scene, replace(view, size=window), title_of(scene, view, format_time(
            frames[index].time, times)), window, clim=shared_clim))
    out_path.parent.mkdir(parents=True, exist_ok=True)
    with replacing(out_path, suffix=".tmp" + out_path.suffix.lower()) as tmp:   # never through a link
        if out_path.suffix.lower() == ".gif":
            imageio.mimsave(tmp, images, format="GIF", duration=1000.0 / fps, loop=0)
        else:
            imageio.mimsave(tmp, images, format="FFMPEG", fps=fps, macro_block_size=1, quality=8)
    return out_path
