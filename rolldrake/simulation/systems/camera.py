"""A camera watching the objects, for `sensing: camera`: their true poses
sampled at a fixed rate, each frame delivered `latency` s after it was taken,
with seeded Gaussian noise. The joint-only estimator corrects its estimate
with each frame as it arrives (`joint_estimator.JointZetaEstimator`,
docs/decisions/zeta-sensing.md)."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem

from rolldrake.simulation.plant.hand import Hand


class Camera(LeafSystem):
    """Input `plant_state` (of which it reads the objects' poses only);
    output `frame` = [capture time, p_B measured (3m)] of the newest frame
    delivered by now (capture time -1 before the first). Frames are taken
    at t = k / rate; frame k carries noise drawn from
    numpy's default_rng(seed) (standard deviations noise_position [m] on
    x and y, noise_angle [rad] on phi), and arrives at t = k / rate + latency
    (a frame taken with no latency is seen from the next plant step on)."""

    def __init__(self, plant, hand: Hand, rate: float, noise_position: float, noise_angle: float, latency: float,
                 seed: int, duration: float):  # fmt: skip
        super().__init__()
        self._obj_q = hand.object_q
        nB = self._obj_q.size
        self._rate, self._latency = float(rate), float(latency)
        self._slots = int(np.ceil(latency * rate + 1e-9)) + 1  # frames in flight, and the one delivered
        scale = np.tile([noise_position, noise_position, noise_angle], nB // 3)
        frames = int(np.ceil(duration * rate)) + 2
        self._noise = np.random.default_rng(seed).normal(size=(frames, nB)) * scale
        empty = np.r_[-1.0, np.zeros(nB)]
        self._buffer = self.DeclareDiscreteState(np.tile(empty, self._slots))  # oldest first
        self.state_input = self.DeclareVectorInputPort("plant_state", plant.num_multibody_states())
        self.DeclarePeriodicDiscreteUpdateEvent(1.0 / rate, 0.0, self._capture)
        self.frame_output = self.DeclareVectorOutputPort("frame", 1 + nB, self._calc_frame)
        self.diagram_note = f"object poses at {rate:g} Hz, {1e3 * latency:g} ms late, noisy"

    def _capture(self, context, discrete_state):
        t = context.get_time()
        k = min(int(round(t * self._rate)), len(self._noise) - 1)
        z = self.state_input.Eval(context)[self._obj_q] + self._noise[k]
        b = context.get_discrete_state(self._buffer).value().reshape(self._slots, -1)
        discrete_state.set_value(self._buffer, np.vstack([b[1:], np.r_[t, z]]).ravel())

    def _calc_frame(self, context, output):
        t = context.get_time()
        b = context.get_discrete_state(self._buffer).value().reshape(self._slots, -1)
        arrived = [row for row in b if row[0] >= 0 and row[0] + self._latency <= t + 1e-9]
        output.SetFromVector(arrived[-1] if arrived else np.r_[-1.0, np.zeros(b.shape[1] - 1)])
