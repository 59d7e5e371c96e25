"""Contact monitor: per expected contact (finger pads, then object pairs) the
normal force and the slip speed, from Drake's contact results."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import LeafSystem

from .hand import HandModel


class ContactMonitor(LeafSystem):
    """Inputs `contact_results`, `plant_state`; output `contacts` =
    [f_normal (n + r), slip_speed (n + r)]. An absent contact has normal force
    0 and slip speed NaN. Point contact: Drake's normal and slip speed.
    Hydroelastic contact: the normal from the state (pad normal from the
    finger joint angles, object normal along the line of centres) and the
    tangential relative velocity of the two bodies at the patch centroid."""

    def __init__(self, plant, scene_graph, hand: HandModel, grasp):
        super().__init__()
        inspector = scene_graph.model_inspector()
        self._nq = plant.num_positions()
        self._hand, self._n = hand, len(hand.fingers)
        pairs = [(f.link2.index(), hand.objects[fc.object].body.index()) for f, fc in zip(hand.fingers, grasp.finger_contacts)]
        pairs += [(hand.objects[oc.i].body.index(), hand.objects[oc.l].body.index()) for oc in grasp.object_contacts]
        self._slot = {(int(a), int(b)): k for k, (a, b) in enumerate(pairs)}
        self._slot.update({(b, a): k for (a, b), k in list(self._slot.items())})
        self._fobj = [fc.object for fc in grasp.finger_contacts]
        self._pairs = [(oc.i, oc.l) for oc in grasp.object_contacts]
        # body index -> ("pad", finger) or ("disc", object), and geometry id -> body index
        self._role = {int(f.link2.index()): ("pad", j) for j, f in enumerate(hand.fingers)}
        self._role.update({int(d.body.index()): ("disc", i) for i, d in enumerate(hand.objects)})
        self._body_of = {
            g: int(plant.GetBodyFromFrameId(inspector.GetFrameId(g)).index())
            for g in inspector.GetAllGeometryIds()
            if inspector.GetProximityProperties(g) is not None
        }
        self.names = [f"{f.name}-{grasp.objects[fc.object].name}" for f, fc in zip(hand.fingers, grasp.finger_contacts)]
        self.names += [f"{grasp.objects[oc.i].name}-{grasp.objects[oc.l].name}" for oc in grasp.object_contacts]
        self._k = len(pairs)
        self.contact_results_input = self.DeclareAbstractInputPort("contact_results", AbstractValue.Make(ContactResults()))
        self.state_input = self.DeclareVectorInputPort("plant_state", plant.num_multibody_states())
        self.contacts_output = self.DeclareVectorOutputPort("contacts", 2 * self._k, self._calc)

    def _kinematics(self, x):
        """Finger joint origins and link rates, disc centres and rates."""
        q, v = x[: self._nq], x[self._nq :]
        fk = []
        for f in self._hand.fingers:
            a1 = f.yaw + q[f.joint_q[0]]
            o2 = f.o1 + f.l1 * np.array([np.cos(a1), np.sin(a1)])
            psi = a1 + q[f.joint_q[1]]
            w1 = v[f.joint_v[0]]
            fk.append((o2, np.array([-np.sin(psi), np.cos(psi)]), w1, w1 + v[f.joint_v[1]], f.o1))
        discs = [(q[d.q : d.q + 2], v[d.v : d.v + 2], v[d.v + 2]) for d in self._hand.objects]
        return fk, discs

    def _normals(self, fk, discs):
        normals = [fk[j][1] for j in range(self._n)]  # pad normal, pointing at the disc
        for i, l in self._pairs:
            d = discs[i][0] - discs[l][0]
            normals.append(d / np.hypot(d[0], d[1]))
        return normals

    def _velocity(self, body, p, fk, discs):
        kind, k = self._role[body]
        if kind == "disc":
            c, v, w = discs[k]
            return v + w * np.array([-(p[1] - c[1]), p[0] - c[0]])
        o2, _, w1, w2, o1 = fk[k]
        r1, r2 = o2 - o1, p - o2
        return w1 * np.array([-r1[1], r1[0]]) + w2 * np.array([-r2[1], r2[0]])

    def _calc(self, context, output):
        results = self.contact_results_input.Eval(context)
        fn = [0.0] * self._k
        slip = [-1.0] * self._k  # -1: no contact seen
        for c in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(c)
            slot = self._slot.get((int(info.bodyA_index()), int(info.bodyB_index())))
            if slot is not None:
                fn[slot] += abs(float(info.contact_force() @ info.point_pair().nhat_BA_W))
                slip[slot] = max(slip[slot], info.slip_speed())
        if results.num_hydroelastic_contacts():
            fk, discs = self._kinematics(self.state_input.Eval(context))
            normals = self._normals(fk, discs)
            for c in range(results.num_hydroelastic_contacts()):
                info = results.hydroelastic_contact_info(c)
                surface = info.contact_surface()
                bA, bB = self._body_of[surface.id_M()], self._body_of[surface.id_N()]
                slot = self._slot.get((bA, bB))
                if slot is None:
                    continue
                n = normals[slot]
                fn[slot] += abs(info.F_Ac_W().translational()[:2] @ n)
                p = surface.centroid()[:2]
                dv = self._velocity(bA, p, fk, discs) - self._velocity(bB, p, fk, discs)
                slip[slot] = max(slip[slot], float(np.linalg.norm(dv - (dv @ n) * n)))
        out = np.array(fn + slip)
        out[self._k :][out[self._k :] < 0] = np.nan
        output.SetFromVector(out)
