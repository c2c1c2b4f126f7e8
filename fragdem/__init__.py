"""fragdem: deformable discrete elements for fragmenting geomaterials.

Implements Selvadurai & Sepehr (1999), "Discrete element modelling of fragmentable
geomaterials with size dependent strength", in 2-D plane strain.

The Python API (``fragdem.run_deck``, ``fragdem.open_run``, ``fragdem.Run``; docs/api.md)
lives in ``fragdem.api`` and is loaded on first use, so ``import fragdem`` loads neither
numba nor pyvista.
"""

__version__ = "0.1.0"

_API_NAMES = ("run_deck", "open_run", "Run", "RunOpenError")
__all__ = ["__version__", *_API_NAMES]


def __getattr__(name: str):
    if name in _API_NAMES:
        from fragdem import api

        return getattr(api, name)
    raise AttributeError(f"module 'fragdem' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + list(_API_NAMES))
