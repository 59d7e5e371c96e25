"""Contact recorder: for listed body pairs, Drake's contact point and force,
for the validation runs (`simulation.validation.runs`)."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import LeafSystem

from rolldrake.simulation.systems.monitor import collision_bodies

#: values per pair: contact point (x, y, z), force on the target (x, y, z),
#: moment on the target about the point (x, y, z), present (0/1)
PER_PAIR = 10


class ContactRecorder(LeafSystem):
    """Input `contact_results`; output `contact_points` with PER_PAIR values per
    (target, other) body pair, in the world frame: the point contact's point
    (the centroid of a hydroelastic patch), the force the other body applies
    to the target there, the moment about that point (hydroelastic patches)
    and 1 when the pair touches. Several point pairs of one body pair are
    summed at their mean point."""

    def __init__(self, plant, scene_graph, pairs):
        super().__init__()
        self._slot = {}
        for k, (target, other) in enumerate(pairs):
            a, b = int(target.index()), int(other.index())
            self._slot[(a, b)], self._slot[(b, a)] = (k, +1), (k, -1)  # +1: body B / A is the target
        self._body_of = collision_bodies(plant, scene_graph)
        self._k = len(pairs)
        self.diagram_note = "Drake's contact point, force, moment per pair"
        self.contact_results_input = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults())
        )
        self.contacts_output = self.DeclareVectorOutputPort("contact_points", PER_PAIR * self._k, self._calc)

    def _calc(self, context, output):
        results = self.contact_results_input.Eval(context)
        out = np.zeros((self._k, PER_PAIR))
        count = np.zeros(self._k)
        for c in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(c)
            hit = self._slot.get((int(info.bodyB_index()), int(info.bodyA_index())))
            if hit is None:
                continue
            k, sign = hit  # sign +1: body B is the target; contact_force() acts on B
            out[k, :3] += info.contact_point()
            out[k, 3:6] += sign * info.contact_force()
            count[k] += 1
        for c in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(c)
            surface = info.contact_surface()
            hit = self._slot.get((self._body_of[surface.id_M()], self._body_of[surface.id_N()]))
            if hit is None:
                continue
            k, sign = hit  # sign +1: body A (of id_M) is the target; F_Ac_W acts on A
            F = info.F_Ac_W()
            out[k, :3] += surface.centroid()
            out[k, 3:6] += sign * F.translational()
            out[k, 6:9] += sign * F.rotational()
            count[k] += 1
        seen = count > 0
        out[seen, :3] /= count[seen, None]
        out[:, 9] = seen
        output.SetFromVector(out.ravel())


def unpack(data: np.ndarray) -> dict:
    """Logged recorder data (PER_PAIR k x samples) -> point, force, moment
    (samples x k x 3) and present (samples x k)."""
    d = data.T.reshape(data.shape[1], -1, PER_PAIR)
    return {"point": d[:, :, :3], "force": d[:, :, 3:6], "moment": d[:, :, 6:9], "present": d[:, :, 9] > 0.5}
