"""The mount's axis chain as rotations: the geometry the simulated sky and the axis-error tools share.

``rotation`` is Rodrigues' matrix about a unit axis; ``tube`` is the tube's direction in the frame
that turns with axis 1, before axis 1 turns, for axis-2 angle a2, the axes' non-perpendicularity
npae and the collimation error coll (rad): axis 2 lies along (0, cos npae, sin npae).
"""

from __future__ import annotations

import math

import numpy as np


def rotation(axis, ang: float) -> np.ndarray:
    """Rodrigues rotation matrix about a unit axis."""
    x, y, z = axis / np.linalg.norm(axis)
    c, s = math.cos(ang), math.sin(ang)
    k = 1 - c
    return np.array([[c + x * x * k, x * y * k - z * s, x * z * k + y * s],
                     [y * x * k + z * s, c + y * y * k, y * z * k - x * s],
                     [z * x * k - y * s, z * y * k + x * s, c + z * z * k]])


def tube(a1: float, a2: float, npae: float, coll: float) -> np.ndarray:
    """Tube direction in the frame turning with axis 1, before axis 1 turns."""
    e1 = np.array([1.0, 0.0, 0.0])
    e2 = np.array([0.0, math.cos(npae), math.sin(npae)])
    e3 = np.cross(e1, e2)
    return math.cos(coll) * (math.cos(a2) * e1 + math.sin(a2) * e3) + math.sin(coll) * e2
