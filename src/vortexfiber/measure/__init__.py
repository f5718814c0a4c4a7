"""Wrap angles measured on yarn micrographs (docs/measure.md).

- :func:`measure_image` / :func:`measure_files`: wrapper angle, handedness, core angle and
  diameter of the yarn in an image; ``measurements.csv`` for ``vortexfiber report --measured``,
  ``summary.json`` and ``overlay.png``;
- :func:`render_yarn` / :class:`YarnSpec`: synthetic yarn images with known answers;
- :func:`render_run`: the yarn a run's wrapper helix would make, rendered and measured back.

Needs scikit-image (``pip install 'vortexfiber[measure]'``); the import of this package does
not, the functions that read or segment images do.
"""

from .images import IMAGE_SUFFIXES, as_grey, read_image, write_image
from .mixture import AxialMixture, fit_axial_mixture, mode_seek
from .orientation import OrientationField, structure_tensor_orientation
from .outputs import (
    CSV_MARK,
    CSV_NAME,
    OVERLAY_NAME,
    RENDERED_NAME,
    SUMMARY_NAME,
    MeasureOutputs,
    measure_files,
    render_run,
    run_wrap_angle,
    summarize,
    write_outputs,
)
from .pipeline import (
    ImageMeasurement,
    Length,
    MeasureSettings,
    Reading,
    correct_projection,
    measure_image,
    parse_length,
    parse_yarn_axis,
)
from .synthetic import YarnSpec, hand_sign, render_yarn
from .yarn import YarnGeometry, find_yarn

__all__ = [
    "CSV_MARK",
    "CSV_NAME",
    "IMAGE_SUFFIXES",
    "OVERLAY_NAME",
    "RENDERED_NAME",
    "SUMMARY_NAME",
    "AxialMixture",
    "ImageMeasurement",
    "Length",
    "MeasureOutputs",
    "MeasureSettings",
    "OrientationField",
    "Reading",
    "YarnGeometry",
    "YarnSpec",
    "as_grey",
    "correct_projection",
    "find_yarn",
    "fit_axial_mixture",
    "hand_sign",
    "measure_files",
    "measure_image",
    "mode_seek",
    "parse_length",
    "parse_yarn_axis",
    "read_image",
    "render_run",
    "render_yarn",
    "run_wrap_angle",
    "structure_tensor_orientation",
    "summarize",
    "write_image",
    "write_outputs",
]
