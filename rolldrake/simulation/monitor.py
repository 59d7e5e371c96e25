"""Contact monitor: per expected contact (finger pads, then object pairs) the
normal force and the slip speed, from Drake's contact results."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactModel, ContactResults
from pydrake.systems.framework import LeafSystem

from .hand import Hand
from .kernels import patch_forces_and_slip


class ContactMonitor(LeafSystem):
    """Inputs `contact_results`, `geometry` (from ZetaEstimator); output
    `contacts` = [f_normal (n + r), slip_speed (n + r), unexpected (1)]: an
    absent contact has normal force 0 and slip speed NaN; `unexpected` counts
    contacts between bodies that the grasp does not list (a link on an object,
    a pad on another object, ...). Point contact: Drake's normal and slip
    speed. Hydroelastic contact: the normal from the current geometry (pad
    normal, line of centres between objects) and the tangential relative
    velocity of the two bodies at the patch centroid."""

    def __init__(self, plant, scene_graph, hand: Hand, grasp):
        super().__init__()
        inspector = scene_graph.model_inspector()
        pairs = [(f.distal.index(), hand.objects[fc.object].body.index()) for f, fc in zip(hand.fingers, grasp.finger_contacts)]
        pairs += [(hand.objects[oc.i].body.index(), hand.objects[oc.l].body.index()) for oc in grasp.object_contacts]
        # (body A, body B) index pair -> slot
        self._slot = {(int(a), int(b)): k for k, (a, b) in enumerate(pairs)}
        self._slot.update({(b, a): k for (a, b), k in list(self._slot.items())})
        # body index -> role (j: distal link of finger j, n + i: disc i), and geometry id -> body index
        n = len(hand.fingers)
        self._role = {int(f.distal.index()): j for j, f in enumerate(hand.fingers)}
        self._role.update({int(d.body.index()): n + i for i, d in enumerate(hand.objects)})
        self._body_of = {
            g: int(plant.GetBodyFromFrameId(inspector.GetFrameId(g)).index())
            for g in inspector.GetAllGeometryIds()
            if inspector.GetProximityProperties(g) is not None
        }
        self.names = [f"{f.name}-{grasp.objects[fc.object].name}" for f, fc in zip(hand.fingers, grasp.finger_contacts)]
        self.names += [f"{grasp.objects[oc.i].name}-{grasp.objects[oc.l].name}" for oc in grasp.object_contacts]
        self._k = len(pairs)
        self.diagram_note = "normal force, slip speed per contact"
        self.contact_results_input = self.DeclareAbstractInputPort("contact_results", AbstractValue.Make(ContactResults()))
        self.geometry_input = self.DeclareAbstractInputPort("geometry", AbstractValue.Make(None))
        self.contacts_output = self.DeclareVectorOutputPort("contacts", 2 * self._k + 1, self._calc)
        self._names = {int(b.index()): b.scoped_name().get_full() for b in (plant.get_body(i) for i in _body_indices(plant))}
        if plant.get_contact_model() != ContactModel.kPoint:  # compile (or load) the kernel now, not in the loop
            z2, r, nF = np.zeros((n, 2)), len(grasp.object_contacts), int(hand.start[-1])
            none = np.empty(0, np.int64)
            patch_forces_and_slip(none, none.reshape(0, 2), np.empty((0, 4)), np.zeros(self._k), np.zeros(self._k), np.zeros(3 * grasp.m),
                                  np.zeros(3 * grasp.m), np.zeros(nF), z2, np.zeros((nF, 2)), hand.start, np.zeros((r, 2)))  # fmt: skip
        self._start = hand.start

    def _calc(self, context, output):
        results = self.contact_results_input.Eval(context)
        k = self._k
        out = np.zeros(2 * k + 1)  # [fn, slip, unexpected]
        fn, slip = out[:k], out[k : 2 * k]
        slip[:] = -1.0  # -1: no contact seen
        unexpected = 0
        slots = self._slot
        for c in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(c)
            slot = slots.get((int(info.bodyA_index()), int(info.bodyB_index())))
            if slot is not None:
                fn[slot] += abs(info.contact_force() @ info.point_pair().nhat_BA_W)
                slip[slot] = max(slip[slot], info.slip_speed())
            else:
                unexpected += 1
        n_h = results.num_hydroelastic_contacts()
        if n_h:
            slots, bodies, pf = np.empty(n_h, np.int64), np.empty((n_h, 2), np.int64), np.empty((n_h, 4))
            for c in range(n_h):
                info = results.hydroelastic_contact_info(c)
                surface = info.contact_surface()
                bA, bB = self._body_of[surface.id_M()], self._body_of[surface.id_N()]
                slots[c] = self._slot.get((bA, bB), -1)
                unexpected += slots[c] < 0
                bodies[c] = self._role.get(bA, -1), self._role.get(bB, -1)
                pf[c, :2], pf[c, 2:] = surface.centroid()[:2], info.F_Ac_W().translational()[:2]
            g = self.geometry_input.Eval(context)
            patch_forces_and_slip(slots, bodies, pf, fn, slip, g.p_B, g.pdot_B, g.theta_dot, g.u, g.o, self._start, g.n_O)
        slip[slip < 0] = np.nan
        out[2 * k] = unexpected
        output.SetFromVector(out)

    def unexpected_contacts(self, results) -> list[str]:
        """Names of the body pairs in contact (in these ContactResults) that
        the grasp does not list."""
        pairs = [(int(i.bodyA_index()), int(i.bodyB_index())) for i in (results.point_pair_contact_info(c) for c in range(results.num_point_pair_contacts()))]
        for c in range(results.num_hydroelastic_contacts()):
            surface = results.hydroelastic_contact_info(c).contact_surface()
            pairs.append((self._body_of[surface.id_M()], self._body_of[surface.id_N()]))
        return [f"{self._names[a]} with {self._names[b]}" for a, b in pairs if (a, b) not in self._slot]


def _body_indices(plant):
    from pydrake.multibody.tree import BodyIndex

    return [BodyIndex(i) for i in range(plant.num_bodies())]
