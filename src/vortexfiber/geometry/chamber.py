"""The wall of the twisting chamber: the inside of a cylinder about the spindle axis.

The fibre's free tail, flung outward by the whirl, meets the chamber wall before anything
else; in a dynamic run the wall keeps it in the nozzle as the spindle keeps it out of the
spindle. The wall is the infinite cylinder ``r = R`` (docs/CONVENTIONS.md: z is the spindle
axis), with the air inside: the signed distance is ``d = R - r``, the outward normal into the
air ``-e_r``, and the Hessian of ``d`` is ``-(I - e_r e_r^T - e_z e_z^T) / r``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vortexfiber.errors import InputError

__all__ = ["ChamberWall"]


@dataclass(frozen=True)
class ChamberWall:
    """Inside of the cylinder of ``radius`` (m) about the z axis (the air at r < radius)."""

    radius: float

    def __post_init__(self) -> None:
        if not np.isfinite(self.radius) or self.radius <= 0:
            raise InputError(f"chamber wall radius must be > 0 m, got {self.radius!r}")

    def signed_distance(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(d (n,), normal (n, 3), hessian (n, 3, 3)) of points (n, 3); d > 0 in the air."""
        p = np.asarray(points, dtype=float)
        r = np.hypot(p[:, 0], p[:, 1])
        safe = np.maximum(r, 1e-12 * self.radius)
        er = np.zeros_like(p)
        er[:, 0] = np.where(r > 0, p[:, 0] / safe, 1.0)
        er[:, 1] = np.where(r > 0, p[:, 1] / safe, 0.0)
        d = self.radius - r
        proj = np.eye(3)[None] - er[:, :, None] * er[:, None, :]
        proj[:, 2, 2] = 0.0  # remove e_z e_z^T (er has no z part)
        hess = -proj / safe[:, None, None]
        return d, -er, hess
