"""What a frame can be coloured by: the fields of a frame file, how each is labelled and
coloured, and the user's choices of view (``--bounds``, ``--clim``, ``--log``, ``--size``).

Categorical fields carry named classes, drawn as a legend instead of a colour bar: the
element ``state`` (fragdem.snapshot.crack_fields: 0 intact, bit 1 a tension crack, bit 2 a
shear crack, on one of the element's edges), ``yielding`` (viscoplastic runs) and
``crack_mode``, the mode of each cracked edge of cracks.pvd (fragdem.kernels.enumerations
CRACK_TENSILE, CRACK_SHEAR), drawn over the mesh in grey.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from fragdem.kernels.enumerations import CRACK_SHEAR, CRACK_TENSILE, INTACT
from fragdem.render.series import REFERENCE_POSITION, RenderError

CRACK_MODE_FIELD = "crack_mode"
"""The pseudo-field that colours the cracked edges (cracks.pvd ``mode``) instead of the elements."""


@dataclass(frozen=True)
class FieldStyle:
    """How a field is labelled and coloured."""

    label: str
    unit: str = ""
    scale: float = 1.0  # multiply the stored (SI) values by this for display
    signed: bool = False  # diverging colour map, symmetric about zero
    cmap: str = "viridis"
    categorical: bool = False  # integer labels: a qualitative map, no colour bar
    classes: dict[int, tuple[str, str]] = field(default_factory=dict)  # code -> (name, colour) for a legend

    @property
    def bar_title(self) -> str:
        return f"{self.label} [{self.unit}]" if self.unit else self.label


_STRESS_MPA = dict(unit="MPa", scale=1e-6)
STATE_CLASSES = {
    INTACT: ("intact", "#bdbdbd"),
    CRACK_TENSILE: ("cracked in tension", "#d62728"),
    CRACK_SHEAR: ("cracked in shear", "#1f77b4"),
    CRACK_TENSILE | CRACK_SHEAR: ("cracked in both", "#9467bd"),
}
"""Element state codes (a bit per crack mode on the element's edges) and their legend."""
CRACK_MODE_CLASSES = {CRACK_TENSILE: ("tension crack", "#d62728"), CRACK_SHEAR: ("shear crack", "#1f77b4")}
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
    "yield_function": FieldStyle("Yield function F", signed=True, cmap="coolwarm", **_STRESS_MPA),
    "state": FieldStyle("Element state", categorical=True, classes=STATE_CLASSES),
    "yielding": FieldStyle("Yielding", categorical=True,
                           classes={0: ("not yielding", "#bdbdbd"), 1: ("yielding", "#ff7f0e")}),
    CRACK_MODE_FIELD: FieldStyle("Cracks by mode", categorical=True, classes=CRACK_MODE_CLASSES),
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


def renderable_fields(mesh) -> dict[str, tuple[str, int]]:
    """Map field name -> (association "cell"/"point", number of components) for every
    scalar (1 component) or vector (2-3 components) array of the mesh (not the stored
    reference positions, which are where the points were, not a field to colour by)."""
    fields: dict[str, tuple[str, int]] = {}
    for association, arrays in (("point", mesh.point_data), ("cell", mesh.cell_data)):
        for name in arrays.keys():
            if association == "point" and name == REFERENCE_POSITION:
                continue
            values = np.asarray(arrays[name])
            n_components = 1 if values.ndim == 1 else values.shape[1]
            if n_components <= 3 and np.issubdtype(values.dtype, np.number):
                fields[name] = (association, n_components)  # cell data wins a name clash
    return dict(sorted(fields.items()))


def field_values(mesh, field: str, with_cracks: bool = False) -> tuple[np.ndarray, str, FieldStyle]:
    """Values to colour by (scaled for display; vectors as magnitude), their
    association ("cell" or "point") and the field's style. ``with_cracks``: the run has a
    cracks series, so ``crack_mode`` is available (its values come from that series)."""
    name = field.strip("|")  # accept "|displacement|" as well as "displacement"
    if name == CRACK_MODE_FIELD and with_cracks:
        return np.zeros(mesh.n_cells), "cell", FIELD_STYLES[CRACK_MODE_FIELD]
    fields = renderable_fields(mesh)
    if name not in fields:
        raise RenderError([_unknown_field_message(mesh, name, fields, with_cracks)])
    association, n_components = fields[name]
    arrays = mesh.cell_data if association == "cell" else mesh.point_data
    values = np.asarray(arrays[name], dtype=float)
    if n_components > 1:
        values = np.linalg.norm(values, axis=1)
    style = field_style(name, n_components)
    return values * style.scale, association, style


def _unknown_field_message(mesh, name: str, fields: dict[str, tuple[str, int]], with_cracks: bool) -> str:
    names = [f"{field} (magnitude)" if n_components > 1 else field for field, (_, n_components) in fields.items()]
    available = ", ".join(names + ([CRACK_MODE_FIELD + " (the cracked edges)"] if with_cracks else []))
    if name in mesh.cell_data or name in mesh.point_data:
        components = [field for field in TENSOR_COMPONENTS if field in fields] or list(fields)
        return (
            f"field '{name}' is a tensor and cannot be rendered directly; "
            f"render one of its components or invariants instead: {', '.join(components)}"
        )
    if name == CRACK_MODE_FIELD:
        return f"field '{name}': the run has no cracks.pvd; available fields: {available or '(none)'}"
    return f"unknown field '{name}'; available fields: {available or '(none)'}"


def color_limits(values: np.ndarray, signed: bool, log: bool = False) -> tuple[float, float]:
    """Colour range of the finite values; symmetric about zero for signed fields (not on a
    log scale), never of zero width."""
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return (0.0, 1.0)
    low, high = float(finite.min()), float(finite.max())
    if log:
        return (low, high) if high > low else (low / 1.1, high * 1.1)
    if signed:
        bound = max(abs(low), abs(high))
        low, high = -bound, bound
    if high - low <= 1e-12 * max(abs(low), abs(high), 1e-300):
        pad = 0.01 * abs(high) if high != 0 else 1.0
        low, high = low - pad, high + pad
    return (low, high)


def check_log(values: np.ndarray, style: FieldStyle, field: str, clim: tuple[float, float] | None) -> None:
    """A log colour scale needs positive values (and limits): RenderError naming them if not."""
    if style.categorical:
        raise RenderError([f"--log: field '{field}' holds class codes ({style.label}), not magnitudes; "
                           f"drop --log"])
    if clim is not None:
        if clim[0] <= 0:
            raise RenderError([f"--log with --clim {clim[0]:g},{clim[1]:g}: a log scale needs a positive lower "
                               f"limit; give one above 0"])
        return
    finite = values[np.isfinite(values)]
    if finite.size and finite.min() <= 0:
        unit = f" {style.unit}" if style.unit else ""
        raise RenderError([f"--log: field '{field}' has values <= 0 (from {finite.min():.4g} to "
                           f"{finite.max():.4g}{unit}), which a log scale cannot show; drop --log, give "
                           f"--clim with a positive lower limit, or render a positive field (e.g. von_mises)"])


def _numbers(text: str, count: int, option: str, example: str) -> list[float]:
    parts = [part.strip() for part in str(text).split(",")]
    try:
        values = [float(part) for part in parts]
    except ValueError:
        values = []
    if len(values) != count or not all(math.isfinite(value) for value in values):
        raise RenderError([f"{option} {text!r}: give {count} numbers separated by commas, e.g. {option} {example}"])
    return values


def parse_bounds(text: str | Sequence[float] | None) -> tuple[float, float, float, float] | None:
    """``xmin,xmax,ymin,ymax`` [m] -> a tuple (None stays None); RenderError if malformed."""
    if text is None:
        return None
    values = _numbers(text if isinstance(text, str) else ",".join(map(str, text)), 4, "--bounds", "4,8,0,2")
    if values[0] >= values[1] or values[2] >= values[3]:
        raise RenderError([f"--bounds {text}: needs xmin < xmax and ymin < ymax (xmin,xmax,ymin,ymax in m)"])
    return tuple(values)


def parse_clim(text: str | Sequence[float] | None) -> tuple[float, float] | None:
    """``lo,hi`` in the field's display unit (MPa for stresses) -> a tuple; RenderError if malformed."""
    if text is None:
        return None
    values = _numbers(text if isinstance(text, str) else ",".join(map(str, text)), 2, "--clim", "0,5")
    if values[0] >= values[1]:
        raise RenderError([f"--clim {text}: needs lo < hi (in the field's unit: MPa for stresses)"])
    return tuple(values)


MAX_PIXELS = 8192
"""Largest window side --size accepts (VTK's off-screen buffers)."""


def parse_size(text: str | Sequence[int] | None) -> tuple[int, int] | None:
    """``WxH`` in pixels -> (width, height); RenderError if malformed or out of range."""
    if text is None:
        return None
    if isinstance(text, str):
        parts = text.lower().replace("*", "x").split("x")
        try:
            size = tuple(int(part) for part in parts)
        except ValueError:
            size = ()
    else:
        size = tuple(int(value) for value in text)
    if len(size) != 2 or not all(64 <= value <= MAX_PIXELS for value in size):
        raise RenderError([f"--size {text!r}: give WIDTHxHEIGHT in pixels, each from 64 to {MAX_PIXELS}, "
                           f"e.g. --size 1600x600"])
    return size
