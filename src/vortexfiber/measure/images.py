"""Reading micrographs: PNG, JPEG and TIFF, 8 or 16 bit, grey or colour, to grey levels in [0, 1].

Colour images become luminance ``Y = 0.2125 R + 0.7154 G + 0.0721 B`` (ITU-R BT.709, what
:func:`skimage.color.rgb2gray` computes); an alpha channel is dropped. Integers are divided by
the largest value of their type (255 or 65535), floats are kept as they are.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import numpy.typing as npt

from vortexfiber.errors import InputError

from ._deps import require_skimage

__all__ = ["IMAGE_SUFFIXES", "as_grey", "read_image", "write_image"]

#: File name suffixes that are read (case-insensitive).
IMAGE_SUFFIXES: tuple[str, ...] = (".png", ".jpg", ".jpeg", ".tif", ".tiff")

FloatArray = npt.NDArray[np.float64]


def as_grey(pixels: npt.ArrayLike, name: str = "image") -> FloatArray:
    """Grey levels in [0, 1] (float64) of a grey, RGB or RGBA array (module docstring)."""
    a = np.asarray(pixels)
    if a.ndim == 3 and a.shape[-1] in (3, 4):
        a = a[..., :3]
    elif a.ndim == 3 and a.shape[-1] in (1, 2):
        a = a[..., 0]
    elif a.ndim != 2:
        raise InputError(
            f"{name}: not a single grey or colour picture (array shape {a.shape}); give one "
            "2-D image, not a stack"
        )
    if a.dtype == np.bool_:
        g = a.astype(np.float64)
    elif np.issubdtype(a.dtype, np.integer):
        g = a.astype(np.float64) / float(np.iinfo(a.dtype).max)
    elif np.issubdtype(a.dtype, np.floating):
        g = a.astype(np.float64)
        if not np.all(np.isfinite(g)):
            raise InputError(f"{name}: the image has NaN or infinite pixels")
    else:
        raise InputError(f"{name}: unsupported pixel type {a.dtype}")
    if g.ndim == 3:
        g = g @ np.array([0.2125, 0.7154, 0.0721])
    if min(g.shape) < 32:
        raise InputError(
            f"{name}: the image is {g.shape[1]} x {g.shape[0]} px; need 32 x 32 at least"
        )
    return g


def read_image(path: str | os.PathLike[str]) -> FloatArray:
    """Read a micrograph as grey levels in [0, 1] (module docstring).

    Raises
    ------
    InputError
        A missing file, an unsupported format, or a file that cannot be decoded.
    """
    require_skimage()
    p = Path(path)
    if not p.is_file():
        raise InputError(f"image {p} does not exist (or is not a file)")
    if p.suffix.lower() not in IMAGE_SUFFIXES:
        raise InputError(
            f"image {p}: unsupported format {p.suffix or '(no suffix)'!r}; allowed: "
            f"{', '.join(IMAGE_SUFFIXES)}"
        )
    import imageio.v3 as iio

    try:
        pixels = iio.imread(p)
    except Exception as exc:  # the decoders raise many types for a damaged file
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(
            f"image {p} cannot be read (damaged or not a {p.suffix} file): {first}"
        ) from None
    return as_grey(pixels, name=f"image {p}")


def write_image(
    path: str | os.PathLike[str], grey: npt.ArrayLike, bits: int = 8, extension: str | None = None
) -> Path:
    """Write grey levels in [0, 1] as an 8- or 16-bit grey PNG or TIFF (by the suffix, or by
    ``extension`` such as ``".png"``)."""
    require_skimage()
    import imageio.v3 as iio

    if bits not in (8, 16):
        raise InputError(f"bits must be 8 or 16; got {bits!r}")
    g = np.clip(np.asarray(grey, dtype=np.float64), 0.0, 1.0)
    top = 255 if bits == 8 else 65535
    data = np.rint(g * top).astype(np.uint8 if bits == 8 else np.uint16)
    p = Path(path)
    if extension is None:
        iio.imwrite(p, data)
    else:
        iio.imwrite(p, data, extension=extension)
    return p
