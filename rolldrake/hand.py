"""The MultibodyPlant of the tracking run: the SDF hand and the discs, and
the planar-finger kinematics (pad pose, contact point, inverse kinematics)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.parsing import Parser
from pydrake.multibody.tree import PlanarJoint

from .grasp import Grasp
from .scenario import MODELS


def make_parser(plant, prefix: str | None = None) -> Parser:
    """A Parser that resolves package://rolldrake/... to models/."""
    parser = Parser(plant, prefix) if prefix else Parser(plant)
    parser.package_map().AddPackageXml(str(MODELS / "package.xml"))
    return parser


def resolve(url: str) -> str:
    """package://rolldrake/x -> models/x (for files read without a Parser)."""
    prefix = "package://rolldrake/"
    return str(MODELS / url[len(prefix) :]) if url.startswith(prefix) else url


@dataclass
class Finger:
    """One planar finger: base welded at (o1, yaw); link 1 of length l1; link 2
    carries the pad (its x axis, outward normal +y of link 2)."""

    name: str
    joint_q: tuple[int, int]  # indices of (q1, q2) in the plant's q
    joint_v: tuple[int, int]  # indices in v
    link2: object  # RigidBody
    o1: np.ndarray
    yaw: float
    l1: float

    def ik_tangent(self, P: np.ndarray, n: np.ndarray, q_near=(0.0, -np.pi / 3)) -> np.ndarray:
        """Joint angles putting the pad line through P with outward normal n
        (pointing at the object). The pad angle is fixed by n; link 1 then has
        two solutions, the one nearest q_near is returned."""
        psi = np.arctan2(n[1], n[0]) - np.pi / 2
        # n . (P - o1 - l1 e(a1)) = 0  ->  l1 cos(a1 - angle(n)) = n . (P - o1)
        d = float(n @ (P - self.o1)) / self.l1
        if abs(d) > 1:
            raise ValueError(f"finger {self.name}: contact point out of reach")
        an = np.arctan2(n[1], n[0])
        best = None
        for a1 in (an + np.arccos(d), an - np.arccos(d)):
            q = np.array([a1 - self.yaw, psi - a1])
            q = (q + np.pi) % (2 * np.pi) - np.pi
            dist = np.linalg.norm(q - np.asarray(q_near))
            if best is None or dist < best[0]:
                best = (dist, q)
        return best[1]


@dataclass
class DiscObject:
    name: str
    body: object
    q: int  # index of x in the plant's q (then y, theta)
    v: int
    radius: float
    mass: float


@dataclass
class HandModel:
    fingers: list[Finger]  # in the order of grasp.finger_contacts
    objects: list[DiscObject]  # in the order of grasp.objects
    finger_v: np.ndarray  # velocity indices of all finger joints, finger by finger
    object_v: np.ndarray  # velocity indices of all object coordinates (x, y, phi per object)
    actuated_v: np.ndarray  # velocity index driven by each actuator, actuator order


def add_hand_and_objects(plant, hand_url: str, object_url: str, grasp: Grasp) -> None:
    """Parse the hand and one disc per grasp object; give each disc a
    PlanarJoint in the world x-y plane (x, y, phi are the paper's x_Bi, y_Bi, phi_Bi)."""
    make_parser(plant).AddModels(url=hand_url)
    for o in grasp.objects:
        (inst,) = make_parser(plant, o.name).AddModels(url=object_url)
        body = plant.GetBodyByName("body", inst)
        plant.AddJoint(PlanarJoint(f"{o.name}_planar", plant.world_frame(), body.body_frame()))


def describe_hand(plant, grasp: Grasp) -> HandModel:
    """Index maps and finger geometry, read from the finalized plant."""
    ctx = plant.CreateDefaultContext()
    fingers = []
    for fc in grasp.finger_contacts:
        inst = plant.GetModelInstanceByName(f"hand::{fc.finger}")
        j1, j2 = plant.GetJointByName("j1", inst), plant.GetJointByName("j2", inst)
        X_WB = plant.EvalBodyPoseInWorld(ctx, plant.GetBodyByName("base", inst))
        R = X_WB.rotation().matrix()
        fingers.append(
            Finger(
                name=fc.finger,
                joint_q=(j1.position_start(), j2.position_start()),
                joint_v=(j1.velocity_start(), j2.velocity_start()),
                link2=plant.GetBodyByName("link2", inst),
                o1=X_WB.translation()[:2].copy(),
                yaw=float(np.arctan2(R[1, 0], R[0, 0])),
                l1=float(j2.frame_on_parent().GetFixedPoseInBodyFrame().translation()[0]),
            )
        )
    objects = []
    for o in grasp.objects:
        j = plant.GetJointByName(f"{o.name}_planar")
        body = plant.GetBodyByName("body", plant.GetModelInstanceByName(f"{o.name}::disc"))
        objects.append(DiscObject(o.name, body, j.position_start(), j.velocity_start(), o.radius, o.mass))
    Bact = plant.MakeActuationMatrix()
    return HandModel(
        fingers=fingers,
        objects=objects,
        finger_v=np.array([i for f in fingers for i in f.joint_v]),
        object_v=np.array([d.v + k for d in objects for k in range(3)]),
        actuated_v=np.array([int(np.flatnonzero(Bact[:, a])[0]) for a in range(Bact.shape[1])]),
    )


def initial_state(plant, hand: HandModel, grasp: Grasp, zeta0_world: dict) -> np.ndarray:
    """Plant state with discs at the given poses {name: (x, y, phi)} and each
    finger's pad tangent to its disc at the grasp's contact angle (by IK)."""
    q = np.zeros(plant.num_positions())
    for d in hand.objects:
        q[d.q : d.q + 3] = zeta0_world[d.name]
    for f, fc in zip(hand.fingers, grasp.finger_contacts):
        d = hand.objects[fc.object]
        c = np.asarray(zeta0_world[d.name][:2])
        u = fc.direction
        qf = f.ik_tangent(c + d.radius * u, -u)
        q[list(f.joint_q)] = qf
    return np.concatenate([q, np.zeros(plant.num_velocities())])
