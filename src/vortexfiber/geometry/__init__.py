"""Spindle geometry: solids of revolution about the z axis with exact signed distance.

``signed_distance(points (n, 3)) -> (d (n,), normal (n, 3), hessian (n, 3, 3))`` with d > 0 in
the air is the interface that flow and contact code use (docs/CONVENTIONS.md).
"""

from __future__ import annotations

from .casing import Casing, casing_profile
from .revolution import AXIS_FLOOR, SolidOfRevolution
from .spindle import SPINDLE_READINGS, Spindle, paper_spindle

__all__ = [
    "AXIS_FLOOR",
    "SPINDLE_READINGS",
    "Casing",
    "SolidOfRevolution",
    "Spindle",
    "casing_profile",
    "paper_spindle",
]
