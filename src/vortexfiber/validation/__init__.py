"""Published benchmark cases that the rod model must reproduce (`vortexfiber validate`)."""

from vortexfiber.validation.cases import CASES, ValidationRow, run_validation

__all__ = ["CASES", "ValidationRow", "run_validation"]
