"""Contact monitor: per expected contact (finger pads, then object pairs) the
normal force and the slip speed, from Drake's contact results."""

from __future__ import annotations

import numpy as np
from numba import njit
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactModel, ContactResults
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
        pairs = [(f.link2.index(), hand.objects[fc.object].body.index()) for f, fc in zip(hand.fingers, grasp.finger_contacts)]
        pairs += [(hand.objects[oc.i].body.index(), hand.objects[oc.l].body.index()) for oc in grasp.object_contacts]
        # (body A, body B) index pair -> slot
        self._slot = {(int(a), int(b)): k for k, (a, b) in enumerate(pairs)}
        self._slot.update({(b, a): k for (a, b), k in list(self._slot.items())})
        # body index -> role (j: distal link of finger j, n + i: disc i), and geometry id -> body index
        n = len(hand.fingers)
        self._role = {int(f.link2.index()): j for j, f in enumerate(hand.fingers)}  # pad of finger j
        self._role.update({int(d.body.index()): n + i for i, d in enumerate(hand.objects)})  # disc i
        self._consts = (
            np.array([f.joint_q[0] for f in hand.fingers], np.int64),
            np.array([f.joint_q[1] for f in hand.fingers], np.int64),
            np.array([f.joint_v[0] for f in hand.fingers], np.int64),
            np.array([f.joint_v[1] for f in hand.fingers], np.int64),
            np.array([f.o1 for f in hand.fingers], float),
            np.array([f.yaw for f in hand.fingers], float),
            np.array([f.l1 for f in hand.fingers], float),
            np.array([d.q for d in hand.objects], np.int64),
            np.array([d.v for d in hand.objects], np.int64),
            np.array([[oc.i, oc.l] for oc in grasp.object_contacts], np.int64).reshape(-1, 2),
        )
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
        if plant.get_contact_model() != ContactModel.kPoint:  # compile (or load) the kernel now, not in the loop
            z, none = np.zeros(self._nq + plant.num_velocities()), np.empty(0, np.int64)
            patch_forces_and_slip(z[: self._nq], z[self._nq :], none, none.reshape(0, 2), np.empty((0, 4)), np.zeros(self._k), np.zeros(self._k), *self._consts)

    def _calc(self, context, output):
        results = self.contact_results_input.Eval(context)
        fn, slip = np.zeros(self._k), np.full(self._k, -1.0)  # -1: no contact seen
        for c in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(c)
            slot = self._slot.get((int(info.bodyA_index()), int(info.bodyB_index())))
            if slot is not None:
                fn[slot] += abs(info.contact_force().dot(info.point_pair().nhat_BA_W))
                slip[slot] = max(slip[slot], info.slip_speed())
        n_h = results.num_hydroelastic_contacts()
        if n_h:
            slots, bodies, pf = np.empty(n_h, np.int64), np.empty((n_h, 2), np.int64), np.empty((n_h, 4))
            for c in range(n_h):
                info = results.hydroelastic_contact_info(c)
                surface = info.contact_surface()
                bA, bB = self._body_of[surface.id_M()], self._body_of[surface.id_N()]
                slots[c] = self._slot.get((bA, bB), -1)
                bodies[c] = self._role.get(bA, -1), self._role.get(bB, -1)
                pf[c, :2], pf[c, 2:] = surface.centroid()[:2], info.F_Ac_W().translational()[:2]
            x = self.state_input.Eval(context)
            patch_forces_and_slip(x[: self._nq], x[self._nq :], slots, bodies, pf, fn, slip, *self._consts)
        slip[slip < 0] = np.nan
        output.SetFromVector(np.r_[fn, slip])


@njit(cache=True, error_model="numpy")
def patch_forces_and_slip(q, v, slots, bodies, pf, fn, slip, fq1, fq2, fv1, fv2, o1, yaw, l1, dq, dv, pairs):
    """Hydroelastic patches: add the normal force of each patch to fn[slot] and
    raise slip[slot] to the tangential relative speed of the two bodies at the
    patch centroid pf[:, :2] (force pf[:, 2:]). A body b < n is finger b's
    distal link, b >= n disc b - n. The normal is the pad normal (from the
    joint angles) for a finger contact, the line of centres for two discs."""
    n = fq1.size
    for c in range(slots.size):
        s = slots[c]
        if s < 0:
            continue
        if s < n:
            psi = yaw[s] + q[fq1[s]] + q[fq2[s]]
            nx, ny = -np.sin(psi), np.cos(psi)
        else:
            i, l = pairs[s - n, 0], pairs[s - n, 1]
            dx, dy = q[dq[i]] - q[dq[l]], q[dq[i] + 1] - q[dq[l] + 1]
            d = np.sqrt(dx * dx + dy * dy)
            nx, ny = dx / d, dy / d
        fn[s] += abs(pf[c, 2] * nx + pf[c, 3] * ny)
        px, py = pf[c, 0], pf[c, 1]
        rel = np.zeros(2)
        for side in range(2):
            b, sign = bodies[c, side], 1.0 - 2.0 * side
            if b >= n:  # disc: v + w x (p - c)
                k = b - n
                vx = v[dv[k]] - v[dv[k] + 2] * (py - q[dq[k] + 1])
                vy = v[dv[k] + 1] + v[dv[k] + 2] * (px - q[dq[k]])
            else:  # distal link: w1 x (o2 - o1) + w2 x (p - o2)
                a1 = yaw[b] + q[fq1[b]]
                o2x, o2y = o1[b, 0] + l1[b] * np.cos(a1), o1[b, 1] + l1[b] * np.sin(a1)
                w1 = v[fv1[b]]
                w2 = w1 + v[fv2[b]]
                vx = -w1 * (o2y - o1[b, 1]) - w2 * (py - o2y)
                vy = w1 * (o2x - o1[b, 0]) + w2 * (px - o2x)
            rel[0] += sign * vx
            rel[1] += sign * vy
        dn = rel[0] * nx + rel[1] * ny
        tx, ty = rel[0] - dn * nx, rel[1] - dn * ny
        slip[s] = max(slip[s], np.sqrt(tx * tx + ty * ty))
