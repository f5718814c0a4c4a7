"""NetCDF result files, written atomically, and the atomic-output helper the writers share.

A result file appears under its final name only once it is complete: the writer fills a
temporary file in the same folder (so the rename stays on one file system and is atomic, see
:func:`os.replace`) and renames it at the end. On any error the temporary file is removed and
the final name is left as it was, so a file under the final name is never half written.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import xarray as xr

from vortexfiber.errors import InputError

__all__ = ["atomic_output", "read_result", "write_netcdf"]


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike[str], *, replace: bool = True) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it to ``path`` if the block succeeds.

    Parameters
    ----------
    path : path-like
        Final file name. Its folder must exist.
    replace : bool, optional
        If False, do not rename; the caller renames with :func:`os.replace` (used to publish
        several files in a chosen order). The temporary file is still removed on error.

    Yields
    ------
    pathlib.Path
        An empty file ``.<name>.<random>.tmp`` in the same folder, for the block to overwrite.

    Raises
    ------
    InputError
        If the folder of ``path`` does not exist or ``path`` is a folder.
    """
    final = Path(path)
    folder = final.parent
    if not folder.is_dir():
        raise InputError(f"cannot write {final}: folder {folder} does not exist")
    if final.is_dir():
        raise InputError(f"cannot write {final}: it is a folder")
    fd, name = tempfile.mkstemp(prefix=f".{final.name}.", suffix=".tmp", dir=folder)
    os.close(fd)
    tmp = Path(name)
    try:
        # mkstemp makes the file private (0600); give it the mode a plain open() would.
        os.chmod(tmp, 0o666 & ~_umask())
        yield tmp
        _fsync(tmp)
        if replace:
            os.replace(tmp, final)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _fsync(path: Path) -> None:
    # Flush the data to disk before the rename, so that a crash cannot leave a complete-looking
    # name pointing at empty blocks.
    with open(path, "rb") as f:
        os.fsync(f.fileno())


def _encoding(ds: xr.Dataset) -> dict[str, dict[str, object]]:
    """zlib-compress the numeric arrays (positions etc. compress well; strings are left alone);
    no ``_FillValue`` on coordinates (CF section 2.5.1 forbids it on coordinate variables, and
    xarray would add NaN to every float one)."""
    enc: dict[str, dict[str, object]] = {}
    for name, var in ds.variables.items():
        e: dict[str, object] = {}
        if var.dtype.kind in "biuf" and var.ndim >= 1 and var.size > 0:
            e.update(zlib=True, complevel=4)
        if name in ds.coords:
            e["_FillValue"] = None
        if e:
            enc[str(name)] = e
    return enc


def write_netcdf(ds: xr.Dataset, path: str | os.PathLike[str]) -> Path:
    """Write a dataset to a netCDF-4 file atomically.

    Parameters
    ----------
    ds : xarray.Dataset
        Typically from :func:`vortexfiber.results.build_dataset`.
    path : path-like
        Final file name (conventionally ``.nc``); an existing file is replaced only once the
        new one is complete.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    InputError
        If ``ds`` is not a Dataset or the folder does not exist. Errors of the netCDF encoder
        propagate unchanged, after the temporary file has been removed.
    """
    if not isinstance(ds, xr.Dataset):
        raise InputError(f"write_netcdf needs an xarray.Dataset; got {type(ds).__name__}")
    final = Path(path)
    with atomic_output(final) as tmp:
        ds.to_netcdf(tmp, mode="w", format="NETCDF4", engine="netcdf4", encoding=_encoding(ds))
    return final


def read_result(path: str | os.PathLike[str]) -> xr.Dataset:
    """Read a result file fully into memory and close it.

    Parameters
    ----------
    path : path-like
        A netCDF file written by :func:`write_netcdf`.

    Returns
    -------
    xarray.Dataset
        Loaded dataset, independent of the file (which may be moved or overwritten). The
        ``time`` of a dynamic result stays in seconds from the start of the run (its CF units
        ``s since 1970-01-01 00:00:00`` are not decoded to dates).

    Raises
    ------
    InputError
        If the file does not exist or is not a netCDF file.
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(f"result file {p} does not exist")
    try:
        with xr.open_dataset(p, engine="netcdf4", decode_times=False) as ds:
            loaded = ds.load()
    except (OSError, ValueError) as exc:
        raise InputError(f"cannot read result file {p}: {exc}") from exc
    # String coordinates come back as object arrays; make them plain unicode like the input.
    for name in ("component", "quaternion_component"):
        if name in loaded.coords and loaded[name].dtype == object:
            c = loaded[name]
            loaded = loaded.assign_coords({name: (c.dims, c.values.astype(str), c.attrs)})
    return _keep_attrs(loaded)


def _keep_attrs(ds: xr.Dataset) -> xr.Dataset:
    # netCDF returns numeric attributes as numpy scalars; plain Python ones compare and
    # serialise (json) more simply.
    ds.attrs = {k: (v.item() if isinstance(v, np.generic) else v) for k, v in ds.attrs.items()}
    return ds
