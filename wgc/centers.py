"""Centres of a stability region: the WGC (eq. 11-12), as printed, area and stable-set centroids."""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from .errors import ParameterError, RegionError, shown

__all__ = ["CENTER_RULES", "project_on_line", "weighted_geometric_centre", "closed_polygon",
           "area_centroid", "stable_centroid"]

#: rule name -> label shown to users
CENTER_RULES = {
    "eq12": "WGC, eq. 11-12 (reflections on the real-root line)",
    "printed": "WGC as printed in the paper (reflections on 0)",
    "centroid": "area centroid of the closed region",
    "stable-centroid": "centroid of the exact stable set",
}


def check_rule(rule: str) -> str:
    if not isinstance(rule, str) or rule not in CENTER_RULES:
        raise ParameterError("center", f"must be one of {', '.join(CENTER_RULES)}, got {shown(rule)}")
    return rule


def project_on_line(g1, g2, line):
    """Orthogonal projection of points on the line ``c1 g1 + c2 g2 + c0 = 0``."""
    c1, c2, c0 = line
    t = (c1 * np.asarray(g1) + c2 * np.asarray(g2) + c0) / (c1 * c1 + c2 * c2)
    return np.asarray(g1) - c1 * t, np.asarray(g2) - c2 * t


def weighted_geometric_centre(g1, g2, line, *, as_printed: bool = False) -> tuple[float, float]:
    """Mean of the ``m`` boundary points and their ``m`` reflections on the real-root line
    (eq. 11-12: ``kd = sum(kd_j)/m``, ``kf = [sum(kf_j) + m kf*]/(2m)``).

    ``as_printed=True`` reflects on the parallel line through the origin instead; that is
    how the paper's printed ``kf = -1703`` arises (NOTES).
    """
    c1, c2, c0 = line
    p1, p2 = project_on_line(g1, g2, (c1, c2, 0.0 if as_printed else c0))
    return (float((np.sum(g1) + np.sum(p1)) / (2 * len(g1))),
            float((np.sum(g2) + np.sum(p2)) / (2 * len(g2))))


def closed_polygon(g1, g2, line) -> tuple[np.ndarray, np.ndarray]:
    """The closed region: the foot of the first point on the real-root line, the boundary
    points, the foot of the last point; the polygon closes along the line."""
    f1, f2 = project_on_line(np.array([g1[0], g1[-1]]), np.array([g2[0], g2[-1]]), line)
    x = np.concatenate([[f1[0]], g1, [f1[1]]])
    y = np.concatenate([[f2[0]], g2, [f2[1]]])
    return x, y


def area_centroid(g1, g2, line) -> tuple[float, float]:
    """Centroid of the area of the closed polygon (shoelace formula)."""
    x, y = closed_polygon(g1, g2, line)
    xs, ys = np.roll(x, -1), np.roll(y, -1)
    cross = x * ys - xs * y
    area = cross.sum() / 2
    if not abs(area) > 1e-12 * (np.ptp(x) * np.ptp(y) + 1e-300):
        raise RegionError("center", "the closed region has no area")
    return float(((x + xs) * cross).sum() / (6 * area)), float(((y + ys) * cross).sum() / (6 * area))


def stable_centroid(stable: np.ndarray, g1_axis: np.ndarray, g2_axis: np.ndarray,
                    near: tuple[float, float]) -> tuple[float, float]:
    """Centroid of the connected stable piece of a map that contains ``near`` (or, if
    ``near`` is unstable, the piece closest to it)."""
    labels, count = ndimage.label(stable)
    if count == 0:
        raise RegionError("center", "no stable gains in the mapped window")
    dx = (np.asarray(g1_axis) - near[0]) / np.ptp(g1_axis)
    dy = (np.asarray(g2_axis) - near[1]) / np.ptp(g2_axis)
    dist = np.where(labels > 0, dy[:, None] ** 2 + dx[None, :] ** 2, np.inf)
    mask = labels == labels.flat[np.argmin(dist)]
    cells = mask.sum()
    return (float(mask.sum(axis=0) @ np.asarray(g1_axis) / cells),
            float(mask.sum(axis=1) @ np.asarray(g2_axis) / cells))
