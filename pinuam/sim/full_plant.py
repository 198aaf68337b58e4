r"""The full plant: rotors, joint servos and Pinocchio's forward dynamics (ABA).

Rotors with limits and lag, joint servos with torque limits, and ABA on the free-flyer
model.

One control step of ``dt`` (the loop's rate, 500 Hz by default) runs ``n = dt / h``
physics steps of ``h`` (1 kHz by default). Per control step:

1. the UAV controller's wrench ``[0, 0, U1, tau]`` is allocated to rotor thrust commands
   within their limits (:class:`~pinuam.actuation.Allocator`, attitude before altitude);
2. the IK's joint rates ``qd_cmd`` (clipped to the joint speed limits) define the servo
   reference ``q_ref(t) = q_ref,k-1 + qd_cmd (t - t_k-1)``, ``qdd_ref = (qd_cmd -
   qd_cmd,k-1) / dt``.

Per physics step (semi-implicit Euler with the base's linear velocity in W, first order
in ``h``, or RK4: :mod:`pinuam.sim.integrators`; ``docs/real_plant.md`` shows the
convergence):

3. the servos' computed torque on the floating-base model
   (:meth:`~pinuam.actuation.JointServos.floating_base_torque`: the arm's inertia as seen
   with a free base, ``H_m - H_bm^T H_b^-1 H_bm``, times the PD-corrected reference
   acceleration, plus the bias with the rotor wrench the motor model predicts from the
   commands, plus the friction feed-forward ``d qd_ref + f tanh(qd_ref / v_s)`` of the
   controllers' URDF when ``servo_friction_ff``), saturated at the effort limits. The PD
   runs at the physics rate, the servos' model terms (CRBA, ``nonLinearEffects``) at the
   control rate;
4. the motors' first-order response (RotorS time constants) moves each thrust toward its
   command (:func:`~pinuam.actuation.rotors.motor_step`, exact for a held command);
5. the joints' passive torques: the URDF position limits as unilateral stops, the URDF
   damping and Coulomb friction (:mod:`pinuam.actuation.joint_stops`), implicit in the
   Euler step;
6. ``a = ABA(q, v, [0, tau_arm], f_ext)`` with ``tau_arm`` the servo, friction and stop
   torques, the rotor wrench ``A T`` plus the wind on the base body (joint 1, in its
   LOCAL frame B), gravity inside ABA;
7. the integrator's step (:func:`~pinuam.sim.integrators.euler_step`, or
   :func:`~pinuam.sim.integrators.rk4_step` with the servo torques, thrusts and wind
   held over the step and the passive torques evaluated at each stage).

Rows (one per control step): row ``k`` records the state ``k``, the inputs applied from
it (thrusts, joint torques: the servos' plus friction and stops, external wrench) and
``a``, the acceleration ABA computed from that state and those inputs (Pinocchio's LOCAL
convention). With ``h = dt`` and the Euler integrator the rows replay exactly in another
engine: ``a_k = ABA(q_k, v_k, joint_torque_k, f_k)`` on the plain model, ``(q_k+1,
v_k+1) = euler_step(q_k, v_k, a_k, dt)``. ``B_a_B`` keeps the paper plant's meaning:
row ``k``, the base acceleration of the step that reached it (from the state ``k-1``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import pinocchio as pin

from ..actuation.allocation import Allocator
from ..actuation.joint_stops import PassiveJoints
from ..actuation.rotors import RotorSet, default_rotors, motor_step  # noqa: F401 (docs)
from ..actuation.servos import JointServos, ServoGains
from ..control.se3 import GeometricController
from ..control.uav import UAVController
from ..enums import PlantKind, StopReason
from ..errors import ParameterError, StopSimulation, require_positive
from ..violations import LimitSet
from .disturbances import ModelMismatch, SensorNoise, Wind, WindProcess, perturbed_model
from .integrators import INTEGRATORS, euler_step, rk4_step
from .plant import Plant
from .setup import default_dt

if TYPE_CHECKING:
    from ..model import UAM

__all__ = ["FullPlant", "WrenchState"]


class WrenchState(NamedTuple):
    """The state and applied wrench with which each row's base acceleration was computed.

    Attributes:
        W_R_B: Base orientations (N, 3, 3).
        B_nu_B: Base twists, LOCAL in B (N, 6).
        B_f_applied: Every wrench applied on the base at its origin, in B (N, 6).
    """

    W_R_B: np.ndarray
    B_nu_B: np.ndarray
    B_f_applied: np.ndarray


@dataclass
class _Rows:
    """Per-row records of the full plant."""

    rotor_thrust: np.ndarray
    rotor_thrust_cmd: np.ndarray
    rotor_thrust_setpoint: np.ndarray
    joint_torque: np.ndarray
    joint_torque_cmd: np.ndarray
    joint_rate_cmd: np.ndarray
    B_f_ext: np.ndarray
    a: np.ndarray
    quat: np.ndarray
    nu: np.ndarray
    B_f_applied: np.ndarray
    joint_servo_torque: np.ndarray
    joint_stop_torque: np.ndarray
    joint_friction_torque: np.ndarray


#: The stability bound of classical RK4 on the negative real axis, ``|lambda h| <= 2.785``.
RK4_REAL_STABILITY = 2.785


class FullPlant(Plant):
    """Rotors, servos and forward dynamics behind the plant interface (module docstring).

    Args:
        rotors: The rotor set; default :func:`default_rotors` of the model.
        physics_dt: Physics step ``h`` [s]; default 1 ms (1 kHz), or the control step when
            that is shorter. The control step must be a whole multiple of it.
        control_dt: The control step the loop uses by default [s]: default 2 ms (500 Hz),
            or the robot's own step where it needs a shorter one (the hextilt's 0.5 ms,
            :func:`pinuam.sim.default_dt`).
        servo_gains: Joint servo gains; default :meth:`ServoGains.default`.
        effort_limit: Joint torque limits [N·m]; default the URDF's.
        velocity_limit: Joint speed limits [rad/s]; default the URDF's.
        wind: Wind on the base.
        noise: Sensor noise on the state the controllers see.
        mismatch: How the plant's bodies differ from the controllers' model.
        joint_friction: Model the URDF joint damping and Coulomb friction (default on).
        joint_stops: Make the URDF position limits physical stops (default on).
        integrator: ``"euler"`` (semi-implicit, default) or ``"rk4"``
            (:mod:`pinuam.sim.integrators`).
        servo_friction_ff: The servos' friction feed-forward from the controllers'
            model's URDF damping and friction at the reference rate
            (:mod:`pinuam.actuation.servos`); default ``joint_friction``.
    """

    kind = PlantKind.FULL

    def __init__(
        self,
        rotors: RotorSet | None = None,
        *,
        physics_dt: float | None = None,
        control_dt: float | None = None,
        servo_gains: ServoGains | None = None,
        effort_limit: np.ndarray | float | None = None,
        velocity_limit: np.ndarray | float | None = None,
        wind: Wind | None = None,
        noise: SensorNoise | None = None,
        mismatch: ModelMismatch | None = None,
        joint_friction: bool = True,
        joint_stops: bool = True,
        integrator: str = "euler",
        servo_friction_ff: bool | None = None,
    ) -> None:
        if integrator not in INTEGRATORS:
            raise ParameterError(
                f"integrator must be one of {', '.join(INTEGRATORS)}, got {integrator!r}"
            )
        if servo_friction_ff is None:
            servo_friction_ff = joint_friction
        for name, flag in (
            ("joint_friction", joint_friction),
            ("joint_stops", joint_stops),
            ("servo_friction_ff", servo_friction_ff),
        ):
            if not isinstance(flag, (bool, np.bool_)):
                raise ParameterError(f"{name} must be True or False, got {flag!r}")
        for name, value, cls in (
            ("rotors", rotors, RotorSet),
            ("servo_gains", servo_gains, ServoGains),
            ("wind", wind, Wind),
            ("noise", noise, SensorNoise),
            ("mismatch", mismatch, ModelMismatch),
        ):
            if value is not None and not isinstance(value, cls):
                raise ParameterError(f"{name} must be a {cls.__name__}, got {type(value).__name__}")
        self.rotors = rotors
        self.physics_dt = (
            None if physics_dt is None else require_positive("physics_dt", physics_dt, "s")
        )
        self.control_dt = (
            None if control_dt is None else require_positive("control_dt", control_dt, "s")
        )
        self.servo_gains = servo_gains or ServoGains.default()
        self.effort_limit, self.velocity_limit = effort_limit, velocity_limit
        self.wind, self.noise, self.mismatch = wind or Wind(), noise or SensorNoise(), mismatch
        self.adds_noise = self.noise.active
        self.joint_friction, self.joint_stops = bool(joint_friction), bool(joint_stops)
        self.integrator = integrator
        self.servo_friction_ff = bool(servo_friction_ff)

    # ------------------------------------------------------------------ set-up
    def default_dt(self, uam: UAM) -> float | None:
        """The control step [s]: ``control_dt``, else 2 ms or the robot's shorter step."""
        if self.control_dt is not None:
            return self.control_dt
        return min(2e-3, default_dt(uam))

    def uav_controller(
        self, uam: UAM, q: np.ndarray, *, planar: bool, trim: bool = True
    ) -> UAVController | None:
        """The geometric SE(3) controller for a 3D robot; ``None`` (the paper's PID) if planar.

        ``trim``: hold the initial gravity moment (the start's trimmed hover).
        """
        if uam.is_planar:
            return None
        data = uam.model.createData()
        H_b = pin.crba(uam.model, data, q)[:6, :6]
        g_b = pin.computeGeneralizedGravity(uam.model, data, q)[:6]
        R = pin.XYZQUATToSE3(q[:7]).rotation
        yaw = float(np.arctan2(R[1, 0], R[0, 0]))
        return GeometricController(
            uam.m_total, uam.gravity, H_b[3:, 3:], q[:3], yaw,
            B_tau_trim=g_b[3:] if trim else np.zeros(3),
        )  # fmt: skip

    def reset(self, uam: UAM, q0: np.ndarray, dt: float, n_steps: int) -> None:
        """Bind the model, check the rotors and rates, allocate the rows, hover at rest.

        Raises:
            ParameterError: a rotor set that cannot make the hover thrust, or a control
                step that is not a whole multiple of the physics step.
        """
        h = self.physics_dt if self.physics_dt is not None else min(1e-3, dt)
        n_sub = int(round(dt / h))
        if n_sub < 1 or abs(n_sub * h - dt) > 1e-9 * dt:
            raise ParameterError(
                f"the control step dt = {dt} s must be a whole multiple of physics_dt = {h} s"
            )
        self.uam, self.dt, self.n_sub, self.h = uam, float(dt), n_sub, float(dt) / n_sub
        rotor_set = self.rotors or default_rotors(uam)
        if rotor_set is None:
            raise ParameterError(
                f"{uam.name}: no rotor layout is known for this model; give FullPlant(rotors=...)"
            )
        self.rotor_set = rotor_set
        self.rotor_set.check_hover(uam.m_total, uam.gravity)
        self.alloc = Allocator(self.rotor_set)
        self.A = self.rotor_set.allocation_matrix()
        self.servos = JointServos(
            uam, self.servo_gains, self.effort_limit, self.velocity_limit,
            friction_compensation=self.servo_friction_ff,
        )  # fmt: skip
        mis = self.mismatch
        self.model = perturbed_model(uam.model, mis) if mis and mis.active else uam.model
        self.data = self.model.createData()
        self.fext = pin.StdVec_Force()
        for _ in range(self.model.njoints):
            self.fext.append(pin.Force.Zero())
        self.wind_proc = WindProcess(self.wind, self.h)
        self.rng = np.random.default_rng(self.noise.seed)
        r, n, nv = len(self.rotor_set), uam.n_dof, uam.model.nv
        N = n_steps + 1
        self.rows = _Rows(*(np.zeros((N, c)) for c in (r, r, r, n, n, n, 6, nv, 4, 6, 6, n, n, n)))
        self._reset_joints(q0)
        # the unsaturated demand of the allocation (its weighted pseudoinverse), and what
        # the step needs to skip the bounded solve and the motor model's exponentials
        self._demand = np.linalg.pinv(self.alloc.W @ self.A) @ self.alloc.W
        self._lb, self._ub = self.rotor_set.thrust_min, self.rotor_set.thrust_max
        self._alpha_up = 1.0 - np.exp(-self.h / self.rotor_set.tau_up)
        self._alpha_down = 1.0 - np.exp(-self.h / self.rotor_set.tau_down)
        self._v_min = float(np.min(self.servos.velocity_limit))
        self._tau_full = np.zeros(uam.model.nv)
        self._B_f_ext = np.zeros(6)
        self.q_ref = np.array(q0[7:], dtype=float)
        self.qd_cmd_prev = np.zeros(n)
        self._qd_raw = np.zeros(n)  # the IK's last command (row 0 of a run stopped at once)
        self.thrust = np.zeros(r)

    def _reset_joints(self, q0: np.ndarray) -> None:
        """The passive joint model at the physics step (:mod:`pinuam.actuation.joint_stops`).

        The damping and friction are the plant's (``self.model``, with the mismatch); the
        servos' feed-forward has the controllers' (``uam.model``).

        Raises:
            ParameterError: ``rk4`` on joints too stiff for it at this step.
        """
        uam, n = self.uam, self.uam.n_dof
        H = pin.crba(self.model, self.model.createData(), q0)
        H = np.triu(H) + np.triu(H, 1).T
        m_min = 1.0 / np.diag(np.linalg.inv(H))[6:]  # the base and every other joint free
        self.passive = PassiveJoints.build(
            uam.q_lower, uam.q_upper, m_min, np.diag(H)[6:], self.h, self.model.damping[6:],
            self.model.friction[6:], stops=self.joint_stops, joint_friction=self.joint_friction,
        )  # fmt: skip
        self._arm0 = np.array(self.model.armature, dtype=float)
        self._model_aug = pin.Model(self.model)  # ABA's extra armature of the implicit step
        self._tau_servo = np.zeros(n)
        self._tau_stop, self._tau_fric = np.zeros(n), np.zeros(n)
        if self.integrator == "rk4":
            pj = self.passive
            lam_h = self.h * (pj.damping + pj.friction / pj.v_s + pj.d_stop) / m_min
            i = int(np.argmax(lam_h))
            if lam_h[i] > RK4_REAL_STABILITY:
                raise ParameterError(
                    f"integrator 'rk4' is unstable at physics_dt = {self.h:g} s: joint {i + 1}'s "
                    f"damping and friction slope give |lambda| h = {lam_h[i]:.3g} > "
                    f"{RK4_REAL_STABILITY}; use 'euler' (implicit in them), a smaller "
                    "physics_dt or joint_friction=False"
                )

    # ------------------------------------------------------------------ rows and steps
    def initial_acceleration(
        self, q: np.ndarray, v: np.ndarray, B_f_ctrl: np.ndarray
    ) -> np.ndarray:
        """The hover at rest: motors settled at the thrusts of ``B_f_ctrl``, servos holding."""
        self.thrust = self.alloc.allocate(B_f_ctrl[2:]).thrust.copy()
        self._servo_model = self.servos.floating_base_model(q, v)
        self._hold = (B_f_ctrl.copy(), self.thrust.copy(), np.zeros(self.uam.n_dof))
        self._q_end, self._v_end = q.copy(), v.copy()  # the loop advances its v in place
        zero = np.zeros(self.uam.n_dof)
        a0 = self._physics(q, v, self.q_ref, zero, zero, advance_wind=False)
        self._hover = (q[3:7].copy(), v[:6].copy(), self._B_f_applied.copy())  # B_a_B row 0
        return a0[:6]

    def step(
        self, k: int, q: np.ndarray, v: np.ndarray, qd_cmd: np.ndarray, B_f_ctrl: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """One control step: allocation, then ``n`` physics steps (module docstring).

        Row ``k-1`` records the state ``k-1`` with the inputs applied from it (the first
        physics step); the returned base acceleration is that of the first physics step.
        """
        if not np.isfinite(B_f_ctrl).all():
            raise StopSimulation(f"step {k}: non-finite control wrench", StopReason.DIVERGED)
        self._qd_raw = qd_cmd  # the IK's command, before the speed limits
        if np.abs(qd_cmd).max() > self._v_min:  # clip to the joint speed limits
            qd_cmd = self.servos.clip_rate(qd_cmd).qd
        qdd_ref = (qd_cmd - self.qd_cmd_prev) / self.dt
        self.qd_cmd_prev = qd_cmd
        demand = self._demand @ B_f_ctrl  # the pseudoinverse thrusts, unsaturated
        if (demand < self._lb).any() or (demand > self._ub).any():
            setpoint = self.alloc.allocate(B_f_ctrl[2:]).thrust  # attitude before altitude
        else:
            setpoint = demand
        self._hold = (B_f_ctrl.copy(), setpoint, qd_cmd)
        h, a_up, a_down = self.h, self._alpha_up, self._alpha_down
        a_first = np.zeros(6)
        for s in range(self.n_sub):
            # the motors: exact first-order response to the held setpoint (motor_step)
            self.thrust = self.thrust + np.where(setpoint > self.thrust, a_up, a_down) * (
                setpoint - self.thrust
            )
            if s == 0:  # the servos' model at the control rate, from the state k-1
                self._servo_model = self.servos.floating_base_model(q, v)
            a = self._physics(q, v, self.q_ref + qd_cmd * (s * h), qd_cmd, qdd_ref)
            if s == 0:  # row k-1: its state and the inputs applied from it
                self._record_row(k - 1, q, v, a, demand, setpoint)
                a_first = a[:6]
            if self.integrator == "euler":
                q, v[:] = euler_step(self.model, q, v, a, h)
            else:
                q, v[:] = rk4_step(self.model, q, v, h, self._held_accel, a)
        self.q_ref = self.q_ref + qd_cmd * self.dt
        # a copy: the loop's v is advanced in place by the next step, and a step cut short
        # (a StopSimulation) must leave the last row at the state k-1
        self._q_end, self._v_end = q, v.copy()
        return q, a_first

    def _physics(
        self, q: np.ndarray, v: np.ndarray, q_ref: np.ndarray, qd_ref: np.ndarray,
        qdd_ref: np.ndarray, advance_wind: bool = True,
    ) -> np.ndarray:  # fmt: skip
        """Servo torques, rotor and external wrench, ABA: the acceleration at ``(q, v)``.

        ``advance_wind=False`` evaluates with the current gust without drawing the next one
        (the rest state of row 0 and the last row, which no physics step follows).
        """
        # the servos' base wrench: the rotor thrust the motor model predicts from the
        # commands (equal to the actual thrust here; the wind is unknown to them)
        F_rotor = self.A @ self.thrust
        servo = self.servos.floating_base_torque(
            q, v, q_ref, qd_ref, qdd_ref, F_rotor, self._servo_model
        )
        if self.wind_proc.active:
            R = pin.XYZQUATToSE3(q[:7]).rotation
            W_f = self.wind_proc.step() if advance_wind else self.wind_proc.current()
            B_f = R.T @ W_f  # wind at the UAV CoG
            self._B_f_ext = np.concatenate([B_f, np.cross(self.uam.B_p_CoGbase, B_f)])
            self._B_f_applied = F_rotor + self._B_f_ext
        else:
            self._B_f_applied = F_rotor
        self.fext[1] = pin.Force(self._B_f_applied)
        self._tau_servo = servo.tau
        self._tau_cmd = servo.tau_unsaturated
        qj, qd = q[7:], v[6:]
        tau_f, tau_s, c_f, c_s, k_s = self.passive.torques(qj, qd)
        if self.integrator == "rk4":  # explicit: the stages evaluate them again
            self._tau_full[6:] = self._tau = servo.tau + tau_f + tau_s
            self._tau_fric, self._tau_stop = tau_f, tau_s
            return np.array(pin.aba(self.model, self.data, q, v, self._tau_full, self.fext))
        # implicit, linearised (joint_stops module docstring): an extra armature
        h = self.h
        arm_f, arm_s = h * c_f, h * c_s + (h * h) * k_s
        push = np.sign(tau_s)  # +1 at a lower stop, -1 at an upper one, 0 off
        tau_s = tau_s - (h * k_s) * qd
        self._model_aug.armature = np.concatenate([self._arm0[:6], self._arm0[6:] + arm_f + arm_s])
        self._tau_full[6:] = servo.tau + tau_f + tau_s
        a = np.array(pin.aba(self._model_aug, self.data, q, v, self._tau_full, self.fext))
        acted = tau_s - arm_s * a[6:]
        release = acted * push < 0  # it would pull: the joint leaves its stop in this step
        if release.any():  # this step without those stops (unilateral: they only push)
            tau_s = np.where(release, 0.0, tau_s)
            arm_s = np.where(release, 0.0, arm_s)
            self._model_aug.armature = np.concatenate(
                [self._arm0[:6], self._arm0[6:] + arm_f + arm_s]
            )
            self._tau_full[6:] = servo.tau + tau_f + tau_s
            a = np.array(pin.aba(self._model_aug, self.data, q, v, self._tau_full, self.fext))
            acted = tau_s - arm_s * a[6:]
        self._tau_fric = tau_f - arm_f * a[6:]  # the torques that acted
        self._tau_stop = acted
        self._tau = servo.tau + self._tau_fric + self._tau_stop
        return a

    def _held_accel(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """ABA at ``(q, v)`` with the step's servo torques and wrench held (an RK4 stage)."""
        tau_f, tau_s, _, _, _ = self.passive.torques(q[7:], v[6:])
        tau = np.zeros(self.model.nv)
        tau[6:] = self._tau_servo + tau_f + tau_s
        return np.array(pin.aba(self.model, self.data, q, v, tau, self.fext))

    def _record_row(
        self, k: int, q: np.ndarray, v: np.ndarray, a: np.ndarray, demand: np.ndarray,
        setpoint: np.ndarray,
    ) -> None:  # fmt: skip
        """Row ``k``: state ``k``, the inputs applied from it and the acceleration they give."""
        rows = self.rows
        rows.rotor_thrust_cmd[k] = demand  # the unsaturated demand
        rows.rotor_thrust_setpoint[k] = setpoint
        rows.rotor_thrust[k] = self.thrust
        rows.joint_torque[k] = self._tau
        rows.joint_torque_cmd[k] = self._tau_cmd
        rows.joint_rate_cmd[k] = self._qd_raw
        rows.B_f_ext[k] = self._B_f_ext
        rows.a[k] = a
        rows.quat[k] = q[3:7]
        rows.nu[k] = v[:6]
        rows.B_f_applied[k] = self._B_f_applied
        rows.joint_servo_torque[k] = self._tau_servo
        rows.joint_stop_torque[k] = self._tau_stop
        rows.joint_friction_torque[k] = self._tau_fric

    def _finish_row(self, last: int) -> None:
        """Row ``last`` (no step left from it): its state with the last command held."""
        B_f_ctrl, setpoint, qd_cmd = self._hold
        rs = self.rotor_set
        self.thrust = motor_step(
            self.thrust, setpoint, self.h, rs.tau_up, rs.tau_down, rs.thrust_min, rs.thrust_max
        )
        q, v = self._q_end, self._v_end
        self._servo_model = self.servos.floating_base_model(q, v)
        a = self._physics(q, v, self.q_ref, qd_cmd, np.zeros(self.uam.n_dof), advance_wind=False)
        self._record_row(last, q, v, a, self._demand @ B_f_ctrl, setpoint)

    # ------------------------------------------------------------------ observation, records
    def observe(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The state the controllers see: ``(q, v)`` with the sensor noise added."""
        nz = self.noise
        if not nz.active:
            return q, v
        rng, n = self.rng, self.uam.n_dof
        q_obs, v_obs = q.copy(), v.copy()
        q_obs[:3] += nz.position * rng.standard_normal(3)
        dR = pin.exp3(nz.attitude * rng.standard_normal(3))
        R = pin.XYZQUATToSE3(q[:7]).rotation @ dR
        q_obs[3:7] = pin.Quaternion(R).coeffs()
        q_obs[7:] += nz.joint * rng.standard_normal(n)
        v_obs[:3] += nz.velocity * rng.standard_normal(3)
        v_obs[3:6] += nz.rate * rng.standard_normal(3)
        v_obs[6:] += nz.joint_rate * rng.standard_normal(n)
        return q_obs, v_obs

    def records(self, last: int) -> dict[str, np.ndarray]:
        """The per-row arrays of the result file (``docs/real_plant.md``).

        Row ``k``: the state ``k``, the inputs applied from it (``rotor_thrust`` after the
        motors' first physics step, ``rotor_thrust_cmd`` the unsaturated demand of the
        control wrench, ``rotor_thrust_setpoint`` the allocation's thrusts within their
        limits, ``joint_torque``, ``B_f_ext``) and ``a``, ABA's acceleration from them.
        """
        self._finish_row(last)
        sl = slice(0, last + 1)
        rows = self.rows
        return {
            "rotor_thrust": rows.rotor_thrust[sl].copy(),
            "rotor_thrust_cmd": rows.rotor_thrust_cmd[sl].copy(),
            "rotor_thrust_setpoint": rows.rotor_thrust_setpoint[sl].copy(),
            "joint_torque": rows.joint_torque[sl].copy(),
            "joint_torque_cmd": rows.joint_torque_cmd[sl].copy(),
            "joint_rate_cmd": rows.joint_rate_cmd[sl].copy(),
            "B_f_ext": rows.B_f_ext[sl].copy(),
            "a": rows.a[sl].copy(),
            "joint_servo_torque": rows.joint_servo_torque[sl].copy(),
            "joint_stop_torque": rows.joint_stop_torque[sl].copy(),
            "joint_friction_torque": rows.joint_friction_torque[sl].copy(),
        }

    def limit_set(self, uam: UAM) -> LimitSet:
        """The limits this plant's runs are checked against: its servos' and its rotors'."""
        rs = self.rotor_model(uam)
        servos = getattr(self, "servos", None) or JointServos(
            uam, self.servo_gains, self.effort_limit, self.velocity_limit
        )
        return LimitSet(
            uam.q_lower, uam.q_upper, servos.velocity_limit, servos.effort_limit,
            None if rs is None else rs.thrust_min, None if rs is None else rs.thrust_max,
        )  # fmt: skip

    def rotor_model(self, uam: UAM) -> RotorSet | None:
        """The rotors of this plant (checked for saturation)."""
        return getattr(self, "rotor_set", None) or self.rotors or default_rotors(uam)

    def wrench_state(self, last: int) -> WrenchState:
        """Rotation, twist and applied wrench with which row ``k``'s ``B_a_B`` was computed.

        ``B_a_B[k]`` is the first physics step of step ``k``, from the state ``k-1`` with
        the inputs of row ``k-1`` (row 0: the hover at rest, row 0's own).
        """
        from ..result import quat_to_matrix

        r = self.rows
        prev = np.r_[0, np.arange(last)]  # row k -> row k-1
        quat, nu, B_f = r.quat[prev], r.nu[prev], r.B_f_applied[prev]
        quat[0], nu[0], B_f[0] = self._hover  # row 0: the hover at rest of B_a_B[0]
        return WrenchState(quat_to_matrix(quat), nu, B_f)

    def describe(self) -> dict[str, Any]:
        """What another engine needs to re-simulate the run (with the model's URDF)."""
        return {
            "plant": str(self.kind),
            "physics_dt_s": self.h,
            "control_dt_s": self.dt,
            "integrator": self.integrator,
            "integrator_model": (
                "semi-implicit Euler, base linear velocity in W, passive joint torques "
                "implicit (linearised)"
                if self.integrator == "euler"
                else "RK4 on (W_p, W_R_B exp(theta), q; W_v, B_w, qd), controls held"
            ),
            "joints": self.passive.to_dict(),
            "rotors": self.rotor_set.to_dict(),
            "gravity_mps2": [float(x) for x in self.model.gravity.linear],
            "servo_gains": {"kp": self.servo_gains.kp, "kd": self.servo_gains.kd},
            "servo_friction_ff": self.servos.to_dict(),
            "effort_limit_Nm": [float(x) for x in self.servos.effort_limit],
            "velocity_limit_radps": [float(x) for x in self.servos.velocity_limit],
            "wind": self.wind.to_dict(),
            "noise": self.noise.to_dict(),
            "mismatch": (self.mismatch or ModelMismatch()).to_dict(),
            "urdf_text": self.uam.urdf_text,
        }
