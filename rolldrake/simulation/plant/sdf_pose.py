"""Poses computed with the arithmetic of Drake's SDFormat parser, so that a
hand built with the plant's API (`generated_hand.add_generated_hand`) and the
same hand parsed from its SDF file (`hand_file.hand_sdf`) are the same plant
to the bit (docs/decisions/hand-file-round-trip.md).

The parser (Drake 1.51, sdformat 16, gz-math 9) turns `<pose>x y z r p y</pose>`
into a gz::math::Pose3d (a quaternion from the Euler angles, normalized),
resolves a frame relative to another by composing the pose graph's edges to
the model frame and then `X_MR.Inverse() * X_MF` (sdf::resolvePose), and
hands Drake `RigidTransform(Quaternion(w, x, y, z), p)`. `GzPose` repeats
gz::math's Quaternion and Pose3 operations term by term, in the same order
(Python floats are IEEE doubles and math.cos / math.sin are the C library's,
which gz-math calls too); `resolve` repeats sdf::resolvePose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RigidTransform


def _qmul(a, b):
    """gz::math::Quaternion operator* (w, x, y, z)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def _qinv(q):
    """gz::math::Quaternion::Inverse (divides by the squared norm)."""
    w, x, y, z = q
    s = w * w + x * x + y * y + z * z
    if abs(s) <= 1e-6:  # gz::math::equal's default tolerance
        return (1.0, 0.0, 0.0, 0.0)
    return (w / s, -x / s, -y / s, -z / s)


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _qrot(q, v):
    """gz::math::Quaternion operator*(Vector3): v + 2w (u x v) + 2 u x (u x v)."""
    u = q[1:]
    uv = _cross(u, v)
    uuv = _cross(u, uv)
    uv = tuple(c * (2.0 * q[0]) for c in uv)
    uuv = tuple(c * 2.0 for c in uuv)
    return tuple((v[i] + uv[i]) + uuv[i] for i in range(3))


@dataclass(frozen=True)
class GzPose:
    """gz::math::Pose3d: position p and quaternion q = (w, x, y, z)."""

    p: tuple = (0.0, 0.0, 0.0)
    q: tuple = (1.0, 0.0, 0.0, 0.0)

    @staticmethod
    def from_xyz_rpy(x, y, z, roll, pitch, yaw) -> GzPose:
        """Pose3d(x, y, z, roll, pitch, yaw): Quaternion::SetFromEuler, then Normalize."""
        phi, the, psi = roll / 2.0, pitch / 2.0, yaw / 2.0
        c, s = math.cos, math.sin
        w = c(phi) * c(the) * c(psi) + s(phi) * s(the) * s(psi)
        qx = s(phi) * c(the) * c(psi) - c(phi) * s(the) * s(psi)
        qy = c(phi) * s(the) * c(psi) + s(phi) * c(the) * s(psi)
        qz = c(phi) * c(the) * s(psi) - s(phi) * s(the) * c(psi)
        n = math.sqrt(w * w + qx * qx + qy * qy + qz * qz)
        q = (1.0, 0.0, 0.0, 0.0) if abs(n) <= 1e-6 else (w / n, qx / n, qy / n, qz / n)
        return GzPose((float(x), float(y), float(z)), q)

    def __mul__(self, other: GzPose) -> GzPose:
        """Pose3 operator*: (other.CoordPositionAdd(self), self.q * other.q)."""
        tmp = (0.0, *other.p)
        tmp = _qmul(self.q, _qmul(tmp, _qinv(self.q)))
        p = (self.p[0] + tmp[1], self.p[1] + tmp[2], self.p[2] + tmp[3])
        return GzPose(p, _qmul(self.q, other.q))

    def inverse(self) -> GzPose:
        """Pose3::Inverse: (inv * (p * -1), inv)."""
        inv = _qinv(self.q)
        return GzPose(_qrot(inv, tuple(c * -1.0 for c in self.p)), inv)

    def rigid_transform(self) -> RigidTransform:
        """Drake's ToRigidTransform (detail_ignition.cc)."""
        return RigidTransform(Quaternion(*self.q), list(self.p))


def planar_pose(x=0.0, y=0.0, yaw=0.0) -> GzPose:
    """The Pose3d of `<pose>x y 0 0 0 yaw</pose>`."""
    return GzPose.from_xyz_rpy(x, y, 0.0, 0.0, 0.0, yaw)


def root_pose(edges: list[GzPose]) -> GzPose:
    """sdf::resolvePoseRelativeToRoot: the pose of a frame in the model frame
    from the edges of the pose graph, the frame's own edge first."""
    pose = GzPose()
    for e in edges:
        pose = e * pose
    return pose


def resolve(frame: list[GzPose], relative_to: list[GzPose]) -> RigidTransform:
    """sdf::resolvePose then Drake's ToRigidTransform: the frame with edges
    `frame` relative to the one with edges `relative_to` (both as in `root_pose`)."""
    return (root_pose(relative_to).inverse() * root_pose(frame)).rigid_transform()
