"""The OpenFOAM installation: environment, binaries and running one tool with a log.

Facts measured on these machines (docs/cfd.md, "OpenFOAM on Debian"): Debian's package
``openfoam`` (v1912, ESI line) puts its binaries in /usr/bin, and every one of them fails
("Could not find mandatory etc entry 'controlDict'") until ``WM_PROJECT_DIR`` names the
installation, /usr/share/openfoam. That one variable is enough; the package's ``etc/bashrc``
is not sourced. Parallel runs as root need ``--allow-run-as-root`` for mpirun, and
``--oversubscribe --bind-to none`` keep a small machine predictable.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from vortexfiber.errors import VortexfiberError

__all__ = [
    "DEBIAN_PROJECT_DIR",
    "INSTALL_HINT",
    "OpenFOAM",
    "OpenFOAMError",
    "OpenFOAMMissingError",
    "find_openfoam",
]

#: Where Debian's ``openfoam`` package keeps its etc/ tree.
DEBIAN_PROJECT_DIR = Path("/usr/share/openfoam")
INSTALL_HINT = (
    "install Debian's OpenFOAM with 'apt-get install -y --no-install-recommends openfoam' "
    "(as root or with sudo; 'make test' does it when /usr/share/openfoam is absent), or set "
    "WM_PROJECT_DIR to an OpenFOAM installation whose binaries are on PATH"
)


class OpenFOAMError(VortexfiberError):
    """An OpenFOAM tool that failed; the message names the tool and the log file."""

    exit_code = 1


class OpenFOAMMissingError(OpenFOAMError):
    """OpenFOAM is not installed (or a needed binary is absent)."""


@dataclass(frozen=True)
class OpenFOAM:
    """A usable OpenFOAM installation.

    Attributes
    ----------
    project_dir
        The installation's root (``WM_PROJECT_DIR``), holding ``etc/controlDict``.
    bin_dir
        Folder of the binaries, or None to look them up on ``PATH``.
    """

    project_dir: Path
    bin_dir: Path | None = None

    @property
    def env(self) -> dict[str, str]:
        """The process environment for OpenFOAM tools (``WM_PROJECT_DIR`` set)."""
        env = dict(os.environ)
        env["WM_PROJECT_DIR"] = str(self.project_dir)
        # tools print through Info, which ignores the locale, but MPI and awk-like parsing of
        # numbers do not: keep the C locale
        env.setdefault("LC_ALL", "C")
        return env

    def binary(self, name: str) -> str:
        """Absolute path of tool ``name``; :class:`OpenFOAMMissingError` if it is absent."""
        found = shutil.which(name, path=str(self.bin_dir) if self.bin_dir else None)
        if found is None:
            raise OpenFOAMMissingError(
                f"OpenFOAM tool '{name}' not found (WM_PROJECT_DIR={self.project_dir}); "
                + INSTALL_HINT
            )
        return found

    def run(
        self,
        args: Sequence[str],
        case: Path,
        log: Path,
        *,
        on_line: Callable[[str], None] | None = None,
        mpi: int = 0,
    ) -> None:
        """Run one tool in ``case``, writing its output to ``log`` line by line.

        Parameters
        ----------
        args
            The tool and its arguments, e.g. ``["checkMesh", "-latestTime"]``.
        case
            Case directory (the working directory of the tool).
        log
            Log file; overwritten.
        on_line
            Called with every output line as it arrives (progress display).
        mpi
            Number of MPI ranks: 0 runs the tool directly, N > 0 under ``mpirun -np N`` with
            ``-parallel`` appended.

        Raises
        ------
        OpenFOAMError
            If the tool exits with a nonzero status; the message holds the tail of the log.
        """
        cmd = [self.binary(args[0]), *args[1:]]
        if mpi > 0:
            mpirun = shutil.which("mpirun")
            if mpirun is None:
                raise OpenFOAMMissingError(
                    "mpirun not found: parallel runs need Open MPI (Debian's openfoam package "
                    "brings it); run serially or " + INSTALL_HINT
                )
            flags = ["--oversubscribe", "--bind-to", "none"]
            if hasattr(os, "geteuid") and os.geteuid() == 0:
                flags.insert(0, "--allow-run-as-root")
            cmd = [mpirun, *flags, "-np", str(mpi), *cmd, "-parallel"]
        log.parent.mkdir(parents=True, exist_ok=True)
        with (
            log.open("w", encoding="utf-8") as fh,
            subprocess.Popen(
                cmd,
                cwd=case,
                env=self.env,
                stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT,
                text=True,
                errors="replace",
                bufsize=1,
            ) as proc,
        ):
            assert proc.stdout is not None
            try:
                for line in proc.stdout:
                    fh.write(line)
                    if on_line is not None:
                        on_line(line)
            except BaseException:
                proc.kill()
                raise
            rc = proc.wait()
        if rc != 0:
            tail = "".join(log.read_text(encoding="utf-8", errors="replace").splitlines(True)[-15:])
            raise OpenFOAMError(
                f"{args[0]} failed (exit status {rc}) in {case}; log {log}; last lines:\n{tail}"
            )


def find_openfoam() -> OpenFOAM:
    """Locate OpenFOAM: ``WM_PROJECT_DIR`` if set, else Debian's /usr/share/openfoam.

    Raises
    ------
    OpenFOAMMissingError
        With the install command, if no installation with ``etc/controlDict`` and a
        ``simpleFoam`` binary is found.
    """
    candidates = []
    env_dir = os.environ.get("WM_PROJECT_DIR")
    if env_dir:
        candidates.append(Path(env_dir))
    candidates.append(DEBIAN_PROJECT_DIR)
    for root in candidates:
        if (root / "etc" / "controlDict").is_file():
            # a source build keeps its binaries under platforms/*/bin; Debian's are on PATH
            bins = sorted((root / "platforms").glob("*/bin"))
            bin_dir = bins[0] if bins else None
            of = OpenFOAM(root, bin_dir)
            if shutil.which("simpleFoam", path=str(bin_dir) if bin_dir else None):
                return of
    raise OpenFOAMMissingError(
        "OpenFOAM not found (looked for etc/controlDict and simpleFoam in "
        + ", ".join(str(c) for c in candidates)
        + "); "
        + INSTALL_HINT
    )
