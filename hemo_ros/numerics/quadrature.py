"""Gauss-Legendre quadrature on the reference interval [-1, 1]."""
from __future__ import annotations

import numpy as np


def gauss_line(npoints: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre points and weights on [-1, 1].

    Parameters
    ----------
    npoints : int
        Number of points; the rule integrates polynomials of degree 2 npoints - 1 exactly.

    Returns
    -------
    points, weights : ndarray, shape (npoints,)
    """
    if npoints < 1:
        raise ValueError('`npoints` must be at least 1.')
    return np.polynomial.legendre.leggauss(npoints)
