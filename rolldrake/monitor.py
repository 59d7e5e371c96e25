"""Contact monitor: per expected contact (finger pads, then object pairs) the
normal force and the slip speed, from Drake's contact results."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import LeafSystem

from .hand import HandModel


class ContactMonitor(LeafSystem):
    """Inputs `contact_results`, `plant_state`, `geometry`; output `contacts`
    = [f_normal (n + r), slip_speed (n + r)]. A contact that is absent has
    normal force 0 and slip speed NaN."""

    def __init__(self, plant, scene_graph, hand: HandModel, grasp):
        super().__init__()
        self._plant, self._ctx = plant, plant.CreateDefaultContext()
        self._inspector = scene_graph.model_inspector()
        self._hand, self._grasp = hand, grasp
        pairs = [(f.link2.index(), hand.objects[fc.object].body.index()) for f, fc in zip(hand.fingers, grasp.finger_contacts)]
        pairs += [(hand.objects[oc.i].body.index(), hand.objects[oc.l].body.index()) for oc in grasp.object_contacts]
        self._slot = {frozenset(p): k for k, p in enumerate(pairs)}
        self.names = [f"{f.name}-{grasp.objects[fc.object].name}" for f, fc in zip(hand.fingers, grasp.finger_contacts)]
        self.names += [f"{grasp.objects[oc.i].name}-{grasp.objects[oc.l].name}" for oc in grasp.object_contacts]
        self._k = len(pairs)
        self.contact_results_input = self.DeclareAbstractInputPort("contact_results", AbstractValue.Make(ContactResults()))
        self.state_input = self.DeclareVectorInputPort("plant_state", plant.num_multibody_states())
        self.geometry_input = self.DeclareAbstractInputPort("geometry", AbstractValue.Make(None))
        self.contacts_output = self.DeclareVectorOutputPort("contacts", 2 * self._k, self._calc)

    def _normal(self, slot, geom):
        if slot < len(self._hand.fingers):
            return -geom.u[slot]
        return geom.n_O[slot - len(self._hand.fingers)]

    def _calc(self, context, output):
        results = self.contact_results_input.Eval(context)
        geom = self.geometry_input.Eval(context)
        fn = np.zeros(self._k)
        slip = np.full(self._k, np.nan)
        for c in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(c)
            slot = self._slot.get(frozenset((info.bodyA_index(), info.bodyB_index())))
            if slot is None:
                continue
            fn[slot] += abs(info.contact_force()[:2] @ self._normal(slot, geom))
            slip[slot] = max(np.nan_to_num(slip[slot]), info.slip_speed())
        if results.num_hydroelastic_contacts():
            plant = self._plant
            plant.SetPositionsAndVelocities(self._ctx, self.state_input.Eval(context))
            for c in range(results.num_hydroelastic_contacts()):
                info = results.hydroelastic_contact_info(c)
                surface = info.contact_surface()
                bA = plant.GetBodyFromFrameId(self._inspector.GetFrameId(surface.id_M()))
                bB = plant.GetBodyFromFrameId(self._inspector.GetFrameId(surface.id_N()))
                slot = self._slot.get(frozenset((bA.index(), bB.index())))
                if slot is None:
                    continue
                n = self._normal(slot, geom)
                fn[slot] += abs(info.F_Ac_W().translational()[:2] @ n)
                p = surface.centroid()
                vel = []
                for b in (bA, bB):
                    V = plant.EvalBodySpatialVelocityInWorld(self._ctx, b)
                    X = plant.EvalBodyPoseInWorld(self._ctx, b)
                    vel.append(V.translational() + np.cross(V.rotational(), p - X.translation()))
                dv = (vel[0] - vel[1])[:2]
                slip[slot] = np.linalg.norm(dv - (dv @ n) * n)
        output.SetFromVector(np.concatenate([fn, slip]))
