r"""Body-frame kinematics of the arm: the one place where it is evaluated.

Body-frame quantities (EE Jacobian and position, arm CoG and its Jacobian) depend on
the joint angles only, so they are evaluated with Pinocchio at a configuration whose
base sits at the identity: Pinocchio's world frame then *is* the UAV body frame B, and
``data.com[j]`` (WORLD after ``jacobianSubtreeCenterOfMass``) is in B. The base pose
enters only through the rotation :attr:`StepKinematics.W_R_B`.

:class:`BodyKinematics` owns its ``pin.Data`` and fills a :class:`StepKinematics`, the
typed record that the loop hands to controllers and objectives at every step (eq. 18:
the IK of step ``k`` uses the kinematics of the state ``k-1``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import pinocchio as pin

if TYPE_CHECKING:
    from .model import UAM

__all__ = ["BodyFrame", "BodyKinematics", "StepKinematics", "TaskRows", "task_rows"]

#: Rows of the 3-D EE position that a task uses: a slice where the axes are
#: contiguous or strided (fast basic indexing), else a list of axes.
TaskRows = slice | list[int]

_SLICES = {(0, 2): slice(0, 3, 2), (0, 1, 2): slice(0, 3), (0, 1): slice(0, 2)}


def task_rows(task_axes: tuple[int, ...]) -> TaskRows:
    """Index of the task axes into a 3-vector: a slice when possible, else a list."""
    return _SLICES.get(tuple(task_axes), [int(a) for a in task_axes])


def rows_as_axes(rows: TaskRows) -> list[int]:
    """Task rows (a slice or an index list) as a list of axes."""
    if isinstance(rows, slice):
        return list(range(3))[rows]
    return [int(r) for r in rows]


@dataclass(slots=True, eq=False)
class StepKinematics:
    """Kinematics of the state ``k-1`` handed to controllers and objectives (eq. 18).

    Built and updated by :class:`BodyKinematics`; the loop reuses one instance, so
    every array is read-only and valid for the current step only.

    Attributes:
        uam: The model (for controllers that need dynamics).
        dt: Time step [s].
        task_rows: Rows of the 3-D EE position that form the task (:func:`task_rows`).
        q: Full Pinocchio configuration ``k-1`` (``[W_p_B, quat xyzw, q_arm]``).
        v: Full Pinocchio velocity ``k-1``; its base part is the LOCAL twist in B.
        k: Step index (the IK of step ``k`` reads the state ``k-1``; 0 at reset).
        W_R_B: Base orientation, B to W (3x3).
        B_J_full: EE Jacobian in B (6 x nv): columns 0-5 map the LOCAL base twist,
            columns 6.. the joint rates, to the EE velocity (linear, angular) in B.
        B_J_task: Its task rows over the arm columns (m x n) [m/rad].
        B_r_EE: EE position relative to the base origin, in B (3) [m].
        B_p_G: Arm CoG relative to the UAV CoG, in B (3) [m]; ``B_p_G[0]`` = x_G,man
            (eq. 14).
        B_J_G: Its Jacobian w.r.t. the arm joints, in B (3 x n) [m/rad].
        B_f_ctrl: This step's rotor control wrench on the base, in B (6) [N, N·m]
            (step 4 runs before the IK; it depends on the state ``k-1`` only); ``None``
            outside the loop.
    """

    uam: UAM
    dt: float
    task_rows: TaskRows
    q: np.ndarray
    v: np.ndarray
    k: int = 0
    W_R_B: np.ndarray = field(default_factory=lambda: np.eye(3))
    B_J_full: np.ndarray = field(default_factory=lambda: np.zeros((6, 6)))
    B_J_task: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    B_r_EE: np.ndarray = field(default_factory=lambda: np.zeros(3))
    B_p_G: np.ndarray = field(default_factory=lambda: np.zeros(3))
    B_J_G: np.ndarray = field(default_factory=lambda: np.zeros((3, 0)))
    B_f_ctrl: np.ndarray | None = None

    # views made on demand: the default controllers don't read them (hot loop)
    @property
    def q_arm(self) -> np.ndarray:
        """Joint angles (n) [rad]."""
        return self.q[7:]

    @property
    def B_nu_B(self) -> np.ndarray:
        """Base twist in B (6): linear [m/s], angular [rad/s] (Pinocchio LOCAL)."""
        return self.v[:6]

    @property
    def B_J_EE(self) -> np.ndarray:
        """EE position Jacobian w.r.t. the arm joints, in B (3 x n) [m/rad]."""
        return self.B_J_full[:3, 6:]

    @property
    def W_J_EE(self) -> np.ndarray:
        """EE Jacobian LOCAL_WORLD_ALIGNED (6 x nv): base columns take the LOCAL twist."""
        R = self.W_R_B
        J = self.B_J_full
        return np.vstack([R @ J[:3], R @ J[3:]])

    @property
    def W_p_EE(self) -> np.ndarray:
        """EE position in W (3) [m]."""
        return self.q[:3] + self.W_R_B @ self.B_r_EE


class BodyFrame(NamedTuple):
    """Body-frame kinematics at one set of joint angles (all in B, copies).

    Attributes:
        B_r_EE: EE position relative to the base origin (3) [m].
        B_J_full: EE Jacobian (6 x nv), LOCAL base twist and joint rates to EE velocity.
        B_p_G: Arm CoG relative to the UAV CoG (3) [m].
        B_J_G: Its Jacobian w.r.t. the arm joints (3 x n) [m/rad].
    """

    B_r_EE: np.ndarray
    B_J_full: np.ndarray
    B_p_G: np.ndarray
    B_J_G: np.ndarray


class BodyKinematics:
    """Evaluates body-frame kinematics of ``uam`` on a ``pin.Data`` of its own.

    Args:
        uam: The model.
        task_axes: Axes of the EE position task (rows of ``B_J_task``).
    """

    def __init__(self, uam: UAM, task_axes: tuple[int, ...] = (0, 1, 2)) -> None:
        """Create the evaluator and its private Pinocchio data."""
        self.uam = uam
        self.model = uam.model
        self.data = uam.model.createData()  # never shared with another evaluator
        self.task_axes = tuple(int(a) for a in task_axes)
        self.rows = task_rows(self.task_axes)
        n = uam.n_dof
        if isinstance(self.rows, slice):
            self._task_index: tuple = (self.rows, slice(6, None))
        else:
            self._task_index = np.ix_(self.rows, range(6, 6 + n))
        self._q_body = pin.neutral(self.model)  # base at the identity: Pinocchio's world = B
        self._c_base = uam.B_p_CoGbase
        self._has_c = bool(np.any(self._c_base))
        self._fid = uam.ee_frame_id
        self._root = uam.arm_root_joint

    # ------------------------------------------------------------------ hot loop
    def updater(self) -> Callable[[StepKinematics, np.ndarray, int], None]:
        """:meth:`update` as a closure over its Pinocchio calls and indices (the hot loop)."""
        model, data, qb, fid, root = self.model, self.data, self._q_body, self._fid, self._root
        qb_arm, task_index, c_base, has_c = qb[7:], self._task_index, self._c_base, self._has_c
        joint_jacobians, frame_jacobian = pin.computeJointJacobians, pin.getFrameJacobian
        frame_placement, subtree = pin.updateFramePlacement, pin.jacobianSubtreeCenterOfMass
        se3_of, LWA, com = pin.XYZQUATToSE3, pin.LOCAL_WORLD_ALIGNED, data.com

        def update(kin: StepKinematics, q: np.ndarray, k: int) -> None:
            qb_arm[:] = q[7:]
            joint_jacobians(model, data, qb)  # one FK pass for both Jacobians below
            B_J_full = frame_jacobian(model, data, fid, LWA)
            kin.B_r_EE = frame_placement(model, data, fid).translation
            J_G = subtree(model, data, root)
            # data.com[root] is in WORLD (= B, base at the identity) after the call above
            kin.B_p_G = com[root] - c_base if has_c else com[root]
            kin.B_J_full = B_J_full
            kin.B_J_task = B_J_full[task_index]
            kin.B_J_G = J_G[:, 6:]
            kin.W_R_B = se3_of(q[:7]).rotation
            kin.q = q
            kin.k = k

        return update

    def update(self, kin: StepKinematics, q: np.ndarray, k: int) -> None:
        """Fill ``kin`` with the kinematics of configuration ``q`` (step ``k``), in place.

        One FK pass (``computeJointJacobians``) serves both Jacobians; the arrays put in
        ``kin`` may be views into this evaluator's data, valid until the next call.
        """
        self.updater()(kin, q, k)

    # ------------------------------------------------------------------ one-off evaluations
    def frame(self, q_arm: np.ndarray) -> BodyFrame:
        """EE position and Jacobian, arm CoG and its Jacobian at ``q_arm`` (copies, in B)."""
        qb = self._q_body
        qb[7:] = np.asarray(q_arm, dtype=float).reshape(-1)
        pin.computeJointJacobians(self.model, self.data, qb)
        J = pin.getFrameJacobian(self.model, self.data, self._fid, pin.LOCAL_WORLD_ALIGNED)
        p = pin.updateFramePlacement(self.model, self.data, self._fid).translation
        J_G = pin.jacobianSubtreeCenterOfMass(self.model, self.data, self._root)
        p_G = self.data.com[self._root] - self._c_base
        return BodyFrame(np.array(p), np.array(J), np.array(p_G), np.array(J_G[:, 6:]))

    def at(
        self,
        q_arm: np.ndarray,
        *,
        W_R_B: np.ndarray | None = None,
        W_p_B: tuple[float, float, float] | np.ndarray = (0.0, 0.0, 0.0),
        B_nu_B: np.ndarray | None = None,
        qd: np.ndarray | None = None,
        dt: float = 2e-3,
        k: int = 1,
    ) -> StepKinematics:
        """A fresh :class:`StepKinematics` at ``q_arm``, as the loop would hand it over.

        Args:
            q_arm: Joint angles (n) [rad].
            W_R_B: Base orientation (identity by default).
            W_p_B: Base position in W [m].
            B_nu_B: Base twist in B (6) [m/s, rad/s].
            qd: Joint rates (n) [rad/s].
            dt: Time step [s].
            k: Step index.
        """
        R = np.eye(3) if W_R_B is None else np.asarray(W_R_B, dtype=float)
        q = self.uam.configuration(q_arm, W_p_B, R)
        v = np.zeros(self.model.nv)
        if B_nu_B is not None:
            v[:6] = B_nu_B
        if qd is not None:
            v[6:] = qd
        kin = StepKinematics(uam=self.uam, dt=float(dt), task_rows=self.rows, q=q, v=v)
        self.update(kin, q, int(k))
        kin.W_R_B = R
        for name in ("B_J_full", "B_r_EE", "B_p_G", "B_J_G"):
            setattr(kin, name, np.array(getattr(kin, name)))
        kin.B_J_task = kin.B_J_full[self._task_index]
        return kin

    def cog(self, q_arm: np.ndarray) -> np.ndarray:
        """Arm CoG relative to the UAV CoG, in B (3) [m] (eq. 14), at ``q_arm``."""
        qb = self._q_body
        qb[7:] = q_arm
        pin.jacobianSubtreeCenterOfMass(self.model, self.data, qb, self._root)
        return self.data.com[self._root] - self._c_base

    def ee_jacobian(self, q_arm: np.ndarray) -> np.ndarray:
        """EE Jacobian in B (6 x nv) at ``q_arm`` (LOCAL base twist and joint rates)."""
        qb = self._q_body
        qb[7:] = q_arm
        return pin.computeFrameJacobian(
            self.model, self.data, qb, self._fid, pin.LOCAL_WORLD_ALIGNED
        )

    def coupling(self, q_arm: np.ndarray) -> np.ndarray:
        """``H_b^{-1} H_bm`` (6 x n) at ``q_arm``, LOCAL base coordinates (eq. 7, 16).

        In LOCAL coordinates ``H_b`` and ``H_bm`` depend on the joint angles only. The
        CRBA fills ``data.Ycrb[1]``, the composite inertia of the whole UAM at the base
        (= ``H_b``), whose analytic inverse replaces a 6x6 solve; it stays valid in
        :attr:`data` until the next CRBA.
        """
        qb = self._q_body
        qb[7:] = q_arm
        M = pin.crba(self.model, self.data, qb)
        return self.data.Ycrb[1].inverse() @ M[:6, 6:]
