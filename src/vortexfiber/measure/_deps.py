"""The optional dependency of :mod:`vortexfiber.measure`: scikit-image (and its image readers)."""

from __future__ import annotations

from types import ModuleType

from vortexfiber.errors import VortexfiberError

__all__ = ["MissingDependencyError", "require_skimage"]


class MissingDependencyError(VortexfiberError):
    """An optional package that a feature needs is not installed."""

    exit_code = 1


def require_skimage() -> ModuleType:
    """Import scikit-image, or raise one line that says how to install it."""
    try:
        import skimage
    except ImportError:
        raise MissingDependencyError(
            "vortexfiber measure needs scikit-image (>= 0.22): pip install 'vortexfiber[measure]'"
        ) from None
    return skimage
