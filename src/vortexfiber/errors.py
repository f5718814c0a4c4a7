"""Exceptions raised by vortexfiber.

Every error that a user can cause derives from :class:`VortexfiberError`; the command line turns
those into a one-paragraph message and exit code 2 (bad input) or 1 (a solve that failed), never a
traceback.
"""

from __future__ import annotations


class VortexfiberError(Exception):
    """Base class of all errors that vortexfiber raises on purpose."""

    exit_code = 1


class InputError(VortexfiberError, ValueError):
    """Bad input: a setting, an array or a file that cannot be used as given."""

    exit_code = 2


class ConfigError(InputError):
    """A scenario or sweep file, or a ``--set`` override, that is wrong; names the key."""


class ModelError(InputError):
    """A model that cannot be solved as built (for example no constraints at all)."""


class SolverError(VortexfiberError, RuntimeError):
    """A solve that did not converge; the message says where it stopped and what to change."""

    exit_code = 1
    #: the last accepted state of a time integration that stopped (None otherwise)
    state: object | None = None
