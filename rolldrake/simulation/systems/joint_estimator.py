"""zeta sensed from the joints, as a real hand must: a LeafSystem that knows
the finger joints' angles and rates and the grasp it started from, and
integrates the rolling constraints for the object poses (`numerics.rolling`):

    p_B_dot = B L^+ J_F theta_dot,   L = D_LB B                         (eq. 6, 23)

Its only vector input is `joint_state` = [theta, theta_dot] of the finger
joints (flat finger order, `Hand.finger_q`, `finger_v`); `joint_encoders`
makes that input from the plant state with a constant selection matrix whose
columns of the objects' coordinates are zero, so the estimator cannot read an
object's state. Its state is discrete: the estimate p_B_hat (3m) and the
joint angles it belongs to. At every plant step (the joints change only
there: the plant is discrete) the encoders' increment is integrated by the
midpoint rule and p_B_hat optionally projected back onto the contact
manifold (`rolling.rolling_step`); between two updates the outputs integrate
the increment from the last update to the current reading, so they never lag
the plant.

Outputs as `estimator.ZetaEstimator`'s (`zeta`, `zeta_dot`, `geometry`), all
computed from the estimated state x_hat: the plant's state vector with the
finger joints' entries from the input and the objects' from p_B_hat and
B L^+ J_F theta_dot (`grasp_geometry` reads nothing else); also
`estimated_state` (x_hat, the controller's `plant_state`) and `p_hat`.
docs/decisions/zeta-sensing.md says why the true-state estimator stays the
default."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem
from pydrake.systems.primitives import MatrixGain

from rolldrake.analysis.grasp import Grasp, GraspError
from rolldrake.analysis.motion import selection_matrix
from rolldrake.simulation.numerics.data import GraspGeometry, grasp_consts
from rolldrake.simulation.numerics.kernels import grasp_geometry
from rolldrake.simulation.numerics.rolling import object_rates, rolling_step
from rolldrake.simulation.plant.hand import Hand
from rolldrake.simulation.scenario import ScenarioError


def encoder_matrix(plant, hand: Hand) -> np.ndarray:
    """S (2 nF x plant states) with S x = [theta; theta_dot] of the finger joints."""
    nq, nF = plant.num_positions(), hand.finger_q.size
    S = np.zeros((2 * nF, plant.num_multibody_states()))
    S[np.arange(nF), hand.finger_q] = 1.0
    S[nF + np.arange(nF), nq + hand.finger_v] = 1.0
    return S


def joint_encoders(plant, hand: Hand) -> MatrixGain:
    """The hand's joint encoders (and tachometers): plant state -> [theta; theta_dot]."""
    return MatrixGain(encoder_matrix(plant, hand))


class JointZetaEstimator(LeafSystem):
    """Input `joint_state` ([theta, theta_dot], finger joints only); outputs
    `zeta`, `zeta_dot`, `geometry`, `estimated_state`, `p_hat`. (p_B0, theta0)
    is the grasp it starts from (the objects' poses and the joint angles at
    t = 0); time_step the plant's;
    projection_iterations Gauss-Newton steps onto the contact manifold after
    every update (0: pure integration); camera (a `scenario.CameraSpec`) adds
    the input `camera_frame` ([capture time, p_B measured], `camera.Camera`)
    and corrects the estimate with each frame."""

    def __init__(
        self,
        plant,
        hand: Hand,
        grasp: Grasp,
        zeta: tuple[str, ...],
        p_B0: np.ndarray,
        theta0: np.ndarray,
        time_step: float,
        projection_iterations: int = 1,
        camera=None,
    ):
        super().__init__()
        if 2 * grasp.r + len(zeta) != 3 * grasp.m:
            raise GraspError(
                "zeta selection: [D_O; E_B] must be square (2r + I_M = 3m), "
                f"got {2 * grasp.r + len(zeta)} x {3 * grasp.m}"
            )
        nq, nv = plant.num_positions(), plant.num_velocities()
        self._fq, self._fv = hand.finger_q, hand.finger_v
        self._obj_q, self._obj_v = hand.object_q, hand.object_v
        if nq != self._fq.size + self._obj_q.size or nv != self._fv.size + self._obj_v.size:
            raise ScenarioError(
                "sensing: joints: the plant must hold only the finger joints and the discs "
                f"({nq} positions, {self._fq.size} finger joints, {grasp.m} discs)"
            )
        self._nq, self._nx = nq, nq + nv
        self._zeta_idx = np.argmax(selection_matrix(grasp, tuple(zeta)), axis=1).astype(np.int64)
        self.consts = grasp_consts(plant, hand, grasp)
        self._consts_t = tuple(self.consts)
        self._iterations = int(projection_iterations)
        nF, nB = self._fq.size, self._obj_q.size
        self._nB = nB
        I_M = len(zeta)
        self.diagram_note = (
            "ṗ_B = B L⁺ J_F θ̇ (eq. 6, 23), from the joints only\n"
            + ("projected onto the contacts\n" if self._iterations else "")
            + "ζ = E_B p̂_B (eq. 27)"
        )
        self.joint_input = self.DeclareVectorInputPort("joint_state", 2 * nF)
        # [p_B_hat (3m), theta (nF) at the last update]
        self._est = self.DeclareDiscreteState(np.r_[np.asarray(p_B0, float), np.asarray(theta0, float)])
        self._h = float(time_step)
        self._camera = camera  # scenario.CameraSpec, or None: joints alone
        if camera is not None:
            # a frame corrects the estimate by gain (z - p_B_hat at its capture time), carried to now by the
            # joints: the snapshots of p_B_hat at the capture times still in flight, and the last frame used
            self._slots = int(np.ceil(camera.latency * camera.rate + 1e-9)) + 1
            self.camera_input = self.DeclareVectorInputPort("camera_frame", 1 + nB)
            self._snap = self.DeclareDiscreteState(np.r_[-1.0, np.tile(np.r_[-1.0, np.zeros(nB)], self._slots)])
        self.DeclarePeriodicDiscreteUpdateEvent(time_step, 0.0, self._update)
        self.estimated_state_output = self.DeclareVectorOutputPort("estimated_state", self._nx, self._calc_x_hat)
        self.p_hat_output = self.DeclareVectorOutputPort("p_hat", nB, self._calc_p_hat)
        self.geometry_output = self.DeclareAbstractOutputPort(
            "geometry", lambda: AbstractValue.Make(None), self._calc_geometry
        )
        self.zeta_output = self.DeclareVectorOutputPort("zeta", I_M, self._calc_zeta)
        self.zeta_dot_output = self.DeclareVectorOutputPort("zeta_dot", I_M, self._calc_zeta_dot)

    # --- the estimate ------------------------------------------------------
    def state_of(self, p_hat: np.ndarray, theta: np.ndarray, theta_dot: np.ndarray | None = None) -> np.ndarray:
        """x_hat: a plant state with the given joints and object poses; with
        theta_dot, the objects' velocities B L^+ J_F theta_dot (else 0)."""
        x = np.zeros(self._nx)
        x[self._fq], x[self._obj_q] = theta, p_hat
        if theta_dot is not None:
            x[self._nq + self._fv] = theta_dot
            x[self._nq + self._obj_v] = object_rates(x, self._consts_t, self._zeta_idx, np.asarray(theta_dot, float))
        return x

    def step(self, p_hat: np.ndarray, theta: np.ndarray, theta_new: np.ndarray) -> np.ndarray:
        """p_B_hat after the joints move from theta to theta_new (`rolling.rolling_step`)."""
        x = self.state_of(p_hat, theta)
        return rolling_step(x, self._consts_t, self._zeta_idx, np.asarray(theta_new, float), self._iterations)

    def x_hat(self, context) -> np.ndarray:
        """The estimated plant state now: the last update's estimate carried
        to the current joint reading."""
        u = self.joint_input.Eval(context)
        nF = self._fq.size
        theta, theta_dot = u[:nF], u[nF:]
        s = context.get_discrete_state(self._est).value()
        p_hat, theta_k = s[: self._nB], s[self._nB :]
        if np.any(theta != theta_k):  # exact: no increment, no integration step
            p_hat = self.step(p_hat, theta_k, theta)
        return self.state_of(p_hat, theta, theta_dot)

    def geometry(self, x: np.ndarray) -> GraspGeometry:
        """The geometry at (estimated) state x."""
        return GraspGeometry._make(grasp_geometry(x, self._consts_t, self._zeta_idx))

    def _update(self, context, discrete_state):
        x = self.estimated_state_output.Eval(context)
        p = x[self._obj_q].copy()
        if self._camera is not None:
            p = self._correct(context, discrete_state, p)
        discrete_state.set_value(self._est, np.r_[p, x[self._fq]])

    def _correct(self, context, discrete_state, p):
        """p_B_hat corrected by the camera frame that arrived since the last update, if any."""
        cam, h = self._camera, self._h
        snap = context.get_discrete_state(self._snap).value().copy()
        last, S = snap[0], snap[1:].reshape(self._slots, -1)
        t = context.get_time()
        if abs(t - round(t * cam.rate) / cam.rate) < 0.25 * h:  # a capture time: remember p_B_hat now
            S = np.vstack([S[1:], np.r_[t, p]])
        frame = self.camera_input.Eval(context)
        if frame[0] > last + 0.25 * h:
            hit = np.flatnonzero(np.abs(S[:, 0] - frame[0]) < 0.25 * h)
            if hit.size:
                corr = cam.gain * (frame[1:] - S[hit[0], 1:])
                p = p + corr
                later = S[:, 0] > frame[0] + 0.25 * h
                S[later, 1:] += corr
            last = frame[0]
        discrete_state.set_value(self._snap, np.r_[last, S.ravel()])
        return p

    def set_start(self, context, p_B0: np.ndarray, theta0: np.ndarray) -> None:
        """Start from another grasp (object poses and joint angles)."""
        context.get_mutable_discrete_state(self._est).set_value(np.r_[p_B0, theta0])

    # --- outputs -----------------------------------------------------------
    def _calc_x_hat(self, context, output):
        output.SetFromVector(self.x_hat(context))

    def _calc_p_hat(self, context, output):
        output.SetFromVector(self.estimated_state_output.Eval(context)[self._obj_q])

    def _calc_geometry(self, context, output):
        output.set_value(self.geometry(self.estimated_state_output.Eval(context)))

    def _calc_zeta(self, context, output):
        output.SetFromVector(self.estimated_state_output.Eval(context)[self._obj_q[self._zeta_idx]])

    def _calc_zeta_dot(self, context, output):
        output.SetFromVector(self.estimated_state_output.Eval(context)[self._nq + self._obj_v[self._zeta_idx]])


def sensed_state_port(plant, estimator):
    """The state a controller reads: the estimator's x_hat when it has one
    (joint sensing), else the plant's true state."""
    port = getattr(estimator, "estimated_state_output", None)
    return port if port is not None else plant.get_state_output_port()
