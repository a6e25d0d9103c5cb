"""The ankle's moving frame: the four linear fields of its load (paper eq. 5, docs/reference.md).

In the frame turning by theta(t) and heaving by h(t) every particle feels, with X = x - x_O,
Y = y - y_O from the pivot O,

    F = a ex + b ey + theta'' rot + theta'^2 rad,   a = -h'' sin(theta), b = -h'' cos(theta),
    ex = (1, 0), ey = (0, 1), rot = (Y, -X), rad = (X, Y),

so a model's frame loads are four fixed vectors, one per field, combined by the coefficients
of `dynamic.Motion.load_coefficients`. Every model (the 2D strip, the 3D plate, their water)
builds its loads from these fields.
"""

from __future__ import annotations

import numpy as np


def field_values(xy: np.ndarray, pivot) -> np.ndarray:
    """The four fields ex, ey, rot, rad at points xy (n, 2): (4, n, 2)."""
    X = xy[:, 0] - pivot[0]
    Y = xy[:, 1] - pivot[1]
    one, zero = np.ones_like(X), np.zeros_like(X)
    return np.stack([np.stack([one, zero], 1), np.stack([zero, one], 1),
                     np.stack([Y, -X], 1), np.stack([X, Y], 1)])


def field_loads(moments: np.ndarray, pivot) -> np.ndarray:
    """f_s = int rho F . v of the four fields, (4, 2 nn) interleaved, from the nodal moments
    (m0, mx, my) = int rho N_i (1, x, y) of `assembly.p2_moments` (exact: the fields are linear)."""
    m0, mx, my = moments
    X, Y = mx - pivot[0] * m0, my - pivot[1] * m0            # int rho N_i (x - xO), (y - yO)
    zero = np.zeros_like(m0)
    return np.stack([np.stack([m0, zero], 1), np.stack([zero, m0], 1),
                     np.stack([Y, -X], 1), np.stack([X, Y], 1)]).reshape(4, -1)
