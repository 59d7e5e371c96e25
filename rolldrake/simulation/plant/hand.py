"""Planar hands: fingers as serial chains of revolute joints in the x-y plane,
read from a finalized MultibodyPlant whatever built them (an SDF hand file or
`generated_hand.add_generated_hand`), with their kinematics and the inverse
kinematics that puts a pad tangent to its disc.

Conventions (docs/decisions/hands-and-physical-numbers.md): finger `f` of the grasp file is the model
instance whose name is `f` or ends in `::f`; its joints form one chain from a
body welded to the world; the distal link carries the pad, whose surface is
the link's x axis (y = 0) with outward normal +y; the chain's nominal posture
is the middle of its joint limits (0 where a joint has none).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Box
from pydrake.multibody.tree import RevoluteJoint

from rolldrake.analysis.grasp import Grasp
from rolldrake.inputs.errors import InputError

#: Tolerance of the check that a hand's chain is planar (m and rad).
PLANAR_TOL = 1e-9


class HandError(InputError):
    """A hand does not fit the grasp or the conventions; the message names the finger."""


def planar(X) -> np.ndarray:
    """(x, y, angle) of a RigidTransform that turns about z only; None otherwise."""
    R = X.rotation().matrix()
    if abs(R[2, 2] - 1.0) > PLANAR_TOL:
        return None
    return np.array([X.translation()[0], X.translation()[1], np.arctan2(R[1, 0], R[0, 0])])


def compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Planar transform a * b, each (x, y, angle)."""
    c, s = np.cos(a[2]), np.sin(a[2])
    return np.array([a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], a[2] + b[2]])


@dataclass(frozen=True)
class PlanarFinger:
    """One finger: s >= 2 revolute joints about z from a welded base.

    base: world (x, y, angle) of joint 1's frame on its parent; links[k]: the
    fixed planar transform from joint k's moving frame to joint k+1's frame
    (the last: to the distal link's frame); q, v: indices of the joints in the
    plant's positions and velocities; pad: the pad's extent along the distal x
    axis (None when its geometry is not a box)."""

    name: str
    joints: tuple[str, ...]
    q: np.ndarray
    v: np.ndarray
    base: np.ndarray
    links: np.ndarray
    distal: object  # RigidBody
    pad: tuple[float, float] | None
    q_lower: np.ndarray
    q_upper: np.ndarray

    @property
    def s(self) -> int:
        return len(self.joints)

    @property
    def q_nominal(self) -> np.ndarray:
        """The middle of the joint limits (0 where a limit is infinite)."""
        lo, hi = self.q_lower, self.q_upper
        mid = np.where(np.isfinite(lo) & np.isfinite(hi), 0.5 * (lo + hi), 0.0)
        return np.clip(mid, lo, hi)

    def chain(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Joint origins (s x 2) and the distal frame (x, y, angle) at joint angles q."""
        T = self.base.copy()
        o = np.empty((self.s, 2))
        for k in range(self.s):
            o[k] = T[:2]
            T = compose(compose(T, np.array([0.0, 0.0, q[k]])), self.links[k])
        return o, T

    def pad_residual(self, q: np.ndarray, P: np.ndarray, n: np.ndarray) -> np.ndarray:
        """[angle of the pad normal - angle of n (wrapped), n . (P - pad origin)]:
        zero when the pad line passes through P with outward normal n."""
        _, T = self.chain(q)
        d = T[2] + np.pi / 2 - np.arctan2(n[1], n[0])
        return np.array([(d + np.pi) % (2 * np.pi) - np.pi, n @ (P - T[:2])])

    def pad_tangent_ik(self, P: np.ndarray, n: np.ndarray, q_start: np.ndarray) -> np.ndarray:
        """Joint angles putting the pad tangent at P with outward normal n
        (pointing at the object), nearest to q_start: damped Newton
        (Levenberg-Marquardt) steps of least norm on the two conditions of
        `pad_residual` (a 2-link finger has isolated solutions, a redundant
        one a family; the step nearest to q_start picks one). Angles are
        brought into the joint limits by whole turns. Raises HandError when
        out of reach, off the pad or outside the joint limits."""
        q = np.array(q_start, float)
        lam = 1e-6
        res = self.pad_residual(q, P, n)
        for _ in range(200):
            if np.abs(res).max() < 1e-12:
                break
            J = np.empty((2, self.s))
            for k in range(self.s):
                dq = np.zeros(self.s)
                dq[k] = 1e-7
                J[:, k] = (self.pad_residual(q + dq, P, n) - self.pad_residual(q - dq, P, n)) / 2e-7
            step = J.T @ np.linalg.solve(J @ J.T + lam * np.eye(2), res)
            trial = self.pad_residual(q - step, P, n)
            if np.abs(trial).max() < np.abs(res).max():
                q, res, lam = q - step, trial, max(lam / 10, 1e-12)
            else:
                lam *= 10
        else:
            raise HandError(f"finger {self.name}: cannot put the pad tangent to the object (out of reach)")
        turns = np.round((np.clip(q, self.q_lower, self.q_upper) - q) / (2 * np.pi))
        q = q + 2 * np.pi * np.where(np.isfinite(turns), turns, 0.0)
        _, T = self.chain(q)
        s = (P - T[:2]) @ np.array([np.cos(T[2]), np.sin(T[2])])
        if self.pad is not None and not (self.pad[0] <= s <= self.pad[1]):
            raise HandError(
                f"finger {self.name}: the contact point is off the pad ({s:.4g} m along it, pad "
                f"{self.pad[0]:.4g}..{self.pad[1]:.4g} m)"
            )
        if np.any(q < self.q_lower - 1e-9) or np.any(q > self.q_upper + 1e-9):
            raise HandError(
                f"finger {self.name}: the pose touching the object is outside the joint limits (q = "
                f"{np.round(np.degrees(q), 1).tolist()} deg)"
            )
        return q


@dataclass(frozen=True)
class DiscObject:
    name: str
    body: object  # RigidBody
    q: int  # index of x in the plant's q (then y, phi)
    v: int
    radius: float
    mass: float


@dataclass(frozen=True)
class Hand:
    """The plant's hand and objects, in the grasp's orders."""

    fingers: tuple[PlanarFinger, ...]  # grasp.finger_contacts order
    objects: tuple[DiscObject, ...]  # grasp.objects order
    actuated_v: np.ndarray  # velocity index driven by each actuator, actuator order

    @property
    def start(self) -> np.ndarray:
        """finger j's joints are start[j] .. start[j+1]-1 of the flat joint arrays."""
        return np.concatenate([[0], np.cumsum([f.s for f in self.fingers])]).astype(np.int64)

    @property
    def finger_q(self) -> np.ndarray:
        return np.concatenate([f.q for f in self.fingers]).astype(np.int64)

    @property
    def finger_v(self) -> np.ndarray:
        return np.concatenate([f.v for f in self.fingers]).astype(np.int64)

    @property
    def object_q(self) -> np.ndarray:
        return np.array([d.q + k for d in self.objects for k in range(3)], np.int64)

    @property
    def object_v(self) -> np.ndarray:
        return np.array([d.v + k for d in self.objects for k in range(3)], np.int64)


def finger_instance(plant, name: str, exclude=()):
    """The model instance of finger `name` (named `name` or `...::name`),
    other than the instances in `exclude` (the objects')."""
    found = [
        i
        for i in _instances(plant)
        if int(i) not in exclude
        and (plant.GetModelInstanceName(i) == name or plant.GetModelInstanceName(i).endswith(f"::{name}"))
    ]
    if len(found) != 1:
        raise HandError(
            f"finger {name}: {'no' if not found else len(found)} model instance{'s' if found else ''} named {name!r} "
            f"or '...::{name}'"
        )
    return found[0]


def _instances(plant):
    from pydrake.multibody.tree import ModelInstanceIndex

    return [ModelInstanceIndex(i) for i in range(plant.num_model_instances())]


def describe_finger(plant, scene_graph, name: str, exclude=()) -> PlanarFinger:
    """Read finger `name` from the finalized plant and check it is a planar
    serial chain of at least two actuated revolute joints from a welded base."""
    inst = finger_instance(plant, name, exclude)
    joints = [plant.get_joint(j) for j in plant.GetJointIndices(inst)]
    moving = [j for j in joints if j.num_velocities() > 0]
    if any(not isinstance(j, RevoluteJoint) for j in moving):
        raise HandError(f"finger {name}: every moving joint must be revolute")
    if len(moving) < 2:
        raise HandError(f"finger {name}: a planar finger needs at least two joints (Section IX), it has {len(moving)}")
    children = {int(j.child_body().index()): j for j in moving}
    parents = {int(j.parent_body().index()) for j in moving}
    firsts = [j for j in moving if int(j.parent_body().index()) not in children]
    if len(firsts) != 1 or len(parents) != len(moving):
        raise HandError(f"finger {name}: the joints must form one serial chain")
    chain = [firsts[0]]
    by_parent = {int(j.parent_body().index()): j for j in moving}
    while int(chain[-1].child_body().index()) in by_parent:
        chain.append(by_parent[int(chain[-1].child_body().index())])
    welded = {int(b.index()) for b in plant.GetBodiesWeldedTo(plant.world_body())}
    if int(chain[0].parent_body().index()) not in welded:
        raise HandError(f"finger {name}: its first joint's parent must be welded to the world")
    ctx = plant.CreateDefaultContext()
    base = planar(plant.CalcRelativeTransform(ctx, plant.world_frame(), chain[0].frame_on_parent()))
    links = []
    for k, j in enumerate(chain):
        X_CM = j.frame_on_child().GetFixedPoseInBodyFrame()
        T = X_CM.inverse()
        if k + 1 < len(chain):
            T = T.multiply(chain[k + 1].frame_on_parent().GetFixedPoseInBodyFrame())
        T2 = planar(T)
        axis = j.revolute_axis()
        if base is None or T2 is None or abs(axis[2] - 1.0) > PLANAR_TOL:
            raise HandError(f"finger {name}: joint {j.name()} must turn about +z in the x-y plane")
        links.append(T2)
    distal = chain[-1].child_body()
    actuated = {int(plant.get_joint_actuator(a).joint().index()) for a in plant.GetJointActuatorIndices(inst)}
    missing = [j.name() for j in chain if int(j.index()) not in actuated]
    if missing:
        raise HandError(f"finger {name}: joint {', '.join(missing)} has no actuator")
    finger = PlanarFinger(
        name=name,
        joints=tuple(j.name() for j in chain),
        q=np.array([j.position_start() for j in chain], np.int64),
        v=np.array([j.velocity_start() for j in chain], np.int64),
        base=base,
        links=np.array(links),
        distal=distal,
        pad=_pad_extent(plant, scene_graph, distal, name),
        q_lower=np.array([j.position_lower_limits()[0] for j in chain]),
        q_upper=np.array([j.position_upper_limits()[0] for j in chain]),
    )
    _check_chain(plant, ctx, finger)
    return finger


def _pad_extent(plant, scene_graph, body, name):
    """The pad's extent along the distal x axis, from its (one) collision box."""
    inspector = scene_graph.model_inspector()
    ids = plant.GetCollisionGeometriesForBody(body)
    if len(ids) != 1:
        raise HandError(
            f"finger {name}: the distal link {body.name()} must carry exactly one collision geometry (the pad), it has "
            f"{len(ids)}"
        )
    shape = inspector.GetShape(ids[0])
    if not isinstance(shape, Box):
        return None
    x = inspector.GetPoseInFrame(ids[0]).translation()[0]
    return (x - shape.width() / 2, x + shape.width() / 2)


def _check_chain(plant, ctx, f: PlanarFinger) -> None:
    """The closed-form chain equals the plant's kinematics (at a random pose)."""
    q = np.random.default_rng(0).uniform(-1.0, 1.0, f.s)
    plant.SetPositions(ctx, np.zeros(plant.num_positions()))
    x = plant.GetPositions(ctx)
    x[f.q] = q
    plant.SetPositions(ctx, x)
    want = planar(plant.EvalBodyPoseInWorld(ctx, f.distal))
    _, T = f.chain(q)
    d = want - T if want is not None else np.ones(3)
    d[2] = (d[2] + np.pi) % (2 * np.pi) - np.pi
    if np.abs(d).max() > 1e-9:
        raise HandError(f"finger {f.name}: not a planar serial chain in the x-y plane")


def describe_hand(plant, scene_graph, grasp: Grasp, object_bodies) -> Hand:
    """The hand of `grasp` in the finalized plant (fingers named by the grasp)."""
    objects_ = {int(body.model_instance()) for body, _ in object_bodies}
    fingers = tuple(describe_finger(plant, scene_graph, fc.finger, objects_) for fc in grasp.finger_contacts)
    objects = []
    for o, (body, joint) in zip(grasp.objects, object_bodies):
        objects.append(DiscObject(o.name, body, joint.position_start(), joint.velocity_start(), o.radius, o.mass))
    Bact = plant.MakeActuationMatrix()
    return Hand(
        fingers=fingers,
        objects=tuple(objects),
        actuated_v=np.array([int(np.flatnonzero(Bact[:, a])[0]) for a in range(Bact.shape[1])], np.int64),
    )
