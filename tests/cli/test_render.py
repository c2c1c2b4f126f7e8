"""`fragdem render` on a synthetic run directory written here with meshio."""

from __future__ import annotations

from pathlib import Path

import meshio
import numpy as np
import pytest
from typer.testing import CliRunner

from fragdem.cli import app
from fragdem.output.vtu import time_field_data, write_vtu
from fragdem.render.draw import COLORBAR_PX, TITLE_PX
from fragdem.render import RenderError, format_time, render_frame, resolve_frame_index

runner = CliRunner()


def _invoke(*args: str):
    """Run the CLI; returns (exit code, output with rich's line wrapping undone)."""
    result = runner.invoke(app, list(args))
    return result.exit_code, result.output.replace("\n", "")

LENGTH, THICKNESS = 10.0, 2.0
N_FRAMES = 3
FRAME_TIMES = [0.0, 0.03, 0.06]


def _layer(nx: int = 40, ny: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Points (z = 0) and counter-clockwise triangles of a LENGTH x THICKNESS layer."""
    xs, ys = np.meshgrid(np.linspace(0, LENGTH, nx + 1), np.linspace(0, THICKNESS, ny + 1))
    points = np.column_stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)])
    triangles = []
    for j in range(ny):
        for i in range(nx):
            a = j * (nx + 1) + i
            b, c, d = a + 1, a + nx + 2, a + nx + 1
            triangles += [[a, b, c], [a, c, d]]
    return points, np.array(triangles)


def _pvd(path: Path, files: list[str]) -> None:
    datasets = "\n".join(
        f'    <DataSet timestep="{time}" group="" part="0" file="{file}"/>' for time, file in zip(FRAME_TIMES, files)
    )
    path.write_text(
        f'<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n'
        f"{datasets}\n  </Collection>\n</VTKFile>\n"
    )


def write_run_dir(run_dir: Path, indenter: bool = True, cracks: bool = False, lift: float = 0.0,
                  legacy: bool = False) -> Path:
    """A run directory as `fragdem run` writes it (docs/contracts.md, "Output"): frames with
    their points at the reference positions, the point data ``displacement`` and the field
    data flag saying so. ``cracks``: with a cracks series (edges along the top row,
    alternately in tension and in shear) and element states. ``lift``: the frames' right end
    raised by this much more [m] (a displacement growing linearly along the layer).
    ``legacy``: frames as earlier versions wrote them, their points at the current positions
    (reference + displacement), without the flag."""
    (run_dir / "frames").mkdir(parents=True)
    points, triangles = _layer()
    centroids = points[triangles].mean(axis=1)
    frame_files, displacements = [], []
    for index, time in enumerate(FRAME_TIMES):
        load = time / FRAME_TIMES[-1]
        distance = np.hypot(centroids[:, 0] - LENGTH / 2, centroids[:, 1] - THICKNESS)
        stress_yy = -50e6 * load * np.exp(-distance)
        stress_xx = 0.3 * stress_yy
        stress_xy = 5e6 * load * np.sin(centroids[:, 0])
        stress = np.zeros((len(triangles), 9))
        stress[:, 0], stress[:, 4], stress[:, 8] = stress_xx, stress_yy, 0.25 * (stress_xx + stress_yy)
        stress[:, 1] = stress[:, 3] = stress_xy
        centre, radius = (stress_xx + stress_yy) / 2, np.hypot((stress_xx - stress_yy) / 2, stress_xy)
        displacement = np.zeros_like(points)
        displacement[:, 1] = -1e-3 * load * np.exp(-np.abs(points[:, 0] - LENGTH / 2)) * points[:, 1] / THICKNESS
        displacement[:, 1] += lift * points[:, 0] / LENGTH
        displacements.append(displacement)
        cell_data = {
            "stress": stress,
            "stress_xx": stress_xx,
            "stress_yy": stress_yy,
            "stress_zz": stress[:, 8],
            "stress_xy": stress_xy,
            "s_max": centre + radius,
            "s_min": centre - radius,
            "von_mises": np.sqrt(3.0) * radius + np.abs(centre) * 0.1,
            "state": (np.arange(len(triangles)) % 4).astype(np.int8),
        }
        frame_file = f"frames/frame_{index:04d}.vtu"
        point_data = {"displacement": displacement, "velocity": displacement / 0.01}
        if legacy:
            blocks = {name: [values] for name, values in cell_data.items()}
            meshio.write(run_dir / frame_file, meshio.Mesh(points + displacement, [("triangle", triangles)],
                                                           point_data=point_data, cell_data=blocks))
        else:
            write_vtu(run_dir / frame_file, points, [("triangle", triangles)], point_data, cell_data,
                      time_field_data(time))
        frame_files.append(frame_file)
    _pvd(run_dir / "series.pvd", frame_files)
    if cracks:
        (run_dir / "cracks").mkdir()
        top = np.flatnonzero(np.isclose(points[:, 1], THICKNESS))
        lines = np.column_stack([top[:-1], top[1:]])
        crack_files = []
        for index in range(N_FRAMES):
            crack_file = f"cracks/cracks_{index:04d}.vtu"
            modes = 1 + np.arange(len(lines)) % 2
            if legacy:
                meshio.write(run_dir / crack_file, meshio.Mesh(points + displacements[index], [("line", lines)],
                                                               cell_data={"mode": [modes]}))
            else:
                write_vtu(run_dir / crack_file, points, [("line", lines)], {"displacement": displacements[index]},
                          cell_data={"mode": modes}, field_data=time_field_data(FRAME_TIMES[index]))
            crack_files.append(crack_file)
        _pvd(run_dir / "cracks.pvd", crack_files)

    if indenter:
        (run_dir / "indenter").mkdir()
        indenter_files = []
        for index, time in enumerate(FRAME_TIMES):
            bottom = THICKNESS - 0.05 * time / FRAME_TIMES[-1]
            corners = np.array(
                [[4.5, bottom, 0.0], [5.5, bottom, 0.0], [5.5, bottom + 0.5, 0.0], [4.5, bottom + 0.5, 0.0]]
            )
            indenter_file = f"indenter/indenter_{index:04d}.vtu"
            meshio.write(run_dir / indenter_file, meshio.Mesh(corners, [("polygon", np.array([[0, 1, 2, 3]]))]))
            indenter_files.append(indenter_file)
        _pvd(run_dir / "indenter.pvd", indenter_files)
    return run_dir


@pytest.fixture
def run_dir(tmp_path: Path) -> Path:
    return write_run_dir(tmp_path / "run")


def _read_png(path: Path) -> np.ndarray:
    import matplotlib.image

    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    return matplotlib.image.imread(path)


def _distinct_colours(image: np.ndarray) -> int:
    rgb = (image[..., :3] * 255).round().astype(np.uint8).reshape(-1, 3)
    return len(np.unique(rgb, axis=0))


def _content_box(image: np.ndarray) -> tuple[int, int, int, int]:
    """First and last row and column holding anything but the white background."""
    drawn = np.any(image[..., :3] < 0.98, axis=2)
    rows, columns = np.flatnonzero(drawn.any(axis=1)), np.flatnonzero(drawn.any(axis=0))
    return rows[0], rows[-1], columns[0], columns[-1]


def test_render_von_mises_last_frame(run_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "fig.png"
    code, output = _invoke("render", str(run_dir), "--field", "von_mises", "--frame", "last", "--out", str(out))
    assert code == 0, output
    assert out.is_file() and "fig.png" in output
    image = _read_png(out)[..., :3]
    # 1600 wide and as high as the 10 m x 2.5 m view (layer and indenter) needs: no empty band
    height, width = image.shape[:2]
    assert width == 1600 and 560 <= height <= 640 and height % 16 == 0
    top, bottom, left, right = _content_box(image)
    assert top < 0.03 * height and bottom > 0.85 * height
    assert left < 0.04 * width and right > 0.96 * width
    assert _distinct_colours(image) > 50
    assert np.allclose(image[5, 5], 1.0)  # white background
    # The layer (5:1) spans nearly the full width through the middle of the picture.
    middle_row = image[image.shape[0] // 2]
    assert np.mean(np.any(middle_row < 0.95, axis=1)) > 0.9
    # The dark grey indenter is drawn.
    assert np.any(np.all(np.abs(image - 0x40 / 255) < 0.02, axis=2))


def test_render_draws_the_deformed_body(tmp_path: Path) -> None:
    """A frame whose right end is lifted by twice the layer's thickness: drawn as a frame of an
    earlier version holding the deformed points themselves is drawn, pixel for pixel, and not
    as the reference positions alone would be (a layer 2 m thick: a picture far less high)."""
    lift = 2 * THICKNESS
    deformed = render_frame(write_run_dir(tmp_path / "new", cracks=True, lift=lift), field="von_mises",
                            out=tmp_path / "new.png")
    as_written = render_frame(write_run_dir(tmp_path / "old", cracks=True, lift=lift, legacy=True),
                              field="von_mises", out=tmp_path / "old.png")
    undeformed = render_frame(write_run_dir(tmp_path / "flat", cracks=True, legacy=True), field="von_mises",
                              out=tmp_path / "flat.png")
    image, reference, flat = (_read_png(path)[..., :3] for path in (deformed, as_written, undeformed))
    assert np.array_equal(image, reference)
    # the view spans x 0..10 m and y 0..6 m (the lifted end), not 0..2.5 m: in the automatic
    # window, 1600 wide, the view (between the title and colour bar bands) is 2.4 times as high
    bands = TITLE_PX + COLORBAR_PX
    assert image.shape[1] == flat.shape[1] == 1600
    assert image.shape[0] - bands == pytest.approx(2.4 * (flat.shape[0] - bands), abs=16)   # sides round to 16 px
    # a fifth of the way down the view (y about 4.8 m): the lifted right end (x about 9.5 m,
    # the layer between y = 3.8 and 5.8 m) is drawn there, the left end (0.2 to 2.2 m) is not
    row = TITLE_PX + int(0.2 * (image.shape[0] - bands))
    right_end = image[row - 5:row + 5, int(0.95 * 1600) - 5:int(0.95 * 1600) + 5]
    left_end = image[row - 5:row + 5, int(0.05 * 1600) - 5:int(0.05 * 1600) + 5]
    assert np.all(np.any(right_end < 0.95, axis=2)) and np.all(left_end > 0.98)


def test_render_vector_field_with_default_output(run_dir: Path) -> None:
    code, output = _invoke("render", str(run_dir), "--field", "displacement", "--frame", "1")
    assert code == 0, output
    out = run_dir / "displacement_0001.png"
    assert out.is_file()
    assert _distinct_colours(_read_png(out)) > 20


def test_render_without_indenter_and_custom_size(tmp_path: Path) -> None:
    run = write_run_dir(tmp_path / "plain", indenter=False)
    path = render_frame(run, field="s_max", frame=-3, out=tmp_path / "small.png", window_size=(800, 400))
    assert path == tmp_path / "small.png"
    assert _read_png(path).shape[:2] == (400, 800)


def test_unknown_field_lists_available_names(run_dir: Path, tmp_path: Path) -> None:
    code, output = _invoke("render", str(run_dir), "--field", "damage", "--out", str(tmp_path / "x.png"))
    assert code == 1
    assert "unknown field 'damage'" in output
    for name in ("von_mises", "stress_xx", "s_min", "displacement", "velocity"):
        assert name in output
    assert "reference_position" not in output    # where the points were, not a field to colour by
    assert not (tmp_path / "x.png").exists()


def test_tensor_field_suggests_components(run_dir: Path) -> None:
    with pytest.raises(RenderError) as caught:
        render_frame(run_dir, field="stress")
    assert "tensor" in caught.value.errors[0] and "stress_xx" in caught.value.errors[0]


@pytest.mark.parametrize("frame", ["3", "-4", "first"])
def test_frame_out_of_range(run_dir: Path, frame: str) -> None:
    code, output = _invoke("render", str(run_dir), "--frame", frame)
    assert code == 1
    assert "0..2" in output


def test_missing_run_dir(tmp_path: Path) -> None:
    code, output = _invoke("render", str(tmp_path / "nowhere"))
    assert code == 1
    assert "does not exist" in output and "Traceback" not in output


def test_missing_series_and_broken_frame(tmp_path: Path) -> None:
    empty = tmp_path / "empty"
    empty.mkdir()
    code, output = _invoke("render", str(empty))
    assert code == 1 and "series.pvd" in output

    run = write_run_dir(tmp_path / "broken", indenter=False)
    frame_file = run / "frames" / "frame_0002.vtu"
    frame_file.write_text("not a vtu file")
    code, output = _invoke("render", str(run))
    assert code == 1 and "frame_0002.vtu" in output
    frame_file.unlink()
    code, output = _invoke("render", str(run))
    assert code == 1 and "does not exist" in output


def test_frame_index_and_time_format() -> None:
    assert resolve_frame_index("last", 5) == 4
    assert resolve_frame_index(-2, 5) == 3
    assert resolve_frame_index("0", 5) == 0
    assert format_time(0.06, [0.0, 0.003, 0.06]) == "0.0600"
    assert format_time(0.0, [0.0]) == "0.0000"
    assert format_time(2e-5, [0.0, 1e-5, 2e-5]) == "0.000020"


# --- view options, legends and animations ---------------------------------------------------


def _colour_pixels(image: np.ndarray, hex_colour: str) -> int:
    target = np.array([int(hex_colour[k:k + 2], 16) for k in (1, 3, 5)])
    rgb = (image[..., :3] * 255).round()
    return int(np.count_nonzero(np.all(np.abs(rgb - target) <= 2, axis=2)))


def test_size_sets_the_image_size(run_dir: Path, tmp_path: Path) -> None:
    code, output = _invoke("render", str(run_dir), "--size", "900x500", "--out", str(tmp_path / "s.png"))
    assert code == 0, output
    assert _read_png(tmp_path / "s.png").shape[:2] == (500, 900)
    for bad in ("900", "900x0", "axb", "100000x500"):
        code, output = _invoke("render", str(run_dir), "--size", bad, "--out", str(tmp_path / "bad.png"))
        assert code == 1 and "--size" in output and "WIDTHxHEIGHT" in output, output
    assert not (tmp_path / "bad.png").exists()


def test_a_zoomed_render_differs_from_the_full_one(run_dir: Path, tmp_path: Path) -> None:
    full, zoom = tmp_path / "full.png", tmp_path / "zoom.png"
    assert _invoke("render", str(run_dir), "--size", "1200x600", "--out", str(full))[0] == 0
    code, output = _invoke("render", str(run_dir), "--size", "1200x600", "--bounds", "3,7,1,2", "--out", str(zoom))
    assert code == 0, output
    whole, part = _read_png(full)[..., :3], _read_png(zoom)[..., :3]
    assert whole.shape == part.shape and not np.array_equal(whole, part)
    # a 4 m wide box fills the width as the 10 m layer does: its cells (40 per 10 m) are drawn
    # 2.5 times wider, so a row through the layer crosses fewer dark element edges
    def edges_across(image):
        row = image[int(0.45 * image.shape[0])]
        dark = np.all(row < 0.25, axis=1)
        return int(np.count_nonzero(dark[1:] & ~dark[:-1]))
    assert edges_across(part) < 0.6 * edges_across(whole)
    code, output = _invoke("render", str(run_dir), "--bounds", "20,30,0,1", "--out", str(tmp_path / "none.png"))
    assert code == 1 and "no part of the mesh lies there" in output and "x 0..10 m" in output
    code, output = _invoke("render", str(run_dir), "--bounds", "3,1,0,1", "--out", str(tmp_path / "none.png"))
    assert code == 1 and "xmin < xmax" in output


def test_clim_sets_the_colour_range(run_dir: Path, tmp_path: Path) -> None:
    default, wide = tmp_path / "default.png", tmp_path / "wide.png"
    assert _invoke("render", str(run_dir), "--out", str(default))[0] == 0
    assert _invoke("render", str(run_dir), "--clim", "0,1000", "--out", str(wide))[0] == 0
    # 31 MPa at most on a 0..1000 MPa range: every element in the first colours of the map
    assert _distinct_colours(_read_png(wide)) < _distinct_colours(_read_png(default))
    code, output = _invoke("render", str(run_dir), "--clim", "5,1", "--out", str(tmp_path / "x.png"))
    assert code == 1 and "lo < hi" in output


def test_log_scale_refuses_non_positive_data(run_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "log.png"
    code, output = _invoke("render", str(run_dir), "--field", "von_mises", "--log", "--out", str(out))
    assert code == 0, output
    code, output = _invoke("render", str(run_dir), "--field", "s_max", "--log", "--out", str(tmp_path / "bad.png"))
    assert code == 1
    assert "--log: field 's_max' has values <= 0 (from -12.65 to 4.391 MPa)" in output
    assert not (tmp_path / "bad.png").exists()
    code, output = _invoke("render", str(run_dir), "--log", "--clim", "0,10", "--out", str(tmp_path / "bad.png"))
    assert code == 1 and "positive lower limit" in output
    code, output = _invoke("render", str(run_dir), "--field", "state", "--log", "--out", str(tmp_path / "bad.png"))
    assert code == 1 and "class codes" in output


def test_element_state_has_a_legend_of_named_classes(tmp_path: Path) -> None:
    from fragdem.render.fields import STATE_CLASSES

    run = write_run_dir(tmp_path / "run", cracks=True)
    out = tmp_path / "state.png"
    code, output = _invoke("render", str(run), "--field", "state", "--out", str(out))
    assert code == 0, output
    image = _read_png(out)
    assert [name for name, _ in STATE_CLASSES.values()] == ["intact", "cracked in tension", "cracked in shear",
                                                            "cracked in both"]
    for name, colour in STATE_CLASSES.values():
        assert _colour_pixels(image, colour) > 1000, name
    legend_band = image[int(0.8 * image.shape[0]):]
    for _, colour in STATE_CLASSES.values():        # each class's swatch and name in the legend
        assert _colour_pixels(legend_band, colour) > 20


def test_crack_mode_colours_the_cracks(tmp_path: Path) -> None:
    from fragdem.render.fields import CRACK_MODE_CLASSES

    run = write_run_dir(tmp_path / "run", cracks=True)
    out = tmp_path / "modes.png"
    code, output = _invoke("render", str(run), "--field", "crack_mode", "--out", str(out))
    assert code == 0, output
    image = _read_png(out)
    for _, colour in CRACK_MODE_CLASSES.values():
        assert _colour_pixels(image[: int(0.7 * image.shape[0])], colour) > 100
    code, output = _invoke("render", str(write_run_dir(tmp_path / "plain")), "--field", "crack_mode")
    assert code == 1 and "the run has no cracks.pvd" in output


def test_gif_has_one_frame_per_output_frame(run_dir: Path, tmp_path: Path) -> None:
    import imageio.v3 as iio

    out = tmp_path / "movie.gif"
    code, output = _invoke("render", str(run_dir), "--field", "s_max", "--animate", str(out))
    assert code == 0, output
    frames = iio.imread(out, index=None)
    assert frames.shape[0] == N_FRAMES
    assert frames.shape[2] == 1600
    # the load grows from frame to frame on one colour range: the frames differ
    assert not np.array_equal(frames[0], frames[-1])
    code, output = _invoke("render", str(run_dir), "--animate", str(out), "--out", str(tmp_path / "x.png"))
    assert code == 1 and "give no --out or --frame" in output
    code, output = _invoke("render", str(run_dir), "--animate", str(tmp_path / "movie.avi"))
    assert code == 1 and "must end in .gif or .mp4" in output


def test_mp4_animation(run_dir: Path, tmp_path: Path) -> None:
    import imageio.v2 as imageio

    pytest.importorskip("imageio_ffmpeg")
    out = tmp_path / "movie.mp4"
    code, output = _invoke("render", str(run_dir), "--animate", str(out), "--size", "801x401")
    assert code == 0, output
    reader = imageio.get_reader(out)
    assert reader.count_frames() == N_FRAMES
    assert tuple(reader.get_meta_data()["size"]) == (800, 400)     # even sides for H.264
    reader.close()


def test_mp4_without_its_extra_names_it(run_dir: Path, tmp_path: Path, monkeypatch) -> None:
    import sys

    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)      # as if not installed
    code, output = _invoke("render", str(run_dir), "--animate", str(tmp_path / "movie.mp4"))
    assert code == 1
    assert "MP4 needs imageio-ffmpeg; install the extra: pip install 'fragdem[video]'" in output
    assert not (tmp_path / "movie.mp4").exists()


def test_the_window_takes_the_view_aspect() -> None:
    from fragdem.render import window_for

    wide = window_for((0.0, 12.0, 0.0, 2.0), None)
    assert wide[0] == 1600 and wide[1] < 600
    square = window_for((0.0, 1.0, 0.0, 1.0), None)       # a disc: as high as allowed, narrower
    assert square[1] == 1200 and 640 <= square[0] < 1200
    assert all(side % 16 == 0 for side in wide + square)
    assert window_for((0.0, 1.0, 0.0, 1.0), (700, 300)) == (700, 300)


def test_gif_without_imageio_names_the_extra(run_dir: Path, tmp_path: Path, monkeypatch) -> None:
    import sys

    for name in [name for name in sys.modules if name == "imageio" or name.startswith("imageio.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "imageio", None)             # as if not installed
    code, output = _invoke("render", str(run_dir), "--animate", str(tmp_path / "movie.gif"))
    assert code == 1
    assert "writing animations needs imageio; install the extra: pip install 'fragdem[video]'" in output
