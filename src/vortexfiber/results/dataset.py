"""A self-describing :class:`xarray.Dataset` of a fibre solution, built from plain arrays.

Nothing here knows about the solver: :func:`build_dataset` takes the node positions and
quaternions of every stored step (load steps of a static solve, or times of a dynamic one) and
adds the quantities the analysis reads most often, so that a result file can be studied without
vortexfiber installed:

``tangent``
    The director ``d1`` (rod axis) of each node: the first column of the rotation matrix of the
    node's quaternion, ``(1 - 2(y^2 + z^2), 2(xy + wz), 2(xz - wy))`` for ``q = (w, x, y, z)``
    (the convention of :mod:`vortexfiber.rod.rotations`).
``radius``, ``azimuth``
    Cylindrical coordinates about the spindle axis (docs/CONVENTIONS.md): ``r = hypot(x, y)``,
    ``theta = atan2(y, x)`` unwrapped along the fibre, so that ``theta[-1] - theta[0]`` counts
    the wraps (positive counter-clockwise about +z).
``H``
    The seed paper's height above the spindle tip, ``H = z`` (the tip is at z = 0).

The layout follows the CF conventions, version 1.10 (https://cfconventions.org), and passes the
IOOS compliance checker's ``cf:1.10`` suite without errors (tests/unit/test_cf_compliance.py):

- every variable has ``units`` (UDUNITS syntax) and ``long_name``;
- ``time`` (dynamic results) is a CF time coordinate: CF section 4.4 requires a reference time,
  so its units are ``s since 1970-01-01 00:00:00`` with t = 0 the start of the run
  (:data:`TIME_UNITS`). The reference date is nominal: a simulated fibre has no calendar date.
  :func:`vortexfiber.results.read_result` keeps the values as seconds; a plain
  ``xarray.open_dataset`` decodes them to datetimes of 1970-01-01 unless it is given
  ``decode_times=False``;
- ``standard_name`` is set where the CF standard-name table has a name for the quantity: only
  ``time``. The table (version 93) has no name for a position, velocity or force in a local
  Cartesian frame of a machine (its coordinates are geographic, projection or platform ones),
  so those carry a ``long_name`` only;
- the component dimensions ``xyz`` and ``quat`` are labelled by the string auxiliary coordinates
  ``component`` and ``quaternion_component`` (CF section 6.1), not by coordinate variables,
  which CF requires to be numeric;
- the global attribute ``history`` records when and by which command the file was made
  (CF section 2.6.2).
"""

from __future__ import annotations

import json
import shlex
import sys
from collections.abc import Mapping
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import xarray as xr

from vortexfiber.errors import InputError

__all__ = [
    "HISTORY_VARIABLE_PREFIX",
    "RESERVED_ATTRS",
    "TIME_UNITS",
    "build_dataset",
    "cylindrical",
    "history_line",
    "invocation",
    "tangents_from_quaternions",
]

#: Prefix of the variables on the ``increment`` dimension (``history["iterations"]`` becomes
#: ``history_iterations``), so that a history key never collides with a coordinate such as
#: ``load_factor``.
HISTORY_VARIABLE_PREFIX = "history_"

#: Global attributes that :func:`build_dataset` sets itself and ``attrs`` may not replace
#: (``title`` may be replaced).
RESERVED_ATTRS: tuple[str, ...] = (
    "Conventions",
    "software",
    "created",
    "status",
    "message",
    "scenario",
    "history",
)

#: Units of the ``time`` coordinate: CF time units need a reference ("since"); t = 0 is the
#: start of the run and the date is nominal (module docstring).
TIME_UNITS = "s since 1970-01-01 00:00:00"

# (units, long_name) of the history entries the static solver records; anything else gets
# units "1" and its key as long name (override with ``history_attrs``).
_HISTORY_DEFAULTS: dict[str, tuple[str, str]] = {
    "load_factor": ("1", "load factor reached in the increment"),
    "step": ("1", "load factor increment attempted"),
    "iterations": ("1", "Newton iterations of the increment"),
    "final_residual": ("1", "norm of the final Newton residual, as the solver measures it"),
    "converged": ("1", "increment converged (1) or was cut (0)"),
    "line_search_cuts": ("1", "line-search step cuts in the increment"),
}


def tangents_from_quaternions(quaternions: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Directors ``d1`` (unit rod axis) of quaternions ``(w, x, y, z)``.

    Parameters
    ----------
    quaternions : array_like, shape (..., 4)
        Node orientations; normalised here (a zero quaternion is an error).

    Returns
    -------
    ndarray, shape (..., 3)
        First column of the rotation matrix ``R(q)`` (dimensionless, unit length).

    Raises
    ------
    InputError
        If the last dimension is not 4, or a quaternion is zero or not finite.
    """
    q = np.asarray(quaternions, dtype=np.float64)
    if q.ndim < 1 or q.shape[-1] != 4:
        raise InputError(f"quaternions must have a last dimension of 4; got shape {q.shape}")
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    if not np.all(np.isfinite(norm)) or np.any(norm == 0.0):
        raise InputError("quaternions must be finite and non-zero (w, x, y, z) quadruples")
    q = q / norm
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    # First column of R(q), as in vortexfiber.rod.rotations.quaternions_to_matrices.
    return np.stack(
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y)], axis=-1
    )


def cylindrical(
    positions: npt.ArrayLike,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Cylindrical coordinates about the spindle axis of points along fibres.

    Parameters
    ----------
    positions : array_like, shape (..., n, 3)
        Node positions (m); the second-last axis runs along the fibre.

    Returns
    -------
    radius : ndarray, shape (..., n)
        Distance from the z axis (m).
    azimuth : ndarray, shape (..., n)
        ``atan2(y, x)`` (rad, counter-clockwise about +z), unwrapped along the fibre so that
        jumps between neighbouring nodes stay below pi in magnitude; the first node lies in
        (-pi, pi].
    height : ndarray, shape (..., n)
        ``H = z`` (m), height above the spindle tip.
    """
    p = np.asarray(positions, dtype=np.float64)
    if p.ndim < 2 or p.shape[-1] != 3:
        raise InputError(f"positions must have shape (..., n, 3); got shape {p.shape}")
    radius = np.hypot(p[..., 0], p[..., 1])
    azimuth = np.unwrap(np.arctan2(p[..., 1], p[..., 0]), axis=-1)
    return radius, azimuth, p[..., 2].copy()


def _array(name: str, value: npt.ArrayLike, shape: tuple[int, ...]) -> npt.NDArray[np.float64]:
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be an array of numbers of shape {shape}: {exc}") from exc
    if a.shape != shape:
        raise InputError(f"{name} must have shape {shape}; got shape {a.shape}")
    return a


def _attr_value(key: str, value: Any) -> str | int | float:
    """A global attribute value that netCDF can store: str, int or float; else JSON text."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, str):
        return value
    if isinstance(value, bool):
        # netCDF has no boolean attribute type; JSON text keeps the meaning unambiguous.
        return json.dumps(value)
    if isinstance(value, int | float):
        return value
    try:
        return json.dumps(value, sort_keys=True, allow_nan=True, default=_json_default)
    except (TypeError, ValueError) as exc:
        raise InputError(
            f"attrs[{key!r}] must be a string, a number or JSON-serialisable (dict, list, bool, "
            f"None); got {type(value).__name__}: {exc}"
        ) from exc


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")


def invocation() -> str:
    """The command that runs now, for a ``history`` attribute.

    ``vortexfiber run -o out ...`` when the program is the ``vortexfiber`` command (or
    ``python -m vortexfiber.cli``), else ``python <script> <args>`` (a notebook or a test
    runner shows as its own program).
    """
    argv = list(sys.argv) or [""]
    prog = Path(argv[0]).name
    if prog == "vortexfiber" or argv[0].endswith(("vortexfiber/cli.py", "vortexfiber/__main__.py")):
        return shlex.join(["vortexfiber", *argv[1:]])
    return shlex.join(["python", *(a for a in argv if a)]) if argv[0] else "python (interactive)"


def history_line(created: str, command: str | None = None) -> str:
    """One CF ``history`` line: ``"<created> vortexfiber <version>: <command>"``."""
    from vortexfiber import __version__  # lazy: the package imports its submodules first

    return f"{created} vortexfiber {__version__}: {command or invocation()}"


def _var(
    dims: tuple[str, ...], data: npt.ArrayLike, units: str, long_name: str, **extra: str
) -> xr.Variable:
    return xr.Variable(dims, data, attrs={"units": units, "long_name": long_name, **extra})


def build_dataset(
    *,
    positions: npt.ArrayLike,
    quaternions: npt.ArrayLike,
    arc_length: npt.ArrayLike,
    status: str,
    message: str,
    scenario_toml: str,
    load_factors: npt.ArrayLike | None = None,
    times: npt.ArrayLike | None = None,
    drag_force: npt.ArrayLike | None = None,
    contact_force: npt.ArrayLike | None = None,
    gap: npt.ArrayLike | None = None,
    history: Mapping[str, npt.ArrayLike] | None = None,
    history_attrs: Mapping[str, Mapping[str, str]] | None = None,
    attrs: Mapping[str, Any] | None = None,
    command: str | None = None,
) -> xr.Dataset:
    """Collect a solution into a self-describing dataset.

    Parameters
    ----------
    positions : array_like, shape (s, n, 3)
        Node positions (m) at s stored steps, n nodes.
    quaternions : array_like, shape (s, n, 4)
        Node orientations ``(w, x, y, z)``; stored as given, normalised for ``tangent``.
    arc_length : array_like, shape (n,)
        Arc length of the nodes in the reference configuration (m).
    status, message : str
        Outcome of the solve (e.g. ``str(Status.CONVERGED)``) and its one-line message.
    scenario_toml : str
        The full scenario text, stored verbatim as the global attribute ``scenario``.
    load_factors : array_like, shape (s,), optional
        Load factor of each step (static solve): dimension ``step``. Exactly one of
        ``load_factors`` and ``times`` must be given.
    times : array_like, shape (s,), optional
        Time of each step (s, dynamic solve): dimension ``time``.
    drag_force, contact_force : array_like, shape (s, n, 3), optional
        Nodal air-drag and contact forces (N).
    gap : array_like, shape (s, n), optional
        Signed distance of the node centre line from the spindle surface (m), > 0 in the air.
    history : mapping of str to 1-D array_like, optional
        Per-increment records, all of one length m (e.g. ``load_factor``, ``iterations``,
        ``final_residual``); stored as ``history_<key>`` on the dimension ``increment``.
    history_attrs : mapping of str to mapping, optional
        ``{key: {"units": ..., "long_name": ...}}`` overriding the defaults of history entries.
    attrs : mapping, optional
        Extra global attributes. Strings and numbers are stored as they are; bools, None,
        dicts and lists as JSON text. ``title`` may be replaced; the keys in
        ``RESERVED_ATTRS`` may not.
    command : str, optional
        What made the data, for the CF ``history`` attribute
        (``"<created> <software>: <command>"``); default :func:`invocation`, the command line
        of the ``vortexfiber`` program or the Python script.

    Returns
    -------
    xarray.Dataset
        Dimensions ``step`` (or ``time``), ``node``, ``xyz``, ``quat`` and, with a history,
        ``increment``; see the module docstring for the derived variables.

    Raises
    ------
    InputError
        For missing or doubled step coordinates, arrays of the wrong shape, non-string
        status/message/scenario, history entries that are not 1-D of one length, or attributes
        that cannot be stored.
    """
    if (load_factors is None) == (times is None):
        raise InputError("give exactly one of load_factors (static steps) and times (dynamic)")
    for name, text in (("status", status), ("message", message), ("scenario_toml", scenario_toml)):
        if not isinstance(text, str):
            raise InputError(f"{name} must be a string; got {type(text).__name__}")

    pos = np.asarray(positions, dtype=np.float64)
    if pos.ndim != 3 or pos.shape[2] != 3 or pos.shape[1] < 1:
        raise InputError(f"positions must have shape (steps, nodes, 3); got shape {pos.shape}")
    s, n = pos.shape[0], pos.shape[1]
    quat = _array("quaternions", quaternions, (s, n, 4))
    arc = _array("arc_length", arc_length, (n,))

    if load_factors is not None:
        step_dim = "step"
        step_values = _array("load_factors", load_factors, (s,))
        step_coords = {
            "step": _var(("step",), np.arange(s, dtype=np.int64), "1", "stored load step"),
            "load_factor": _var(("step",), step_values, "1", "load factor"),
        }
    else:
        assert times is not None  # checked above: exactly one of the two is given
        step_dim = "time"
        step_values = _array("times", times, (s,))
        step_coords = {
            "time": _var(
                ("time",),
                step_values,
                TIME_UNITS,
                "time since the start of the run",
                standard_name="time",
                axis="T",
                calendar="standard",
                comment="t = 0 is the start of the run; the reference date is nominal",
            )
        }

    tangent = tangents_from_quaternions(quat)
    radius, azimuth, height = cylindrical(pos)

    d3 = (step_dim, "node", "xyz")
    d2 = (step_dim, "node")
    data_vars: dict[str, xr.Variable] = {
        "position": _var(d3, pos, "m", "node position"),
        "quaternion": _var(
            (step_dim, "node", "quat"),
            quat,
            "1",
            "node orientation quaternion (w, x, y, z), material to spatial",
        ),
        "tangent": _var(d3, tangent, "1", "rod axis director d1 (unit tangent)"),
        "radius": _var(d2, radius, "m", "distance from the spindle axis r"),
        "azimuth": _var(
            d2,
            azimuth,
            "rad",
            "azimuth about +z, counter-clockwise, unwrapped along the fibre",
        ),
        "H": _var(d2, height, "m", "height above the spindle tip H (= z)"),
    }
    if drag_force is not None:
        data_vars["drag_force"] = _var(
            d3, _array("drag_force", drag_force, (s, n, 3)), "N", "nodal air-drag force"
        )
    if contact_force is not None:
        data_vars["contact_force"] = _var(
            d3, _array("contact_force", contact_force, (s, n, 3)), "N", "nodal contact force"
        )
    if gap is not None:
        data_vars["gap"] = _var(
            d2,
            _array("gap", gap, (s, n)),
            "m",
            "signed distance of the fibre axis from the spindle surface (> 0 in the air)",
        )

    if history:
        overrides = dict(history_attrs or {})
        unknown = sorted(set(overrides) - set(history))
        if unknown:
            raise InputError(f"history_attrs names keys not in history: {', '.join(unknown)}")
        length: int | None = None
        for key, values in history.items():
            if not isinstance(key, str) or not key:
                raise InputError(f"history keys must be non-empty strings; got {key!r}")
            a = np.asarray(values)
            if a.ndim != 1:
                raise InputError(f"history[{key!r}] must be 1-D; got shape {a.shape}")
            if a.dtype.kind not in "biuf":
                raise InputError(
                    f"history[{key!r}] must hold numbers or bools; got dtype {a.dtype}"
                )
            if length is None:
                length = a.size
            elif a.size != length:
                raise InputError(
                    f"history entries must all have one length; history[{key!r}] has "
                    f"{a.size}, the first had {length}"
                )
            units, long_name = _HISTORY_DEFAULTS.get(key, ("1", key.replace("_", " ")))
            extra = dict(overrides.get(key, {}))
            units = extra.pop("units", units)
            long_name = extra.pop("long_name", long_name)
            data_vars[HISTORY_VARIABLE_PREFIX + key] = _var(
                ("increment",), a, units, long_name, **extra
            )

    coords: dict[str, xr.Variable] = {
        **step_coords,
        "node": _var(("node",), np.arange(n, dtype=np.int64), "1", "node index"),
        "arc_length": _var(("node",), arc, "m", "reference arc length along the fibre"),
        # String labels of the component dimensions (CF 6.1 labels): auxiliary coordinates,
        # not coordinate variables, which CF requires to be numeric and monotonic.
        "component": xr.Variable(
            ("xyz",), np.array(["x", "y", "z"]), {"long_name": "Cartesian component"}
        ),
        "quaternion_component": xr.Variable(
            ("quat",), np.array(["w", "x", "y", "z"]), {"long_name": "quaternion component"}
        ),
    }
    if history:
        coords["increment"] = _var(
            ("increment",),
            np.arange(length or 0, dtype=np.int64),
            "1",
            "attempted load increment",
        )

    from vortexfiber import __version__  # lazy: the package imports its submodules first

    global_attrs: dict[str, str | int | float] = {
        "title": "vortexfiber fibre trajectory",
        "Conventions": "CF-1.10",
        "software": f"vortexfiber {__version__}",
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
        "status": status,
        "message": message,
        "scenario": scenario_toml,
    }
    global_attrs["history"] = history_line(str(global_attrs["created"]), command)
    for key, value in (attrs or {}).items():
        if not isinstance(key, str) or not key:
            raise InputError(f"attrs keys must be non-empty strings; got {key!r}")
        if key in RESERVED_ATTRS:
            raise InputError(
                f"attrs may not set {key!r}: it is one of {', '.join(RESERVED_ATTRS)}, "
                "which build_dataset sets itself"
            )
        global_attrs[key] = _attr_value(key, value)

    return xr.Dataset(data_vars=data_vars, coords=coords, attrs=global_attrs)
