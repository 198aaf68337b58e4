r"""The plant: what advances the state from the joint command and the control wrench.

A :class:`Plant` is reset once per run and then stepped by the loop: it takes the IK's
joint-rate command ``qd_k`` and the UAV controller's wrench ``B_f_ctrl`` and returns the
next state, recording whatever it did. The loop knows nothing else about it, so a plant
with rotors, servos and full forward dynamics plugs in behind the same two methods.

:class:`PaperPlant` is the paper's Section 3.2 scheme (steps 3 and 5) and the default:

* the joints follow the command exactly: ``q_k = q_{k-1} + qd_k dt`` and
  ``qdd_k = (qd_k - qd_{k-1}) / dt``;
* the base follows eq. 16/20 at ``(x_b,k-1, q_k)``, ``(nu_b,k-1, qd_k)``:
  ``a_b = H_b^{-1} (F_ctrl - rnea(q, v, [0, qdd_k])_b)``, one CRBA and one RNEA
  (gravity inside Pinocchio's RNEA, counted once);
* semi-implicit Euler: ``nu_b,k = nu_b,k-1 + a_b dt``, then the base pose by
  Pinocchio's ``integrate`` (the exact SE(3) exponential of ``nu_b,k dt``).

It records the joint torques the prescribed motion needs (``extras["joint_torque"]``),
the arm rows of the inverse dynamics at the state of step 5 with the base acceleration
just found: ``tau_k = rnea(q, v, [0, qdd_k])_m + H_bm^T a_b`` (RNEA is linear in the
acceleration, and its ``[0, qdd_k]`` and the CRBA's ``H_bm`` are those of eq. 16), the
same torque :func:`~pinuam.violations.step_generalized_forces` reconstructs from a result.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import pinocchio as pin

from ..dynamics import base_acceleration
from ..enums import PlantKind

if TYPE_CHECKING:
    from ..actuation.rotors import RotorSet
    from ..control.uav import UAVController
    from ..model import UAM
    from ..violations import LimitSet

__all__ = ["PaperPlant", "Plant", "StepFn"]

#: ``step(k, q, v, qd_cmd, B_f_ctrl) -> (q_k, B_a_B)``, as :meth:`Plant.step`.
StepFn = Callable[
    [int, np.ndarray, np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]
]


class Plant(ABC):
    """Advances the UAM's state one control step at a time.

    State convention: Pinocchio's ``q`` (``[W_p_B, quat xyzw, q_arm]``) and ``v``
    (``[B_v_B, B_omega_B, qd]``, the base twist LOCAL in B).
    """

    #: Which plant this is (recorded in the result).
    kind: PlantKind

    @abstractmethod
    def reset(self, uam: UAM, q0: np.ndarray, dt: float, n_steps: int) -> None:
        """Start a run of ``n_steps`` steps of ``dt`` [s] from configuration ``q0`` at rest."""

    @abstractmethod
    def initial_acceleration(
        self, q: np.ndarray, v: np.ndarray, B_f_ctrl: np.ndarray
    ) -> np.ndarray:
        """The base acceleration (6, LOCAL, in B) of the initial state under ``B_f_ctrl``."""

    @abstractmethod
    def step(
        self, k: int, q: np.ndarray, v: np.ndarray, qd_cmd: np.ndarray, B_f_ctrl: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Advance from the state ``k-1`` to the state ``k``.

        Args:
            k: Step index (1..N).
            q: Configuration ``k-1`` (not modified).
            v: Velocity ``k-1``; advanced **in place** to the velocity ``k``.
            qd_cmd: The IK's joint-rate command of step ``k`` (n) [rad/s].
            B_f_ctrl: The UAV controller's wrench on the base at its origin, in B (6)
                [N, N·m].

        Returns:
            ``(q_k, B_a_B)``: the new configuration and the base acceleration of the step
            (6, Pinocchio's LOCAL spatial acceleration in B) [m/s², rad/s²].
        """

    def stepper(self) -> StepFn:
        """The function the loop calls for :meth:`step` (a faster closure, if a plant has one)."""
        return self.step

    def records(self, last: int) -> dict[str, np.ndarray]:
        """Extra per-row arrays for the result, rows ``0..last`` (none by default)."""
        return {}

    def default_dt(self, uam: UAM) -> float | None:
        """The control step this plant runs at by default [s]; ``None``: the robot's."""
        return None

    def uav_controller(
        self, uam: UAM, q: np.ndarray, *, planar: bool, trim: bool = True
    ) -> UAVController | None:
        """The UAV controller this plant flies ``uam`` with; ``None``: the paper's PID."""
        return None

    #: The plant adds sensor noise: the loop calls :meth:`observe` every step.
    adds_noise: bool = False

    def observe(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The state the controllers see (the true state by default, no sensor noise)."""
        return q, v

    def wrench_state(self, last: int) -> NamedTuple | None:
        """Rotation, twist and applied base wrench of each row's base acceleration.

        ``None`` (the default): row ``k``'s acceleration was computed at the state ``k-1``
        with the control wrench of step ``k``, as in the paper's plant.
        """
        return None

    def describe(self) -> dict[str, Any]:
        """A JSON-ready description recorded with the run."""
        return {"plant": str(self.kind)}

    def limit_set(self, uam: UAM) -> LimitSet:
        """The limits a run is checked against: the URDF's and :meth:`rotor_model`'s."""
        from ..violations import LimitSet

        return LimitSet.from_uam(uam, self.rotor_model(uam))

    def rotor_model(self, uam: UAM) -> RotorSet | None:
        """The rotors against whose limits a run is checked: the robot's known layout.

        The paper's plant makes any wrench; its runs are checked against the rotors the
        robot would have (:func:`~pinuam.actuation.rotors.for_robot`, or the paper's quad
        X for the generated arms), ``None`` where none is known.
        """
        from ..actuation.rotors import default_rotors

        return default_rotors(uam)


class PaperPlant(Plant):
    """The Section 3.2 scheme: prescribed joints, eq. 16 base, semi-implicit Euler."""

    kind = PlantKind.PAPER

    def reset(self, uam: UAM, q0: np.ndarray, dt: float, n_steps: int) -> None:
        """Bind the model and allocate the step's work arrays."""
        self.uam, self.model, self.data = uam, uam.model, uam.model.createData()
        self.dt = float(dt)
        n = uam.n_dof
        self._a = np.zeros(self.model.nv)
        self._a_arm = self._a[6:]
        self._q_dyn = np.array(q0, dtype=float)  # (x_b,k-1, q_k): the configuration of step 5
        self._q_dyn_arm = self._q_dyn[7:]
        self._qd_prev = np.zeros(n)
        self.joint_torque = np.zeros((n_steps + 1, n))  # rows 0..N [N·m]
        self._fn = self._closure()  # one closure per run: it holds the previous command

    def initial_acceleration(
        self, q: np.ndarray, v: np.ndarray, B_f_ctrl: np.ndarray
    ) -> np.ndarray:
        """Eq. 16 at the initial state with no joint acceleration (and row 0's torques)."""
        a_b = base_acceleration(self.uam, q, v, np.zeros(self.uam.n_dof), B_f_ctrl)
        a = np.zeros(self.model.nv)
        a[:6] = a_b
        self.joint_torque[0] = pin.rnea(self.model, self.data, q, v, a)[6:]
        return a_b

    def records(self, last: int) -> dict[str, np.ndarray]:
        """``joint_torque`` (rows 0..last, n) [N·m]: what the prescribed motion needs."""
        return {"joint_torque": self.joint_torque[: last + 1].copy()}

    def step(
        self, k: int, q: np.ndarray, v: np.ndarray, qd_cmd: np.ndarray, B_f_ctrl: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Steps 3 and 5 of Section 3.2 (module docstring)."""
        return self._fn(k, q, v, qd_cmd, B_f_ctrl)

    def stepper(self) -> StepFn:
        """:meth:`step` as a closure over its arrays and Pinocchio calls (the hot loop).

        A subclass that overrides :meth:`step` gets its own ``step`` back.
        """
        if type(self).step is not PaperPlant.step:
            return self.step
        return self._fn

    def _closure(self) -> StepFn:
        """The closure behind :meth:`stepper`."""
        model, data, dt, a, a_arm = self.model, self.data, self.dt, self._a, self._a_arm
        q_dyn, q_dyn_arm, Ycrb = self._q_dyn, self._q_dyn_arm, self.data.Ycrb
        tau_rows = self.joint_torque
        crba, rnea, integrate = pin.crba, pin.rnea, pin.integrate
        qd_prev = [self._qd_prev]  # the previous command, rebound every step

        def step(
            k: int, q: np.ndarray, v: np.ndarray, qd_cmd: np.ndarray, B_f_ctrl: np.ndarray
        ) -> tuple[np.ndarray, np.ndarray]:
            nonlocal q_dyn_arm
            a_arm[:] = (qd_cmd - qd_prev[0]) / dt  # qdd_k
            qd_prev[0] = qd_cmd
            v[6:] = qd_cmd
            q_dyn[:] = q
            q_dyn_arm += qd_cmd * dt
            # CRBA fills Ycrb[1], the composite inertia of the whole UAM at the base = H_b;
            # its analytic spatial-inertia inverse replaces a 6x6 LAPACK solve (0.2 vs 4 us)
            M = crba(model, data, q_dyn)
            tau = rnea(model, data, q_dyn, v, a)
            a_b = Ycrb[1].inverse() @ (B_f_ctrl - tau[:6])
            tau_rows[k] = tau[6:] + M[:6, 6:].T @ a_b  # joint torques (module docstring)
            v[:6] += a_b * dt
            return integrate(model, q, v * dt), a_b

        return step
