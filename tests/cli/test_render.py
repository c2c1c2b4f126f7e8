"""`fragdem render` on a synthetic run directory written here with meshio."""

from __future__ import annotations

from pathlib import Path

import meshio
import numpy as np
import pytest
from typer.testing import CliRunner

from fragdem.cli import app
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


def write_run_dir(run_dir: Path, indenter: bool = True) -> Path:
    """A run directory as `fragdem run` writes it (docs/contracts.md, "Output")."""
    (run_dir / "frames").mkdir(parents=True)
    points, triangles = _layer()
    centroids = points[triangles].mean(axis=1)
    frame_files = []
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
        cell_data = {
            "stress": stress,
            "stress_xx": stress_xx,
            "stress_yy": stress_yy,
            "stress_zz": stress[:, 8],
            "stress_xy": stress_xy,
            "s_max": centre + radius,
            "s_min": centre - radius,
            "von_mises": np.sqrt(3.0) * radius + np.abs(centre) * 0.1,
        }
        frame_file = f"frames/frame_{index:04d}.vtu"
        meshio.write(
            run_dir / frame_file,
            meshio.Mesh(
                points + displacement,
                [("triangle", triangles)],
                point_data={"displacement": displacement, "velocity": displacement / 0.01},
                cell_data={name: [values] for name, values in cell_data.items()},
                field_data={"time": np.array([time])},
            ),
        )
        frame_files.append(frame_file)
    _pvd(run_dir / "series.pvd", frame_files)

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


def test_render_von_mises_last_frame(run_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "fig.png"
    code, output = _invoke("render", str(run_dir), "--field", "von_mises", "--frame", "last", "--out", str(out))
    assert code == 0, output
    assert out.is_file() and "fig.png" in output
    image = _read_png(out)[..., :3]
    assert image.shape == (600, 1600, 3)
    assert _distinct_colours(image) > 50
    assert np.allclose(image[5, 5], 1.0)  # white background
    # The layer (5:1) spans nearly the full width through the middle of the picture.
    middle_row = image[image.shape[0] // 2]
    assert np.mean(np.any(middle_row < 0.95, axis=1)) > 0.9
    # The dark grey indenter is drawn.
    assert np.any(np.all(np.abs(image - 0x40 / 255) < 0.02, axis=2))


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
