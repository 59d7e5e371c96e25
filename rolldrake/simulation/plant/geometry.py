"""Planar geometry the hands are built with (`generated_hand`, `lift_hand`):
a unit vector at an angle (`unit`), the distance of a point from a segment
(`seg_point`) and between two segments (`seg_seg`), and a pose in the plane
as a RigidTransform (`pose`)."""

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix


def unit(angle) -> np.ndarray:
    """(cos angle, sin angle)."""
    return np.array([np.cos(angle), np.sin(angle)])


def seg_point(p, a, b) -> float:
    """Distance of point p from the segment a-b."""
    ab = b - a
    t = np.clip((p - a) @ ab / max(ab @ ab, 1e-300), 0.0, 1.0)
    return float(np.linalg.norm(p - a - t * ab))


def seg_seg(a, b, c, d) -> float:
    """Distance between the segments a-b and c-d (0 where they cross)."""

    def cross(u, v):
        return u[0] * v[1] - u[1] * v[0]

    d1, d2 = cross(b - a, c - a), cross(b - a, d - a)
    d3, d4 = cross(d - c, a - c), cross(d - c, b - c)
    if d1 * d2 < 0 and d3 * d4 < 0:
        return 0.0
    return min(seg_point(a, c, d), seg_point(b, c, d), seg_point(c, a, b), seg_point(d, a, b))


def pose(xy, angle) -> RigidTransform:
    """The plane pose at xy (z = 0) turned by `angle` about z."""
    return RigidTransform(RotationMatrix.MakeZRotation(float(angle)), [float(xy[0]), float(xy[1]), 0.0])
