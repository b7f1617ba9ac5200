"""Closed-form inverse of the filter's small innovation covariances (`fusion.PositionFilter`)."""
from __future__ import annotations

import numpy as np


def inv_small(S: np.ndarray) -> np.ndarray:
    """Inverse of a 1x1 or 2x2 innovation covariance in closed form (LAPACK's call overhead is
    most of the cost at this size)."""
    if S.shape == (1, 1) and S[0, 0] != 0.0:
        return 1.0 / S
    a, b, c, d = S.ravel().tolist() if S.shape == (2, 2) else (0.0,) * 4
    det = a * d - b * c
    if det == 0.0:                            # another size, or singular: LAPACK (and its error)
        return np.linalg.inv(S)
    return np.array([[d / det, -b / det], [-c / det, a / det]])
