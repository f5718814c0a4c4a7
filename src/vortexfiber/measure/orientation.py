r"""Local orientation of a grey image by the gradient structure tensor.

The structure tensor of Bigün & Granlund (1987) and Jähne (Digital Image Processing, ch. 13):

.. math::

    J = G_\rho * (\nabla I \, \nabla I^T), \qquad
    \nabla I = (\partial_x G_\sigma * I, \; \partial_y G_\sigma * I)

with Gaussian-derivative gradients at the derivative scale ``sigma`` and a Gaussian window of
the integration scale ``rho`` (Rao & Schunck 1991 average the doubled gradient angle the same
way). The gradients are derivatives of a Gaussian (:func:`scipy.ndimage.gaussian_filter` with
``order=1``), not Sobel differences: finite differences bias the orientation towards the pixel
axes (Jähne, ch. 13). The dominant gradient direction has the doubled angle
``2 theta_g = atan2(2 J_xy, J_xx - J_yy)``; a fibre (a line) runs across its gradient, at
``theta = theta_g + 90 deg``. The coherence ``c = sqrt((J_xx - J_yy)^2 + 4 J_xy^2) /
(J_xx + J_yy) = (l1 - l2) / (l1 + l2)`` (eigenvalues l1 >= l2) is 1 for one straight line
pattern and 0 for isotropic texture or noise.

Angles are counted counter-clockwise from the image's x axis with y up (row index down).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy import ndimage

from vortexfiber.errors import InputError

__all__ = ["OrientationField", "structure_tensor_orientation"]

FloatArray = npt.NDArray[np.floating]


@dataclass(frozen=True, eq=False)
class OrientationField:
    """Line orientation and coherence per pixel.

    Attributes
    ----------
    doubled : ndarray of complex, shape (rows, cols)
        ``exp(2 i theta)`` of the line orientation theta (counter-clockwise from x, y up), the
        axial (doubled-angle) representation: theta and theta + 180 deg are the same line.
    coherence : ndarray, shape (rows, cols)
        ``(l1 - l2) / (l1 + l2)`` in [0, 1] (0 where the image is flat).
    energy : ndarray, shape (rows, cols)
        ``l1 + l2 = J_xx + J_yy``, the windowed squared gradient.
    sigma, rho : float
        The derivative and integration scales (px).
    """

    doubled: npt.NDArray[np.complexfloating]
    coherence: FloatArray
    energy: FloatArray
    sigma: float
    rho: float

    @property
    def angle_deg(self) -> FloatArray:
        """Line orientation theta in (-90, 90] deg."""
        a = 0.5 * np.degrees(np.angle(self.doubled))
        return np.where(a <= -90.0, a + 180.0, a)


def structure_tensor_orientation(
    image: npt.ArrayLike, sigma: float = 1.0, rho: float = 2.0
) -> OrientationField:
    """Orientation field of an image (module docstring).

    Parameters
    ----------
    image : array_like, shape (rows, cols)
        Grey levels.
    sigma : float, optional
        Derivative scale (px), the standard deviation of the Gaussian whose derivative gives
        the gradient. Default 1.
    rho : float, optional
        Integration scale (px), the standard deviation of the window. Default 2.

    Returns
    -------
    OrientationField
    """
    img = np.asarray(image, dtype=np.float32)
    if img.ndim != 2:
        raise InputError(f"the image must be 2-D grey levels; got shape {img.shape}")
    for name, v in (("sigma", sigma), ("rho", rho)):
        if not (np.isfinite(v) and v > 0.0):
            raise InputError(f"the structure tensor's {name} must be > 0 px; got {v!r}")
    # d/dx along columns; d/dy with y up is minus d/drow
    gx = ndimage.gaussian_filter(img, sigma, order=(0, 1))
    gy = -ndimage.gaussian_filter(img, sigma, order=(1, 0))
    jxx = ndimage.gaussian_filter(gx * gx, rho)
    jyy = ndimage.gaussian_filter(gy * gy, rho)
    jxy = ndimage.gaussian_filter(gx * gy, rho)
    diff = jxx - jyy
    energy = jxx + jyy
    # the line's doubled angle is the gradient's plus 180 deg: exp(2i(theta_g + 90)) = -exp(..)
    c = -(diff + 2j * jxy)
    mag = np.abs(c)
    with np.errstate(invalid="ignore", divide="ignore"):
        doubled = np.where(mag > 0, c / mag, 1.0 + 0.0j).astype(np.complex64)
        coherence = np.where(energy > 0, mag / energy, 0.0).astype(np.float32)
    return OrientationField(
        doubled=doubled,
        coherence=np.clip(coherence, 0.0, 1.0),
        energy=energy,
        sigma=float(sigma),
        rho=float(rho),
    )
