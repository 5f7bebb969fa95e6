"""What a picture shows, for tests of figures and renders: its pixels, the area drawn on its
background, the separate shapes of one colour, how many frames stand side by side, and the
colours of a colour map it holds (a PNG's size says none of this)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib import colormaps
from PIL import Image
from scipy import ndimage

#: a pixel is drawn when a channel differs from the background by more than this (of 255)
DRAWN = 12


def pixels(path: str | Path) -> np.ndarray:
    """The picture as ``(height, width, 3)`` RGB values 0-255 (a PNG's alpha dropped)."""
    with Image.open(path) as image:
        return np.asarray(image.convert("RGB"), dtype=int)


def drawn(picture: np.ndarray) -> np.ndarray:
    """The pixels that differ from the background (the colour of the top-left corner)."""
    return np.abs(picture - picture[0, 0]).max(axis=-1) > DRAWN


def near(picture: np.ndarray, colour, tolerance: int = 30) -> np.ndarray:
    """The pixels within ``tolerance`` (per channel, of 255) of ``colour`` (RGB 0-255 or a
    matplotlib colour name such as ``"C0"``)."""
    if isinstance(colour, str):
        from matplotlib.colors import to_rgb

        colour = [255 * c for c in to_rgb(colour)]
    return np.abs(picture - np.asarray(colour)).max(axis=-1) <= tolerance


def shapes(mask: np.ndarray, min_pixels: int = 6) -> int:
    """The separate shapes (8-connected) of a mask with at least ``min_pixels`` pixels: one per
    marker of a colour, say."""
    labels, count = ndimage.label(mask, structure=np.ones((3, 3)))
    sizes = np.bincount(labels.ravel())[1:]
    return int((sizes >= min_pixels).sum())


def side_by_side(mask: np.ndarray) -> int:
    """How many drawings stand side by side: the runs of columns that hold drawn pixels."""
    columns = mask.any(axis=0).astype(int)
    return int((np.diff(np.concatenate([[0], columns])) == 1).sum())


def colour_map_ends(picture: np.ndarray, name: str, tolerance: int = 30) -> tuple[int, int]:
    """Pixels near the lowest and the highest colour of the matplotlib colour map ``name``."""
    cmap = colormaps[name]
    return tuple(int(near(picture, [255 * c for c in cmap(v)[:3]], tolerance).sum())
                 for v in (0.0, 1.0))
