"""Mattiasson (1981) cantilever under a dead tip load: values and convergence order."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vortexfiber.validation.cases import MATTIASSON, mattiasson_tip


@pytest.mark.parametrize("load", sorted(MATTIASSON))
def test_tip_within_1e3_at_50_elements(load: int) -> None:
    v, u, th = MATTIASSON[load]
    cv, cu, cth = mattiasson_tip(float(load), 50)
    assert abs(cv - v) / v < 1e-3
    assert abs(cu - u) / u < 1e-3
    assert abs(cth - th) / th < 1e-3
    # the converged model is far better than the acceptance bound
    assert abs(cv - v) / v < 2e-4


def test_observed_order_of_convergence_is_two() -> None:
    # errors against a fine-mesh solution (the table's five digits would floor the errors)
    fine = np.array(mattiasson_tip(10.0, 640))
    ref = np.array(MATTIASSON[10])
    assert np.all(np.abs(fine - ref) / ref < 2e-5)
    errs = []
    for n in (5, 10, 20, 40):
        errs.append(np.abs(np.array(mattiasson_tip(10.0, n)) - fine))
    errs = np.array(errs)
    orders = np.log2(errs[:-1] / errs[1:])
    # every quantity, every refinement: second order
    assert np.all(orders > 1.9), orders
    slope = np.polyfit(np.log([5, 10, 20, 40]), np.log(errs[:, 0]), 1)[0]
    assert math.isclose(-slope, 2.0, abs_tol=0.1)
