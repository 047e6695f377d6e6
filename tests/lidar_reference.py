"""The LiDAR's geometry in NumPy, an independent reference for the JAX scan (thesis eq 2.2, 3.30): the ray
grid's angles and the body-to-world rotation."""

from __future__ import annotations

import numpy as np

ELEVATION_DEG = np.linspace(-90.0, 90.0, 15)
AZIMUTH_DEG = -180.0 + 24.0 * np.arange(15)


def np_rotation(phi: float, theta: float, psi: float) -> np.ndarray:
    """Body-to-world R = R_z(psi) R_y(theta) R_x(phi) (eq 2.2)."""
    c, s = np.cos, np.sin
    rx = np.array([[1, 0, 0], [0, c(phi), -s(phi)], [0, s(phi), c(phi)]])
    ry = np.array([[c(theta), 0, s(theta)], [0, 1, 0], [-s(theta), 0, c(theta)]])
    rz = np.array([[c(psi), -s(psi), 0], [s(psi), c(psi), 0], [0, 0, 1]])
    return rz @ ry @ rx
