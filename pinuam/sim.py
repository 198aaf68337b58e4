"""The simulation loop of Section 3.2 (steps 1-5), on Pinocchio.

At every step ``k`` (``t_k = k dt``), from the state ``k-1``:

1. the secondary objective's gradient at ``q_{k-1}`` gives ``qd0`` (eq. 11);
2. the desired inertial EE velocity becomes the velocity relative to the base,
   in body axes (eq. 17):
   ``B_v_e = R^T (W_v_e,k - W_v_b - W_omega_b x W_r_b,EE)``
   ``= R^T W_v_e,k - (B_v_b + B_omega_b x B_r_b,EE)`` — the second term is also what
   the base columns of the body-frame EE Jacobian give from the LOCAL base twist;
3. the IK (eq. 18) with the body-frame Jacobian ``J_{k-1}`` gives ``qd_k``;
   ``qdd_k = (qd_k - qd_{k-1}) / dt``; ``q_k = q_{k-1} + qd_k dt``;
4. the hover PID gives ``U1, U2`` from the state ``k-1`` (eq. 4-5) → control
   part of ``F_b`` (eq. 19); gravity is inside Pinocchio's RNEA, counted once.
   Step 4 depends on the state ``k-1`` only, so the loop runs it before the IK
   and hands its wrench to controllers that predict the base (``kin.B_f_ctrl``);
5. eq. 16/20 at ``(x_b,k-1, q_k)``, ``(nu_b,k-1, qd_k)``:
   ``a_b = H_b^{-1} (F_ctrl - rnea(q, v, [0, qdd_k])_b)`` — one CRBA, one RNEA —
   then semi-implicit Euler: ``nu_b,k = nu_b,k-1 + a_b dt`` and the base pose
   by Pinocchio's ``integrate`` (exact SE(3) exponential of ``nu_b,k dt``).

The base twist is kept in the LOCAL frame (Pinocchio's free flyer); the
inertial quantities of the paper are recovered in :class:`~pinuam.result.Result`.
Body-frame kinematics (EE Jacobian and position, arm CoG and its Jacobian)
depend on the joint angles only, so they are evaluated with the base at the
identity; the base pose enters through its rotation ``R`` alone. The start is
a trimmed hover (``trim=True``): the attitude loops hold the initial gravity
moment, zero for the paper's arms whose CoG starts under the UAV CoG.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from . import __version__
from .control.ik import IKController, make_controller
from .control.objectives import CogOffset
from .control.uav import HoverController
from .errors import ControllerError, ParameterError, require_nonnegative, require_positive
from .model import UAM
from .params import PAPER_DT, PAPER_K0, HoverGains
from .posture import balanced_posture, default_task_axes, paper_posture
from .result import Result, quat_to_matrix
from .trajectories import Trajectory, get_trajectory

#: Variants of eq. 17 (for the reproduction study; the default is the paper's equation).
EQ17_VARIANTS = ("full", "no-rotation", "no-omega", "no-base")


@dataclass(frozen=True)
class StopCriteria:
    """Thresholds that end a run early (Section 5), all in SI units; ``inf`` disables.

    Attributes:
        max_joint_speed: Any ``|qd_i|`` above it stops with ``"joint_speed"`` [rad/s].
        max_uav_translation: Horizontal UAV translation from the start above it stops
            with ``"uav_translation"`` [m].
        max_ee_error: EE position error above it stops with ``"ee_error"`` [m].
        max_tilt: Tilt of the UAV above it (or any non-finite state) stops with
            ``"diverged"`` [rad], in (0, pi]; ``inf`` means pi (only a non-finite state
            or a UAV upside down stops the run).
    """

    max_joint_speed: float = math.inf
    max_uav_translation: float = math.inf
    max_ee_error: float = math.inf
    max_tilt: float = 1.0

    def __post_init__(self) -> None:
        for name in ("max_joint_speed", "max_uav_translation", "max_ee_error", "max_tilt"):
            v = float(getattr(self, name))
            if not v > 0:
                raise ParameterError(f"{name} must be positive, got {v}")
        if math.isinf(self.max_tilt):
            object.__setattr__(self, "max_tilt", math.pi)
        elif self.max_tilt > math.pi:
            raise ParameterError(f"max_tilt must be at most pi rad, got {self.max_tilt}")

    @classmethod
    def workspace(cls, joint_speed=2.0, uav_translation=0.02, ee_error=0.005) -> StopCriteria:
        """The thresholds of Section 5: 2 rad/s, 0.02 m, 5 mm."""
        return cls(joint_speed, uav_translation, ee_error)


class StopSimulation(Exception):
    """Raised by a controller inside the loop to end the run with ``reason``.

    The loop keeps every row computed so far and records ``reason`` (one of
    :data:`pinuam.result.STOP_REASONS`, e.g. ``"joint_limit"``).
    """

    def __init__(self, reason: str, message: str = "") -> None:
        super().__init__(message or reason)
        self.reason = reason


class StepKinematics:
    """Body-frame kinematics of the state ``k-1`` handed to controllers and objectives.

    Body-frame quantities depend on the joint angles only, so the loop evaluates
    them with Pinocchio at a configuration whose base is at the identity
    (then "world" = B); the base pose enters only through :attr:`W_R_B`.

    Attributes:
        q_arm: Joint angles (n) [rad].
        W_R_B: Base orientation (3x3).
        B_nu_B: Base twist in B (6) [m/s, rad/s].
        B_J_full: EE Jacobian in B (6 x nv): columns 0-5 map the LOCAL base twist,
            columns 6.. the joint rates, to the EE velocity (linear, angular) in B.
        B_J_EE: EE position Jacobian w.r.t. the arm joints, in B (3xn) [m/rad].
        B_J_task: Its task rows (m x n): (x, z) planar, (x, y, z) 3D.
        B_r_EE: EE position relative to the base origin, in B (3) [m].
        B_p_G: Arm CoG relative to the UAV CoG, in B (3) [m]; ``B_p_G[0]`` = x_G,man.
        B_J_G: Its Jacobian w.r.t. the arm joints, in B (3xn) [m/rad].
        uam: The model (for controllers that need dynamics).
        q, v: The full Pinocchio state ``k-1`` (v's base part in B). Read-only: the
            loop reuses these arrays.
        dt: Time step [s]; k: step index; task_rows: slice/index of the task axes.
        B_f_ctrl: This step's rotor control wrench on the base, in B (6) [N, N·m]
            (step 4 runs before the IK; it depends on the state k-1 only).
    """

    __slots__ = (
        "W_R_B",
        "B_J_full",
        "B_J_task",
        "B_r_EE",
        "B_p_G",
        "B_J_G",
        "uam",
        "q",
        "v",
        "dt",
        "task_rows",
        "k",
        "B_f_ctrl",
    )

    # views made on demand: the default controllers don't read them (hot loop)
    @property
    def q_arm(self) -> np.ndarray:
        return self.q[7:]

    @property
    def B_nu_B(self) -> np.ndarray:
        return self.v[:6]

    @property
    def B_J_EE(self) -> np.ndarray:
        return self.B_J_full[:3, 6:]

    @property
    def W_J_EE(self) -> np.ndarray:
        """EE Jacobian LOCAL_WORLD_ALIGNED (6 x nv): base columns take the LOCAL base twist."""
        R = self.W_R_B
        J = self.B_J_full
        return np.vstack([R @ J[:3], R @ J[3:]])

    @property
    def W_p_EE(self) -> np.ndarray:
        """EE position in W (3) [m]."""
        return self.q[:3] + self.W_R_B @ self.B_r_EE


def default_dt(uam: UAM) -> float:
    """The time step a UAM runs at by default [s].

    The paper's 2 ms, except for a robot whose :class:`~pinuam.robots.RobotSpec`
    asks for less (the hextilt: its small inertia puts the explicit attitude
    damping of Table 3 at its stability edge at 2 ms; see ``docs/controllers.md``).
    """
    from .robots import spec_of

    spec = spec_of(uam)
    return float(spec.dt) if spec is not None else PAPER_DT


def _arm_wrench_series(uam: UAM, R, nu, acc, U) -> np.ndarray:
    """Vectorised :func:`pinuam.dynamics.arm_wrench_on_base` over all rows (N, 6)."""
    Y = uam.model.inertias[UAM.BASE_JOINT_ID]
    m, c, Ic = Y.mass, np.asarray(Y.lever), np.asarray(Y.inertia)

    def times_inertia(x):  # Y * motion
        f = m * (x[:, :3] - np.cross(c, x[:, 3:]))
        n = x[:, 3:] @ Ic.T + np.cross(c, f)
        return f, n

    fa, na = times_inertia(acc)
    fv, nv_ = times_inertia(nu)
    w, v = nu[:, 3:], nu[:, :3]
    f = fa + np.cross(w, fv)
    n = na + np.cross(w, nv_) + np.cross(v, fv)
    B_g = np.einsum("nji,j->ni", R, uam.model.gravity.linear)  # R^T g per row
    fg = m * B_g
    f_arm = f - fg
    f_arm[:, 2] -= U[:, 0]
    n_arm = n - np.cross(c, fg) - U[:, 1:]
    n_arm -= np.cross(c, f_arm)  # moment about the UAV CoG
    return np.column_stack([f_arm, n_arm])


def simulate(
    uam: UAM,
    trajectory: str | Trajectory = "horizontal-line",
    controller: str | IKController = "nullspace",
    *,
    dt: float | None = None,
    k0: float = PAPER_K0,
    q0=None,
    t_max: float | None = None,
    stop: StopCriteria | None = None,
    gains: HoverGains | None = None,
    objective=None,
    gradient: str = "analytic",
    eq17: str = "full",
    ee_gain: float = 0.0,
    planar: bool | None = None,
    task_axes=None,
    trim: bool = True,
    uav: HoverController | None = None,
) -> Result:
    """Run the Section 3.2 loop for one trajectory and return the :class:`Result`.

    Args:
        uam: The aerial manipulator.
        trajectory: A name (``horizontal-line``, ``tilted-line``, ``circle``) or a
            :class:`~pinuam.trajectories.Trajectory`; it is placed at the initial EE.
        controller: ``"pseudoinverse"`` (eq. 9), ``"nullspace"`` (eq. 10-11) or an
            :class:`~pinuam.control.ik.IKController`.
        dt: Time step [s]; default the robot's (:func:`default_dt`: the paper's 2e-3 s
            except where a robot needs a shorter one).
        k0: Null-space weight of eq. 11 (paper: 2e3).
        q0: Initial joint angles [rad]; default :func:`~pinuam.posture.paper_posture`
            (generated UAMs) or :func:`~pinuam.posture.balanced_posture`.
        t_max: Simulated-time cap [s]; required for open-ended trajectories.
        stop: Early-stop thresholds (:class:`StopCriteria`).
        gains: Hover PID gains (Table 3 by default).
        objective: Secondary objective for the null-space controller (CoG, eq. 13).
        gradient: ``"analytic"`` or ``"finite-difference"`` (eq. 15) CoG gradient.
        eq17: ``"full"`` (the paper's eq. 17) or a variant for the reproduction
            study: ``"no-rotation"`` (inertial vector used as body vector),
            ``"no-omega"`` (drops omega x r), ``"no-base"`` (ignores base motion).
        ee_gain: Optional EE position feedback [1/s] added to the desired velocity
            (0 = the paper's pure feed-forward).
        planar: The planar problem (x, z task, CoG objective on x only, and for a planar
            model the z and pitch PID of the paper) or the 3D path (x, y, z task unless
            ``task_axes`` says otherwise, CoG objective on x and y, z, roll, pitch, yaw PID);
            default ``uam.planar``. A 3D model keeps its roll and yaw loops either way.
        task_axes: World/body axes of the EE position task, e.g. ``(0, 2)`` for x, z;
            default ``(0, 2)`` when planar, else the robot's
            (:func:`~pinuam.posture.default_task_axes`: (x, y, z) for a 3D arm).
        trim: Start in a trimmed hover: the attitude loops get the constant torque that
            holds the initial posture (non-zero only when the CoG is off the thrust
            axis, as for the example-robot-data robots; zero for the paper's arms).
        uav: A hover controller of your own (gains, feed-forward, trim and the
            integrator states ``int_z``, ``int_pitch``, ... as you set them: it is used
            as given, not reset); ``gains`` and ``trim`` are then ignored. It is updated
            in place, so after the run it holds the final integrator states.

    Raises:
        ParameterError: non-positive ``dt``, negative ``k0``, bad ``t_max``.
        TrajectoryError, ControllerError: unknown names.
    """
    dt = default_dt(uam) if dt is None else require_positive("dt", dt, "s")
    k0 = require_nonnegative("k0", k0)
    ee_gain = require_nonnegative("ee_gain", ee_gain)
    if eq17 not in EQ17_VARIANTS:
        raise ParameterError(f"unknown eq17 variant {eq17!r}; choose one of {EQ17_VARIANTS}")
    traj = get_trajectory(trajectory)
    T = traj.duration
    if t_max is not None:
        t_max = require_positive("t_max", t_max, "s")
        T = min(T, t_max)
    if not math.isfinite(T):
        raise ParameterError(f"trajectory {traj.name!r} is open-ended: give t_max")
    stop = stop or StopCriteria()
    planar = uam.planar if planar is None else bool(planar)
    if task_axes is None:
        task_axes = (0, 2) if planar else default_task_axes(uam)
    task_axes = tuple(int(i) for i in task_axes)
    if (
        not task_axes
        or len(set(task_axes)) != len(task_axes)
        or any(i not in (0, 1, 2) for i in task_axes)
    ):
        raise ParameterError(f"task_axes must be distinct axes among 0, 1, 2; got {task_axes}")
    _slices = {(0, 2): slice(0, 3, 2), (0, 1, 2): slice(0, 3), (0, 1): slice(0, 2)}
    rows = _slices.get(task_axes, list(task_axes))
    m_task = len(task_axes)
    if objective is None and not isinstance(controller, IKController):
        objective = CogOffset(axes=(0,) if planar else (0, 1), gradient=gradient, uam=uam)
    ctrl = make_controller(controller, k0=k0, objective=objective)
    if ctrl.uses_objective and uam.n_dof <= m_task:
        axes = "".join("xyz"[a] for a in task_axes)
        raise ControllerError(
            f"{uam.name}: the {ctrl.name} controller needs a redundant arm, but its "
            f"{uam.n_dof} joints are not redundant for the {m_task}-D task ({axes}); use "
            "pseudoinverse or generalized-jacobian"
        )
    if uam.n_dof < m_task:
        raise ControllerError(
            f"{uam.name}: {uam.n_dof} joints cannot track a {m_task}-D position task"
        )

    model, data = uam.model, uam.data
    n = uam.n_dof
    if q0 is None:
        q_arm0 = (
            paper_posture(uam)
            if uam.params is not None
            else balanced_posture(uam, task_axes=task_axes, cog_axes=(0,) if planar else None)
        )
    else:
        q_arm0 = np.asarray(q0, dtype=float).reshape(-1)
        if q_arm0.size != n or not np.all(np.isfinite(q_arm0)):
            raise ParameterError(f"q0 must hold {n} finite joint angles, got {q0!r}")

    N = int(round(T / dt))
    if N < 1:
        raise ParameterError(f"dt = {dt} s is longer than the {T} s to simulate")
    t = np.arange(N + 1) * dt
    q = uam.configuration(q_arm0)
    v = np.zeros(model.nv)
    a = np.zeros(model.nv)
    fid = uam.ee_frame_id
    root = uam.arm_root_joint
    pin.framesForwardKinematics(model, data, q)
    W_p_EE0 = data.oMf[fid].translation.copy()  # base at the origin: B_r_EE = W_p_EE
    dP, dV = traj.sample(t)
    P_des = W_p_EE0 + dP
    V_des = dV

    # hover trim: at rest the base rows need f_ctrl = g_b (generalized gravity, in B)
    g_b0 = pin.computeGeneralizedGravity(model, data, q)[:6]
    tau_trim = g_b0[3:6] if trim else np.zeros(3)
    # the planar (z, pitch) PID only for a model that cannot leave its xz plane; a 3D robot
    # run with planar=True keeps its roll and yaw loops (planar = task and objective only)
    planar_uav = planar and uam.planar
    if planar_uav:
        tau_trim = np.array([0.0, tau_trim[1], 0.0])
    if uav is None:
        uav = HoverController(
            uam.m_total, uam.gravity, gains, planar=planar_uav, z_ref=q[2], B_tau_trim=tau_trim
        )
    elif not isinstance(uav, HoverController):
        raise ControllerError(f"uav must be a HoverController, got {type(uav).__name__}")

    # preallocated records
    Q = np.empty((N + 1, model.nq))
    Vr = np.empty((N + 1, model.nv))
    Ab = np.zeros((N + 1, 6))
    Fr = np.zeros((N + 1, 6))  # control wrench rows; U = its entries 2..5
    EE = np.empty((N + 1, 3))
    PG = np.empty((N + 1, 3))
    Q[0] = q
    Vr[0] = v
    Fr[0, 2:] = (uav.hover_thrust, *uav.tau_trim)
    # row 0: the base acceleration of the initial state at rest under the hover thrust
    f0 = np.zeros(6)
    f0[2] = uav.hover_thrust
    f0[3:] = uav.tau_trim
    Ab[0] = np.linalg.solve(
        pin.crba(model, data, q)[:6, :6], f0 - pin.rnea(model, data, q, v, a)[:6]
    )

    kin = StepKinematics()
    kin.uam = uam
    kin.dt = dt
    kin.task_rows = rows
    kin.v = v  # updated in place
    # (task rows, arm columns) of the 6 x nv body-frame EE Jacobian, as one index
    if isinstance(rows, slice):
        task_index = (rows, slice(6, None))
    else:
        task_index = np.ix_(rows, range(6, 6 + n))
    c_base = uam.B_p_CoGbase
    has_c = bool(np.any(c_base))
    v_base, v_arm, a_arm = v[:6], v[6:], a[6:]  # views: v and a are updated in place
    q_dyn = q.copy()  # (x_b,k-1, q_k): the configuration of step 5
    q_dyn_arm = q_dyn[7:]
    qd_prev = np.zeros(n)
    f_ctrl = np.zeros(6)
    kin.B_f_ctrl = f_ctrl  # updated in place each step, before the IK
    cos_tilt = -1.0 if stop.max_tilt >= math.pi else math.cos(stop.max_tilt)
    jmax, tmax_x, emax = stop.max_joint_speed, stop.max_uav_translation, stop.max_ee_error
    check_speed = math.isfinite(jmax)
    check_trans = math.isfinite(tmax_x)
    check_err = math.isfinite(emax)
    x0, y0 = q[0], q[1]
    LWA = pin.LOCAL_WORLD_ALIGNED
    joint_jacobians = pin.computeJointJacobians
    frame_jacobian = pin.getFrameJacobian
    frame_placement = pin.updateFramePlacement
    subtree_jacobian = pin.jacobianSubtreeCenterOfMass
    crba, rnea, integrate = pin.crba, pin.rnea, pin.integrate
    com, Ycrb = data.com, data.Ycrb
    se3_of = pin.XYZQUATToSE3
    q_body = pin.neutral(model)  # base at the identity: Pinocchio's world = B
    full, no_rot, no_omega, no_base = (eq17 == s for s in EQ17_VARIANTS)
    fast17 = full and not ee_gain
    V_des_l = V_des.tolist()
    reason = "completed" if T == traj.duration else "time_cap"
    last = N
    wall0 = time.perf_counter()
    for k in range(1, N + 1):
        # ---- kinematics of the state k-1, in the body frame B (base at the identity)
        q_body[7:] = q[7:]
        joint_jacobians(model, data, q_body)  # one FK pass for both Jacobians below
        B_J_full = frame_jacobian(model, data, fid, LWA)
        B_r_EE = frame_placement(model, data, fid).translation
        J_G = subtree_jacobian(model, data, root)  # data.com[root] is in WORLD (= B) here
        R = se3_of(q[:7]).rotation
        R_l = R.tolist()
        B_p_G = com[root] - c_base if has_c else com[root]
        EE[k - 1] = B_r_EE
        PG[k - 1] = B_p_G
        kin.W_R_B = R
        kin.B_J_full = B_J_full
        kin.B_J_task = B_J_full[task_index]
        kin.B_r_EE = B_r_EE
        kin.B_p_G = B_p_G
        kin.B_J_G = J_G[:, 6:]
        kin.q = q
        kin.k = k
        # ---- stop checks on the state k-1
        q_l_z = q[2]
        if not R_l[2][2] > cos_tilt:
            reason, last = "diverged", k - 1
            break
        if check_err and math.dist(q[:3] + R @ B_r_EE, P_des[k - 1]) > emax:
            reason, last = "ee_error", k - 1
            break
        if check_trans and math.hypot(q[0] - x0, q[1] - y0) > tmax_x:
            reason, last = "uav_translation", k - 1
            break
        # ---- step 2: eq. 17, EE velocity relative to the base, in body axes; the base
        # columns of the body-frame EE Jacobian give v_b + omega_b x r_b,EE in B
        v_l = v.tolist()
        if fast17:
            # R^T W_v_des - (B_v_b + B_omega_b x B_r_EE), in floats (3-vectors: ~3x cheaper)
            dx, dy, dz = V_des_l[k]
            vx, vy, vz, wx, wy, wz = v_l[:6]
            rx, ry, rz = B_r_EE.tolist()
            (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R_l
            B_v_e = np.array((
                r00 * dx + r10 * dy + r20 * dz - vx - wy * rz + wz * ry,
                r01 * dx + r11 * dy + r21 * dz - vy - wz * rx + wx * rz,
                r02 * dx + r12 * dy + r22 * dz - vz - wx * ry + wy * rx,
            ))
        else:
            RT = R.T
            W_v_des = V_des[k]
            if ee_gain:
                W_v_des = W_v_des + ee_gain * (P_des[k - 1] - q[:3] - R @ B_r_EE)
            if full:  # the base columns of the body EE Jacobian: v_b + omega_b x r_b,EE
                B_v_e = RT @ W_v_des - B_J_full[:3, :6] @ v_base
            elif no_omega:
                B_v_e = RT @ W_v_des - v[:3]
            elif no_rot:
                B_v_e = W_v_des - R @ (B_J_full[:3, :6] @ v_base)
            else:  # no_base
                B_v_e = RT @ W_v_des
        # ---- step 4 (uses the state k-1 only, so it may come first): hover PID (eq. 4-5)
        # -> control part of eq. 19; controllers that predict the base motion read it
        W_zdot = R_l[2][0] * v_l[0] + R_l[2][1] * v_l[1] + R_l[2][2] * v_l[2]
        U1, tx, ty, tz = uav.update(q_l_z, W_zdot, R_l, v_l[3:6], dt)
        f_ctrl[2:] = U1, tx, ty, tz
        # ---- steps 1 and 3: IK (eq. 18) with J_{k-1} and qd0 at q_{k-1}
        try:
            qd = ctrl.joint_velocity(kin, B_v_e[rows])
        except StopSimulation as stop_exc:
            reason, last = stop_exc.reason, k - 1
            break
        if qd is None:
            reason, last = "singular", k - 1
            break
        qdd = (qd - qd_prev) / dt
        qd_prev = qd
        # ---- step 5: eq. 16/20 at (x_b,k-1, q_k), (nu_b,k-1, qd_k)
        v_arm[:] = qd
        a_arm[:] = qdd
        q_dyn[:] = q
        q_dyn_arm += qd * dt
        # CRBA fills Ycrb[1], the composite inertia of the whole UAM at the base = H_b;
        # its analytic spatial-inertia inverse replaces a 6x6 LAPACK solve (0.2 us vs 4 us)
        crba(model, data, q_dyn)
        a_b = Ycrb[1].inverse() @ (f_ctrl - rnea(model, data, q_dyn, v, a)[:6])
        v_base += a_b * dt
        q = integrate(model, q, v * dt)
        Q[k] = q
        Vr[k] = v
        Ab[k] = a_b
        Fr[k] = f_ctrl
        if check_speed and max(abs(qd.max()), abs(qd.min())) > jmax:
            reason, last = "joint_speed", k
            break
    wall = time.perf_counter() - wall0
    # kinematics of the last recorded state
    q_body[7:] = Q[last, 7:]
    pin.framesForwardKinematics(model, data, q_body)
    EE[last] = data.oMf[fid].translation
    pin.jacobianSubtreeCenterOfMass(model, data, q_body, root)
    PG[last] = data.com[root] - c_base
    if reason == "completed" and last == N and not np.all(np.isfinite(Q[last])):
        reason = "diverged"

    sl = slice(0, last + 1)
    R_all = quat_to_matrix(Q[sl, 3:7])
    W_p_EE = Q[sl, :3] + np.einsum("nij,nj->ni", R_all, EE[sl])  # B_r_EE -> W
    nu = Vr[sl, :6]
    Ur = Fr[sl, 2:]
    w_arm = _arm_wrench_series(uam, R_all, nu, Ab[sl], Ur)
    meta = {
        "n_dof": n,
        "robot": uam.name,
        "robot_source": uam.source,
        "params": uam.params.to_dict() if uam.params is not None else None,
        "planar": planar,
        "task_axes": list(task_axes),
        "controller": ctrl.name,
        "trajectory": traj.name,
        "dt": dt,
        "k0": getattr(ctrl, "k0", 0.0),
        "gradient": gradient,
        "eq17": eq17,
        "ee_gain": ee_gain,
        "q0": [float(x) for x in q_arm0],
        "pinuam_version": __version__,
        "trajectory_spec": traj.describe(),
    }
    return Result(
        t=t[sl],
        W_p_B=Q[sl, :3].copy(),
        W_quat_B=Q[sl, 3:7].copy(),
        B_nu_B=nu.copy(),
        B_a_B=Ab[sl].copy(),
        q=Q[sl, 7:].copy(),
        qd=Vr[sl, 6:].copy(),
        W_p_EE=W_p_EE,
        W_p_EE_des=P_des[sl].copy(),
        U=Ur.copy(),
        B_w_arm=w_arm,
        B_p_G=PG[sl].copy(),
        stop_reason=reason,
        meta=meta,
        wall_time_s=wall,
    )
