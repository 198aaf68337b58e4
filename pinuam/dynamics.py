"""Floating-base dynamics of the UAM from Pinocchio (eq. 7, 12-14, 16-19).

Frames and coordinates:

* The base twist is Pinocchio's free-flyer velocity ``B_nu = [B_v_B, B_omega_B]``
  in the LOCAL base frame B. ``H_b``, ``H_bm``, ``c_b``, ``g_b`` below are the rows
  of eq. 7 in these coordinates; they are therefore independent of the base
  pose except for the gravity term, which is why the inertial ``x_b`` of the
  paper is reached only at the end (:func:`inertial_base_acceleration`).
* Pinocchio's ``nonLinearEffects`` = Coriolis/centrifugal + gravity. Eq. 19 adds
  gravity to ``F_b`` separately; here gravity lives in ``g_b`` and is counted
  once: ``F_b - c_b`` of eq. 16 equals ``B_f_ctrl - (c_b + g_b)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .model import UAM
from .params import PaperParams

__all__ = [
    "BasePartition",
    "arm_cog",
    "arm_gravity_torque",
    "arm_wrench_on_base",
    "arm_wrench_series",
    "base_acceleration",
    "base_gravity_wrench",
    "inertial_base_acceleration",
    "partition",
    "thrust_wrench",
    "x_G_closed_form",
]


@dataclass(frozen=True)
class BasePartition:
    """The base rows of eq. 7 at one state, in LOCAL base coordinates (frame B).

    Attributes:
        H_b: Base inertia matrix (6x6) [kg, kg·m, kg·m²] — the composite inertia of
            the whole UAM about the base origin, expressed in B.
        H_bm: Base-manipulator coupling inertia (6xn).
        H_m: Manipulator inertia (nxn).
        c_b: Coriolis/centrifugal base force (6), gravity excluded [N, N·m], in B.
        g_b: Generalized gravity on the base rows (6) [N, N·m], in B: gravity
            exerts the wrench ``-g_b`` on the system at the base origin.
    """

    H_b: np.ndarray
    H_bm: np.ndarray
    H_m: np.ndarray
    c_b: np.ndarray
    g_b: np.ndarray


def partition(uam: UAM, q: np.ndarray, v: np.ndarray) -> BasePartition:
    """Eq. 7 partitioned at the state ``(q, v)`` (Pinocchio conventions, v LOCAL).

    One CRBA, one ``nonLinearEffects`` and one generalized-gravity call.
    """
    model, data = uam.model, uam.data
    M = pin.crba(model, data, q).copy()
    M = np.triu(M) + np.triu(M, 1).T  # guard: older Pinocchio fills the upper triangle only
    nle = pin.nonLinearEffects(model, data, q, v).copy()
    g = pin.computeGeneralizedGravity(model, data, q).copy()
    return BasePartition(H_b=M[:6, :6], H_bm=M[:6, 6:], H_m=M[6:, 6:], c_b=(nle - g)[:6], g_b=g[:6])


def thrust_wrench(U1: float, B_tau: np.ndarray) -> np.ndarray:
    """Rotor control wrench on the base in B: thrust ``U1`` [N] along +z_B, torque ``B_tau``.

    This is the control part of eq. 19 (rows 1-3: ``U1`` along the body z axis;
    rows 4-6: ``U2`` about body y for the planar UAV), in body coordinates.
    """
    f = np.zeros(6)
    f[2] = U1
    f[3:] = B_tau
    return f


def base_acceleration(
    uam: UAM, q: np.ndarray, v: np.ndarray, qdd: np.ndarray, B_f_ctrl: np.ndarray
) -> np.ndarray:
    r"""Base acceleration of eq. 16 for a given joint acceleration, in LOCAL coordinates.

    .. math::

        \dot\nu_b = H_b^{-1}\,(F_b - c_b - H_{bm}\,\ddot q)

    with gravity inside Pinocchio's RNEA (counted once). One CRBA and one RNEA:
    ``rnea(q, v, [0, qdd])`` returns ``c_b + g_b + H_bm qdd`` on the base rows.

    Args:
        uam: The aerial manipulator.
        q: Configuration (Pinocchio conventions).
        v: Velocity (Pinocchio conventions; its base part in frame B).
        qdd: Joint accelerations (n) [rad/s²].
        B_f_ctrl: Control wrench on the base at its origin, in B [N, N·m] (6).

    Returns:
        ``B_a = d/dt [B_v_B, B_omega_B]`` (6): Pinocchio's spatial acceleration of
        the base in B. :func:`inertial_base_acceleration` converts it.
    """
    model, data = uam.model, uam.data
    a = np.zeros(model.nv)
    a[6:] = qdd
    H = pin.crba(model, data, q)
    rhs = np.asarray(B_f_ctrl, float) - pin.rnea(model, data, q, v, a)[:6]
    return np.linalg.solve(H[:6, :6], rhs)


def inertial_base_acceleration(q: np.ndarray, v: np.ndarray, B_a: np.ndarray) -> np.ndarray:
    r"""Convert the LOCAL base acceleration to the paper's inertial ``x_b`` double-dot.

    .. math::

        {}^W\ddot p_B = R\,({}^B\dot v + {}^B\omega \times {}^B v), \qquad
        {}^W\dot\omega = R\,{}^B\dot\omega

    Returns:
        ``[W_a_B (3) [m/s²], W_omegadot_B (3) [rad/s²]]``.
    """
    R = pin.Quaternion(np.asarray(q[3:7], float)).toRotationMatrix()
    B_v, B_w = v[:3], v[3:6]
    return np.concatenate([R @ (B_a[:3] + np.cross(B_w, B_v)), R @ B_a[3:6]])


def base_gravity_wrench(uam: UAM, q: np.ndarray) -> np.ndarray:
    """Gravity wrench on the base body alone (UAV and its fixed parts), at the base origin, in B."""
    R = pin.Quaternion(np.asarray(q[3:7], float)).toRotationMatrix()
    B_f = uam.m_base * (R.T @ uam.model.gravity.linear)
    return np.concatenate([B_f, np.cross(uam.B_p_CoGbase, B_f)])


def arm_wrench_on_base(
    uam: UAM, q: np.ndarray, v: np.ndarray, B_a: np.ndarray, B_f_ctrl: np.ndarray
) -> np.ndarray:
    r"""Wrench the arm exerts on the UAV, at the UAV CoG, in frame B.

    From Newton-Euler of the base body alone (``Y_B`` its spatial inertia):

    .. math::

        f_{arm\to B} = Y_B\,a_B + \nu_B \times^* Y_B\,\nu_B - f_{ctrl} - f_{g,B}

    then the moment is moved from the base origin to the UAV CoG. Its y moment
    is the paper's "torque exerted by the manipulator on the UAV".

    Returns:
        ``[B_f (3) [N], B_tau (3) [N·m]]`` about the UAV CoG.
    """
    Y = uam.model.inertias[UAM.BASE_JOINT_ID]
    nu = pin.Motion(np.asarray(v[:6], float))
    f = Y * pin.Motion(np.asarray(B_a, float)) + nu.cross(Y * nu)
    w = f.vector - np.asarray(B_f_ctrl, float) - base_gravity_wrench(uam, q)
    tau = w[3:] - np.cross(uam.B_p_CoGbase, w[:3])
    return np.concatenate([w[:3], tau])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross(a, b)`` of 3-vectors along the last axis (rows (N, 3) or one (3,)).

    The same products and differences in the same order as numpy's (the same bits),
    without its axis moves and temporaries.
    """
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def arm_wrench_series(
    uam: UAM,
    W_R_B: np.ndarray,
    B_nu_B: np.ndarray,
    B_a_B: np.ndarray,
    B_f_ctrl: np.ndarray,
) -> np.ndarray:
    r""":func:`arm_wrench_on_base` over many rows at once (N, 6), vectorised.

    Row ``i`` combines the base rotation ``W_R_B[i]`` and twist ``B_nu_B[i]`` with the
    base acceleration ``B_a_B[i]`` and control wrench ``B_f_ctrl[i]`` *of one and the
    same state*: pass, for the loop's step ``k``, the state ``k-1`` at which eq. 16 was
    evaluated together with that step's acceleration and control.

    Args:
        uam: The model.
        W_R_B: Base orientations (N, 3, 3).
        B_nu_B: Base twists in B (N, 6), LOCAL [m/s, rad/s].
        B_a_B: Base spatial accelerations in B (N, 6) [m/s², rad/s²].
        B_f_ctrl: Control wrenches on the base at its origin, in B (N, 6) [N, N·m].

    Returns:
        ``[B_f (3) [N], B_tau (3) [N·m]]`` per row, the moment about the UAV CoG.
    """
    Y = uam.model.inertias[UAM.BASE_JOINT_ID]
    m, c, Ic = Y.mass, np.asarray(Y.lever), np.asarray(Y.inertia)

    def times_inertia(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # Y * motion
        f = m * (x[:, :3] - _cross(c, x[:, 3:]))
        n = x[:, 3:] @ Ic.T + _cross(c, f)
        return f, n

    fa, na = times_inertia(B_a_B)
    fv, nv_ = times_inertia(B_nu_B)
    w, v = B_nu_B[:, 3:], B_nu_B[:, :3]
    f = fa + _cross(w, fv)  # Y a + nu x* (Y nu)
    n = na + _cross(w, nv_) + _cross(v, fv)
    fg = m * np.einsum("nji,j->ni", W_R_B, uam.model.gravity.linear)  # m R^T g per row
    f_arm = f - B_f_ctrl[:, :3] - fg
    n_arm = n - _cross(c, fg) - B_f_ctrl[:, 3:]
    n_arm -= _cross(c, f_arm)  # moment about the UAV CoG
    out = np.empty((len(f_arm), 6))  # np.column_stack([f_arm, n_arm])
    out[:, :3] = f_arm
    out[:, 3:] = n_arm
    return out


def arm_cog(uam: UAM, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The arm's CoG relative to the UAV CoG in the body frame, and its Jacobian (eq. 14).

    Uses Pinocchio's subtree CoM Jacobian of the arm root joint (after which
    ``data.com[j]`` is in WORLD coordinates, unlike after ``centerOfMass``).

    Returns:
        ``B_p_G`` (3) [m]: arm CoG minus UAV CoG, in B; ``B_p_G[0]`` is x_G,man.
        ``B_J_G`` (3xn) [m/rad]: ``d B_p_G / d q_arm`` (base held fixed).
    """
    model, data = uam.model, uam.data
    W_J = pin.jacobianSubtreeCenterOfMass(model, data, q, uam.arm_root_joint)
    R = data.oMi[UAM.BASE_JOINT_ID].rotation
    W_p_cogbase = data.oMi[UAM.BASE_JOINT_ID].act(uam.B_p_CoGbase)
    B_p_G = R.T @ (data.com[uam.arm_root_joint] - W_p_cogbase)
    B_J_G = R.T @ W_J[:, 6:]
    return B_p_G, B_J_G


def arm_gravity_torque(uam: UAM, q: np.ndarray) -> np.ndarray:
    """Gravity torque of the arm about the UAV CoG (eq. 12 and the last rows of eq. 19), in W.

    ``r_G,man x (-m_man g e_z)`` with ``r_G,man`` in *inertial* coordinates (that
    carries the pendulum term when the UAV is tilted).
    """
    B_p_G, _ = arm_cog(uam, q)
    R = uam.data.oMi[UAM.BASE_JOINT_ID].rotation
    return np.cross(R @ B_p_G, uam.m_man * uam.model.gravity.linear)


def x_G_closed_form(q_arm: np.ndarray | Sequence[float], params: PaperParams) -> float:
    r"""x_G,man of eq. 14 for the generated planar arm, in closed form [m].

    With identical links, ``theta_i = sum_{k<=i} q_k`` and the paper's formula

    .. math::

        x_{G,man} = \frac{\sum_i m_i\,(\sum_{j<i} l_j \sin\theta_j + a_i \sin\theta_i)}
        {\sum_i m_i}

    Our joints turn about +y and the arm hangs along -z at ``q = 0``, so a link
    direction in B is ``(-sin theta, 0, -cos theta)``: x_G,man is minus the
    paper's sum (the paper's angles are ours with the opposite sign), plus the
    mount offset ``x0``.
    """
    q_arm = np.asarray(q_arm, dtype=float)
    theta = np.cumsum(q_arm)
    s = np.sin(theta)
    # x of each link CoG: previous full links plus a_i along link i
    prev = np.concatenate([[0.0], np.cumsum(params.l_link * s)[:-1]])
    x_cog = params.x0 - (prev + params.a_link_cog * s)
    return float(np.mean(x_cog))  # identical masses: the weighted mean is the mean
