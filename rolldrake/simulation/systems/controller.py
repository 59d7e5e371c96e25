"""The object-motion controller of eqs. 25-26 as a LeafSystem, for any planar
grasp and fingers of any number of joints, with the internal-force command
f_int = N_B k_B chosen by a QP (compiled, `qp.py`; the MathematicalProgram
form is `reference.squeeze_qp_reference`).

    tau = J_F^T (B^T D_LB^T)^+ F + J_F^T N_B k_B                       (25)
    F   = Mbar_B (zeta_dd_d - K_V dzeta_dot - K_P dzeta) + hbar_B     (26)

(eq. 26 prints K_V delta_zeta; the damping acts on delta_zeta_dot). For a
redundant finger J_F^-1 becomes the dynamically consistent inverse and a
self-motion term acts in the null space of J_F^T (`kernels.eq26`, `eq25`).
M, C v and tau_g are the plant's, compiled from its inertias and checked
against it, or the plant's own calls for a hand that model does not cover
(`planar_dynamics.make_dynamics`); the arithmetic is compiled (`kernels.py`,
`qp.py`) and defined densely by `reference.py`.

Each control step (every control_period, held) first updates the squeeze when
it is due (every internal_force.period), then computes the torque with it.
Per-run data (squeeze, held torque, starting posture, QP failures) is the
Context's discrete state; the system keeps only constants.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from rolldrake.simulation.numerics.data import Gains, Squeeze, grasp_consts
from rolldrake.simulation.numerics.kernels import eq25_tau, eq26
from rolldrake.simulation.numerics.planar_dynamics import make_dynamics
from rolldrake.simulation.numerics.qp import OPTIMAL, squeeze_qp
from rolldrake.simulation.plant.hand import Hand
from rolldrake.simulation.scenario import InternalForce, ScenarioError, SelfMotion


class RollingController(LeafSystem):
    """Inputs `plant_state`, `geometry` (from ZetaEstimator), `zeta_desired`
    ([zeta_d, zeta_d_dot, zeta_d_ddot]); outputs `tau` (actuator order) and
    `internal_force` ((normal, tangential) per finger contact)."""

    def __init__(
        self,
        plant,
        hand: Hand,
        grasp,
        kp,
        kv,
        internal_force: InternalForce,
        self_motion: SelfMotion | None = None,
        control_period: float = 0.0,
    ):
        super().__init__()
        if internal_force.mode == "qp" and not internal_force.period > 0:
            raise ScenarioError(
                f"internal_force.period: the squeeze QP needs a period > 0, got {internal_force.period}"
            )
        self._dynamics = make_dynamics(plant, hand)  # x -> M, C v, tau_g (compiled when it covers the hand)
        self._consts = grasp_consts(plant, hand, grasp)
        self._I_M = len(kp)
        self._n = len(hand.fingers)
        self._fq, self._nu = self._consts.fq, self._consts.nu
        self._force = internal_force
        sm = self_motion or SelfMotion()
        self._gains = Gains(np.asarray(kp, float), np.asarray(kv, float), float(sm.kp), float(sm.kv))
        self._squeeze = Squeeze(
            mu=np.array([fc.friction for fc in grasp.finger_contacts], float),
            mu_O=np.array([oc.friction for oc in grasp.object_contacts], float),
            min_normal=float(internal_force.min_normal_for(grasp)),
            friction_margin=float(internal_force.friction_margin),
            tangential_weight=float(internal_force.tangential_weight),
        )
        # the compiled calls take them as plain tuples, which numba types faster than NamedTuples
        self._consts_t, self._gains_t = tuple(self._consts), tuple(self._gains)
        self.state_input = self.DeclareVectorInputPort("plant_state", plant.num_multibody_states())
        self.geometry_input = self.DeclareAbstractInputPort("geometry", AbstractValue.Make(None))
        self.desired_input = self.DeclareVectorInputPort("zeta_desired", 3 * self._I_M)
        self._f_int = self.DeclareDiscreteState(2 * self._n)
        self._theta_0 = self.DeclareDiscreteState(self._fq.size)
        self._qp_failures = self.DeclareDiscreteState(1)
        self._sampled = control_period > 0
        self._control_period = control_period
        # the QP runs every qp_every-th control step (its period is a multiple
        # of control_period), or as an event of its own when eq. 25 is not sampled
        self._qp_every = 0
        if self._sampled:
            self._tau = self.DeclareDiscreteState(self._nu)
            self.DeclarePeriodicDiscreteUpdateEvent(control_period, 0.0, self._step)
            self.tau_output = self.DeclareStateOutputPort("tau", self._tau)
            self._qp_every = max(1, round(internal_force.period / control_period))
        else:
            self.tau_output = self.DeclareVectorOutputPort("tau", self._nu, self._calc_tau)
            if internal_force.mode == "qp":
                self.DeclarePeriodicDiscreteUpdateEvent(internal_force.period, 0.0, self._step)
        self.internal_force_output = self.DeclareStateOutputPort("internal_force", self._f_int)
        # initialization: the starting posture, the first squeeze, then the first tau that uses it
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        squeeze = (
            f"internal-force QP: k_B every {internal_force.period:g} s"
            if internal_force.mode == "qp"
            else "k_B = 0 (no internal-force QP)"
        )
        self.diagram_note = (
            "τ = J_Fᵀ (BᵀD_LBᵀ)⁺ F + J_Fᵀ N_B k_B (eq. 25)\nF = M̄_B (ζ̈_d − K_V δζ̇ − K_P δζ) + h̄_B (eq. 26)\n" + squeeze
        )

    # --- eq. 25-26 -------------------------------------------------------
    def terms(self, x, geom, desired):
        """What eq. 25 needs at state x: (Jc, JbarT, W, F, (M_B, h_B)), see `kernels.eq26`."""
        Jc, JbarT, W, F, M_B, h_B = eq26(self._dynamics.stacked(x), self._consts_t, tuple(geom), desired, self._gains_t)
        return Jc, JbarT, W, F, (M_B, h_B)

    def _torque(self, x, geom, desired, f_local, theta_0, dyn=None):
        """Eq. 25 (`kernels.eq25_tau`) with the squeeze f_local and the
        self-motion towards theta_0; dyn = [M; C v; tau_g] at x if known."""
        dyn = self._dynamics.stacked(x) if dyn is None else dyn
        return eq25_tau(dyn, x, self._consts_t, tuple(geom), desired, self._gains_t, f_local, theta_0)

    def _calc_tau(self, context, output):
        output.SetFromVector(self.tau(context))

    def tau(self, context) -> np.ndarray:
        """Eq. 25 for the current inputs and state, in actuator order (one compiled call)."""
        x, geom, desired = (
            self.state_input.Eval(context),
            self.geometry_input.Eval(context),
            self.desired_input.Eval(context),
        )
        f_local = context.get_discrete_state(self._f_int).value()
        return self._torque(x, geom, desired, f_local, context.get_discrete_state(self._theta_0).value())

    def _initialize(self, context, discrete_state):
        x = self.state_input.Eval(context)
        theta_0 = x[self._fq].copy()
        discrete_state.set_value(self._theta_0, theta_0)
        self._update(context, discrete_state, theta_0, qp_due=True)

    def _step(self, context, discrete_state):
        self._update(context, discrete_state, context.get_discrete_state(self._theta_0).value(), self._qp_due(context))

    def _update(self, context, discrete_state, theta_0, qp_due: bool):
        """A control step: when the squeeze is due the QP picks it on this
        step's inputs, then the sampled torque uses it."""
        x, geom, desired = (
            self.state_input.Eval(context),
            self.geometry_input.Eval(context),
            self.desired_input.Eval(context),
        )
        dyn = self._dynamics.stacked(x)
        local = context.get_discrete_state(self._f_int).value()
        if self._force.mode == "qp" and qp_due:
            new = self._qp_solve(dyn, geom, desired)
            if new is None:
                failures = context.get_discrete_state(self._qp_failures).value()
                discrete_state.set_value(self._qp_failures, failures + 1.0)
            else:
                discrete_state.set_value(self._f_int, new)
                new.flags.writeable = False  # as the state's own value(): one compiled signature
                local = new
        if self._sampled:
            theta_0 = np.asarray(theta_0)
            theta_0.flags.writeable = False
            discrete_state.set_value(self._tau, self._torque(x, geom, desired, local, theta_0, dyn))

    def _qp_due(self, context) -> bool:
        if self._qp_every <= 1:  # QP event of its own, or every control step
            return True
        return round(context.get_time() / self._control_period) % self._qp_every == 0

    def qp_failures(self, context) -> int:
        """How many times the squeeze QP found no solution (the last squeeze was kept)."""
        return int(context.get_discrete_state(self._qp_failures).value()[0])

    # --- internal-force command --------------------------------------------
    def internal_force_qp(self, x, geom, desired):
        """N_B k_B minimizing |k_B|^2 + tangential_weight * (sum of the squared
        tangential forces of every contact) such that f_CB = f_0 + N_B k_B and
        the eq. 11 force between objects all have normal component >=
        min_normal and lie in the cone of friction friction_margin * mu.
        Returns local components (normal, tangential) per finger contact, or
        None if infeasible (docs/decisions/internal-force-command.md: the tangential term keeps
        the contacts from creeping under the contact model's regularized
        friction)."""
        return self._qp_solve(self._dynamics.stacked(x), geom, desired)

    def _qp_solve(self, dyn, geom, desired):
        """N_B k_B's (normal, tangential) components per finger contact from
        one compiled call (`qp.squeeze_qp`: eq. 11 and cone rows, the cost,
        the Goldfarb-Idnani solve), or None when the QP has no solution;
        dyn = [M; C v; tau_g] at the state of geom."""
        local, status = squeeze_qp(dyn, self._consts_t, tuple(geom), desired, self._gains_t, tuple(self._squeeze))
        return local if status == OPTIMAL else None
