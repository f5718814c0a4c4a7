"""Progress of long jobs and the command line's log output: one helper for every progress bar.

A terminal gets a tqdm bar. Anything else (a log file, ``nohup``, CI) gets plain lines through
the standard :mod:`logging` module (logger ``vortexfiber.progress``) at a steady interval
(:data:`DEFAULT_INTERVAL_S`, or the environment variable ``VORTEXFIBER_PROGRESS_INTERVAL`` in
seconds): what is done, the elapsed time and, with a known total, an estimate of the time left
(linear in the work done: a judgement, exact for cases of equal cost). Python code that never
configures logging keeps the tqdm bar wherever it runs (a notebook, a script); the command
line configures logging through :func:`configure_logging` (``--quiet``: warnings and errors
only, no progress; ``--verbose``: debug messages too).

This module imports nothing else of vortexfiber, so any layer may use it.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import threading
import time
from typing import Any

__all__ = [
    "DEFAULT_INTERVAL_S",
    "Progress",
    "add_logging_flags",
    "auto_enabled",
    "configure_logging",
    "progress_bar",
    "reset_logging",
    "verbosity_of",
]

#: seconds between two progress lines in a log (a judgement: often enough to see a job move,
#: rare enough that an hour-long job writes a few hundred lines)
DEFAULT_INTERVAL_S = 15.0
INTERVAL_ENV = "VORTEXFIBER_PROGRESS_INTERVAL"

LOGGER = logging.getLogger("vortexfiber")
PROGRESS_LOGGER = logging.getLogger("vortexfiber.progress")


def _interval() -> float:
    text = os.environ.get(INTERVAL_ENV, "")
    try:
        value = float(text)
    except ValueError:
        return DEFAULT_INTERVAL_S
    return value if value > 0 else DEFAULT_INTERVAL_S


def _clock(seconds: float) -> str:
    s = round(max(seconds, 0.0))
    h, rest = divmod(s, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


def _num(x: float) -> str:
    return f"{x:.4g}" if isinstance(x, float) and not float(x).is_integer() else f"{int(x)}"


class Progress:
    """What every bar offers: ``update``, ``n`` (settable), ``set_postfix(_str)``, ``close``.

    This base class does nothing (progress switched off, or ``--quiet``).
    """

    def __init__(self) -> None:
        self._n: float = 0

    @property
    def n(self) -> float:
        return self._n

    @n.setter
    def n(self, value: float) -> None:
        self._n = value

    def update(self, k: float = 1) -> None:
        self.n = self._n + k

    def refresh(self) -> None:
        pass

    def set_postfix(self, **values: Any) -> None:
        self.set_postfix_str(", ".join(f"{k}={v}" for k, v in values.items()))

    def set_postfix_str(self, text: str, refresh: bool = True) -> None:
        pass

    def close(self) -> None:
        pass

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class _TqdmProgress(Progress):
    def __init__(self, desc: str, total: float | None, unit: str, **tqdm_kwargs: Any) -> None:
        super().__init__()
        from tqdm.auto import tqdm  # a widget in a notebook, the text bar elsewhere

        kwargs: dict[str, Any] = {"file": sys.stderr, "dynamic_ncols": True, **tqdm_kwargs}
        self._bar = tqdm(total=total, desc=desc, unit=unit or "it", **kwargs)

    @property
    def n(self) -> float:
        return self._bar.n

    @n.setter
    def n(self, value: float) -> None:
        self._bar.n = value

    def update(self, k: float = 1) -> None:
        self._bar.update(k)

    def refresh(self) -> None:
        self._bar.refresh()

    def set_postfix_str(self, text: str, refresh: bool = True) -> None:
        self._bar.set_postfix_str(text, refresh=refresh)

    def close(self) -> None:
        self._bar.close()


class _LogProgress(Progress):
    """Plain lines: one every ``interval`` seconds (a heartbeat thread), and optionally one per
    update (``each_update``, for coarse units such as the cases of a sweep), and a last one."""

    def __init__(
        self, desc: str, total: float | None, unit: str, interval: float, each_update: bool
    ) -> None:
        super().__init__()
        self.desc, self.total, self.unit = desc, total, unit
        self.each_update = each_update
        self.postfix = ""
        self._emitted: float | None = None
        self._t0 = time.monotonic()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(
            target=self._beat, args=(interval,), name="vortexfiber-progress", daemon=True
        )
        self._thread.start()

    def line(self) -> str:
        elapsed = time.monotonic() - self._t0
        unit = f" {self.unit}" if self.unit else ""
        with self._lock:
            n, postfix = self._n, self.postfix
        if self.total:
            text = f"{self.desc}: {_num(n)}/{_num(self.total)}{unit} ({100 * n / self.total:.0f} %)"
            text += f", {_clock(elapsed)} elapsed"
            if 0 < n < self.total:
                text += f", about {_clock(elapsed * (self.total - n) / n)} left"
        else:
            text = f"{self.desc}: {_num(n)}{unit}, {_clock(elapsed)} elapsed"
        return f"{text}; {postfix}" if postfix else text

    def _emit(self) -> None:
        self._emitted = self._n
        PROGRESS_LOGGER.info(self.line())

    def _beat(self, interval: float) -> None:
        while not self._stop.wait(interval):
            self._emit()

    @property
    def n(self) -> float:
        return self._n

    @n.setter
    def n(self, value: float) -> None:
        with self._lock:
            self._n = value

    def update(self, k: float = 1) -> None:
        with self._lock:
            self._n += k
        if self.each_update:
            self._emit()

    def set_postfix_str(self, text: str, refresh: bool = True) -> None:
        with self._lock:
            self.postfix = text

    def close(self) -> None:
        if self._stop.is_set():
            return
        self._stop.set()
        self._thread.join(timeout=5.0)
        if not (self.each_update and self._emitted == self._n):
            PROGRESS_LOGGER.info(self.line())


def progress_bar(
    desc: str,
    total: float | None = None,
    unit: str = "",
    *,
    enabled: bool = True,
    each_update: bool = False,
    **tqdm_kwargs: Any,
) -> Progress:
    """A progress display for ``desc``: tqdm on a terminal, log lines otherwise, or nothing.

    Parameters
    ----------
    desc, total, unit
        What is counted (``total`` None: open-ended, a count and a rate).
    enabled : bool
        False: nothing at all.
    each_update : bool
        In a log, also one line per :meth:`Progress.update` (for a few coarse steps).
    **tqdm_kwargs
        Passed on to :class:`tqdm.tqdm` (``bar_format``, ``leave``); unused in a log.

    Nothing is shown when the ``vortexfiber`` logger is set above INFO (``--quiet``). On a
    terminal, or when logging was never configured (no handler anywhere, as in a plain
    script), the bar is tqdm's on stderr; otherwise lines go to ``vortexfiber.progress``.
    """
    if not enabled or not PROGRESS_LOGGER.isEnabledFor(logging.INFO):
        return Progress()
    if _isatty(sys.stderr) or not PROGRESS_LOGGER.hasHandlers():
        return _TqdmProgress(desc, total, unit, **tqdm_kwargs)
    return _LogProgress(desc, total, unit, _interval(), each_update)


def auto_enabled(progress: bool | None) -> bool:
    """``progress`` None ("automatic"): on a terminal, or where logging is configured (then
    as log lines); not in an unconfigured script writing to a file, which would get tqdm's
    carriage returns."""
    if progress is not None:
        return progress
    return _isatty(sys.stderr) or PROGRESS_LOGGER.hasHandlers()


def _isatty(stream: Any) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


# --------------------------------------------------------------------------------------------
# The command line's logging
# --------------------------------------------------------------------------------------------


class _StderrHandler(logging.StreamHandler):  # type: ignore[type-arg]
    """Writes to whatever ``sys.stderr`` is at the time (pytest's capture swaps it)."""

    def __init__(self) -> None:
        super().__init__(sys.stderr)

    @property  # type: ignore[override]
    def stream(self) -> Any:
        return sys.stderr

    @stream.setter
    def stream(self, value: Any) -> None:
        pass


_HANDLER: logging.Handler | None = None


def configure_logging(verbosity: int = 0) -> None:
    """Log lines of the ``vortexfiber`` loggers to stderr, with a time stamp.

    ``verbosity``: -1 warnings and errors only (no progress), 0 progress and information,
    1 also debug messages. Calling it again replaces the earlier setting.
    """
    global _HANDLER
    level = logging.WARNING if verbosity < 0 else logging.DEBUG if verbosity > 0 else logging.INFO
    if _HANDLER is not None:
        LOGGER.removeHandler(_HANDLER)
    handler = _StderrHandler()
    handler.setFormatter(
        logging.Formatter("%(asctime)s %(levelname)s %(message)s", datefmt="%Y-%m-%d %H:%M:%S")
    )
    LOGGER.addHandler(handler)
    LOGGER.setLevel(level)
    _HANDLER = handler


def reset_logging() -> None:
    """Undo :func:`configure_logging` (the command line does, on its way out)."""
    global _HANDLER
    if _HANDLER is not None:
        LOGGER.removeHandler(_HANDLER)
        _HANDLER = None
    LOGGER.setLevel(logging.NOTSET)


def add_logging_flags(parser: argparse.ArgumentParser, *, top: bool = True) -> None:
    """``--quiet`` and ``-v/--verbose`` on ``parser`` (skipping a flag it already has).

    On the top-level parser (``top``) they default to False; on a subcommand's parser they
    default to "not given", so that ``vortexfiber --quiet sweep ...`` and
    ``vortexfiber sweep ... --quiet`` mean the same.
    """
    taken = set(parser._option_string_actions)
    default: Any = False if top else argparse.SUPPRESS
    if "--quiet" not in taken:
        parser.add_argument(
            "--quiet",
            dest="log_quiet",
            action="store_true",
            default=default,
            help="warnings and errors only: no progress bar or progress lines",
        )
    if "--verbose" not in taken and "-v" not in taken:
        parser.add_argument(
            "-v",
            "--verbose",
            dest="log_verbose",
            action="store_true",
            default=default,
            help="also debug messages",
        )


def verbosity_of(args: argparse.Namespace) -> int:
    """-1, 0 or 1 from the flags of :func:`add_logging_flags` (``run -q`` counts as quiet)."""
    if getattr(args, "log_quiet", False) or getattr(args, "quiet", False):
        return -1
    return 1 if getattr(args, "log_verbose", False) else 0
