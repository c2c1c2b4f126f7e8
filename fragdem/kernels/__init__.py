"""Numba kernels over plain arrays. Nothing here sees a Deck or a Model object."""
