"""``vortexfiber measure``: images in; measurements.csv, summary.json and overlay.png out.

``measurements.csv`` has the layout that ``vortexfiber report --measured`` reads
(:func:`vortexfiber.analysis.read_measurements`): ``bobbin`` is the image's name without its
suffix, ``replicate`` the tile, ``angle_deg`` the tile's wrapper angle (acute, to the yarn
axis), ``image`` the file name, ``yarn`` the label given, and ``note`` the tile's position and
weight as ``tile=N;col_px=..;row_px=..;x_over_R=..;weight=..``. Its first comment line
``written by vortexfiber measure`` lets the report find ``overlay.png`` beside it.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from vortexfiber.errors import InputError, VortexfiberError

from .images import read_image, write_image
from .pipeline import ImageMeasurement, MeasureSettings, measure_image
from .synthetic import YarnSpec, render_yarn

__all__ = [
    "CSV_MARK",
    "CSV_NAME",
    "OVERLAY_NAME",
    "RENDERED_NAME",
    "SUMMARY_NAME",
    "MeasureOutputs",
    "measure_files",
    "render_run",
    "run_wrap_angle",
    "summarize",
    "write_outputs",
]

CSV_NAME = "measurements.csv"
SUMMARY_NAME = "summary.json"
OVERLAY_NAME = "overlay.png"
RENDERED_NAME = "rendered.png"
#: The first comment of a measurements.csv that ``vortexfiber measure`` wrote.
CSV_MARK = "written by vortexfiber measure"

HANDEDNESS_NOTE = (
    "Z: right-handed helix (the convention of vortexfiber.analysis); seen from the front with "
    "the yarn vertical, Z fibres run from lower left to upper right like the middle stroke of a "
    "Z, S fibres from upper left to lower right; signed angles from the axis to the fibre, "
    "counter-clockwise on the image, are negative for Z and positive for S"
)

PathLike = str | os.PathLike[str]


@dataclass(frozen=True)
class MeasureOutputs:
    """What :func:`write_outputs` wrote and the numbers behind it."""

    folder: Path
    csv: Path
    summary: Path
    overlay: Path
    results: tuple[ImageMeasurement, ...]
    data: dict[str, Any]


def _finite(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def _clean(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_clean(v) for v in obj]
    if isinstance(obj, float | np.floating):
        return _finite(float(obj))
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def summarize(results: Sequence[ImageMeasurement]) -> dict[str, Any]:
    """The pooled summary over images: every reading of every image, weighted (Kish)."""
    from .pipeline import _kish_interval

    sign = {"S": 1.0, "Z": -1.0}
    signed = np.array([rd.signed_angle_deg for r in results for rd in r.readings])
    w = np.array([rd.weight for r in results for rd in r.readings])
    hand = "S" if float(np.sum(w * signed)) >= 0 else "Z"
    x = sign[hand] * signed
    conf = results[0].settings.confidence
    mean, lo, hi, n_eff = _kish_interval(x, w, conf)
    wsum = np.array([sum(rd.weight for rd in r.readings) for r in results])
    core_signed = np.array([sign.get(r.core_handedness, 0.0) * r.core_angle_deg for r in results])
    core = float(np.sum(wsum * core_signed) / wsum.sum())
    diam_px = float(np.mean([r.diameter_px for r in results]))
    ps = results[0].settings.pixel_size_um
    from vortexfiber import __version__

    return _clean(
        {
            "wrapper_angle_deg": mean,
            "wrapper_angle_ci_deg": [lo, hi],
            "confidence": conf,
            "handedness": hand,
            "handedness_convention": HANDEDNESS_NOTE,
            "yarn_diameter_um": None if ps is None else diam_px * ps,
            "yarn_diameter_px": diam_px,
            "core_angle_deg": abs(core),
            "core_handedness": "" if abs(core) < 0.05 else ("S" if core > 0 else "Z"),
            "n_readings": int(x.size),
            "n_effective_readings": n_eff,
            "n_images": len(results),
            "images": [r.as_dict() for r in results],
            "settings": results[0].settings.as_dict(),
            "angle_reference": "the yarn axis; angles corrected for the cylinder's projection, "
            "tan(alpha) = tan(beta) / sqrt(1 - (x/R)^2)",
            "software": f"vortexfiber {__version__}",
        }
    )


def _labels(results: Sequence[ImageMeasurement]) -> list[str]:
    stems = [Path(r.name).stem or f"image{i + 1}" for i, r in enumerate(results)]
    out: list[str] = []
    for i, s in enumerate(stems):
        out.append(s if stems.count(s) == 1 else f"{s}-{i + 1}")
    return out


def _csv_text(results: Sequence[ImageMeasurement], yarn: str, comments: Sequence[str] = ()) -> str:
    buf = io.StringIO()
    buf.write(f"# {CSV_MARK} (docs/measure.md); files {OVERLAY_NAME}, {SUMMARY_NAME}.\n")
    buf.write(
        "# angle_deg: acute angle (deg) between the wrapper fibres and the yarn axis in one "
        "tile, corrected for the cylinder's projection; bobbin: the image; replicate: the tile.\n"
    )
    for c in comments:
        buf.write(f"# {c}\n")
    wr = csv.writer(buf, lineterminator="\n")
    wr.writerow(["bobbin", "replicate", "angle_deg", "yarn", "image", "note"])
    for label, r in zip(_labels(results), results, strict=True):
        for rd in r.readings:
            note = (
                f"tile={rd.tile};col_px={rd.col_px:.1f};row_px={rd.row_px:.1f};"
                f"x_over_R={rd.x_over_r:+.2f};weight={rd.weight:.4g};hand={r.handedness}"
            )
            wr.writerow([label, rd.tile, f"{rd.angle_deg:.3f}", yarn, r.name, note])
    return buf.getvalue()


def write_outputs(
    images: Sequence[npt.ArrayLike],
    results: Sequence[ImageMeasurement],
    out: PathLike,
    *,
    yarn: str = "",
    extra: dict[str, Any] | None = None,
    comments: Sequence[str] = (),
) -> MeasureOutputs:
    """Write ``measurements.csv``, ``summary.json`` and ``overlay.png`` into ``out``.

    Each file is written to a temporary name and renamed when complete, so that no file is
    left half-written under its final name.
    """
    from vortexfiber.results import atomic_output

    from .overlay import overlay_figure

    folder = Path(out)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create output folder {folder}: {exc.strerror}") from None
    data = summarize(results)
    if extra:
        data.update(_clean(extra))
    data["files"] = [CSV_NAME, SUMMARY_NAME, OVERLAY_NAME, *data.get("files", [])]
    fig = overlay_figure(images, results)
    paths = {n: folder / n for n in (CSV_NAME, SUMMARY_NAME, OVERLAY_NAME)}
    try:
        with (
            atomic_output(paths[CSV_NAME], replace=False) as t_csv,
            atomic_output(paths[SUMMARY_NAME], replace=False) as t_sum,
            atomic_output(paths[OVERLAY_NAME], replace=False) as t_png,
        ):
            t_csv.write_text(_csv_text(results, yarn, comments), encoding="utf-8")
            t_sum.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
            fig.savefig(t_png, format="png", dpi=110)
        # the CSV last: a folder with measurements.csv has its overlay and summary
        os.replace(t_png, paths[OVERLAY_NAME])
        os.replace(t_sum, paths[SUMMARY_NAME])
        os.replace(t_csv, paths[CSV_NAME])
    except OSError as exc:
        raise VortexfiberError(f"cannot write the measurement files in {folder}: {exc}") from None
    return MeasureOutputs(
        folder=folder,
        csv=paths[CSV_NAME],
        summary=paths[SUMMARY_NAME],
        overlay=paths[OVERLAY_NAME],
        results=tuple(results),
        data=data,
    )


def measure_files(
    paths: Sequence[PathLike],
    out: PathLike,
    settings: MeasureSettings | None = None,
    *,
    yarn: str = "",
) -> MeasureOutputs:
    """Measure image files and write the outputs (``vortexfiber measure IMAGE ... -o OUT``).

    All images are read and measured before anything is written: a bad image leaves ``out``
    as it was.
    """
    if not paths:
        raise InputError("give at least one image (PNG, JPEG or TIFF)")
    st = settings if settings is not None else MeasureSettings()
    images = [read_image(p) for p in paths]
    results = [measure_image(g, st, name=Path(p).name) for p, g in zip(paths, images, strict=True)]
    return write_outputs(images, results, out, yarn=yarn)


# --------------------------------------------------------------------------- from a run


def _weighted_angle(sections: Sequence[dict[str, Any]], key: str) -> float | None:
    num = den = 0.0
    for sec in sections:
        a, length = sec.get(key), sec.get("wrapped_length_m")
        if a is None or length is None or not math.isfinite(float(a)) or float(length) <= 0:
            continue
        num += float(a) * float(length)
        den += float(length)
    return num / den if den > 0 else None


def run_wrap_angle(run: PathLike, angle: str = "wrap") -> tuple[float, str, str]:
    """The wrapper angle and handedness of a run's fibre on the spindle.

    The angle is the mean over the cone sections weighted by the fibre length on each
    (``wrap``: to the cone generatrix, the paper's wrap angle; ``helix``: to the spindle axis),
    read from ``summary.json`` or, without it, from the ``wrap_metrics`` attribute of
    ``result.nc``. The handedness is the run's ``helix`` (Z when the run has none).

    Returns
    -------
    angle_deg, handedness, source
        ``source`` names the file it came from.
    """
    if angle not in ("wrap", "helix"):
        raise InputError(f"the run's angle must be wrap or helix; got {angle!r}")
    folder = Path(run)
    if not folder.is_dir():
        raise InputError(f"run folder {folder} does not exist (give a folder of 'vortexfiber run')")
    key = "wrap_angle_deg" if angle == "wrap" else "helix_angle_deg"
    summary = folder / "summary.json"
    hand: str | None = None
    sections: list[dict[str, Any]] = []
    source = ""
    if summary.is_file():
        try:
            data = json.loads(summary.read_text(encoding="utf-8"))
        except (OSError, ValueError, UnicodeDecodeError):
            data = {}
        sections = list((data.get("wrap") or {}).get("sections") or [])
        hand = data.get("helix")
        source = str(summary)
    if _weighted_angle(sections, key) is None:
        nc = folder / "result.nc"
        if not nc.is_file():
            raise InputError(f"{folder} holds neither summary.json nor result.nc of a run")
        from vortexfiber.results import read_result

        attrs = read_result(nc).attrs
        try:
            wm = json.loads(attrs.get("wrap_metrics", "{}"))
        except (TypeError, ValueError):
            wm = {}
        sections = list(wm.get("sections") or [])
        source = str(nc)
        if hand is None:
            leads = [(s.get("lead_m"), s.get("wrapped_length_m")) for s in sections]
            adv = sum(float(lm) * float(wl) for lm, wl in leads if lm is not None and wl)
            hand = "Z" if adv > 0 else ("S" if adv < 0 else None)
    a = _weighted_angle(sections, key)
    if a is None or not 0.0 < a < 90.0:
        raise InputError(
            f"{folder}: the run has no fibre on the spindle surface, so no wrap angle to render"
        )
    return float(a), (hand if hand in ("S", "Z") else "Z"), source


def render_run(
    run: PathLike,
    out: PathLike,
    settings: MeasureSettings | None = None,
    *,
    angle: str = "wrap",
    spec: YarnSpec | None = None,
) -> MeasureOutputs:
    """Render the yarn a run's wrapper helix would make and measure it back.

    The run's angle and handedness (:func:`run_wrap_angle`) go into a synthetic yarn
    (:func:`vortexfiber.measure.render_yarn`, the other settings of ``spec`` or its defaults);
    the image is written as ``OUT/rendered.png`` (8 bit), read back and measured like any
    micrograph. ``summary.json`` gets a ``render`` entry with the run's angle and the
    difference.
    """
    a, hand, source = run_wrap_angle(run, angle)
    sp = (spec if spec is not None else YarnSpec()).with_(wrap_angle_deg=a, handedness=hand)
    folder = Path(out)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create output folder {folder}: {exc.strerror}") from None
    from vortexfiber.results import atomic_output

    img_path = folder / RENDERED_NAME
    with atomic_output(img_path) as tmp:
        write_image(tmp, render_yarn(sp), extension=".png")
    st = settings if settings is not None else MeasureSettings()
    grey = read_image(img_path)
    res = measure_image(grey, st, name=RENDERED_NAME)
    extra = {
        "render": {
            "run": str(Path(run)),
            "source": source,
            "angle": angle,
            "run_angle_deg": a,
            "run_handedness": hand,
            "measured_minus_run_deg": res.wrapper_angle_deg - a,
            "yarn_spec": sp.as_dict(),
        },
        "files": [RENDERED_NAME],
    }
    return write_outputs(
        [grey],
        [res],
        folder,
        extra=extra,
        comments=[f"Rendered from the run {Path(run)} ({angle} angle {a:.2f} deg, {hand})."],
    )
