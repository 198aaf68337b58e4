r"""The full plant's physics integrators on the free-flyer model (twin: ``csrc/integrators.hpp``).

Pinocchio's free-flyer velocity ``v[0:6] = (B_v, B_w)`` is LOCAL: the velocity of the
base origin and the angular velocity, both in B. ABA's LOCAL acceleration is the
*spatial* one, ``a[0:3] = d(B_v)/dt = W_R_B^T W_a - B_w x B_v`` (Featherstone, *Rigid Body
Dynamics Algorithms*, 2008, sec. 2.11: classical = spatial + ``w x v``). Integrating
``B_v += h a[0:3]`` treats the ``-w x v`` rotation of the velocity explicitly, which
multiplies the speed by ``sqrt(1 + (|w| h)^2)`` each step: a torque-free body spinning
at 10 rad/s gains 5.1 % of its speed in 1 s at ``h = 1 ms``.

Both integrators here carry the base's linear velocity in the WORLD frame instead, as
MuJoCo's free joint does (MuJoCo documentation, *Modeling → Floating objects*: the free
joint's linear velocity is in the world frame, its angular velocity in the body frame):

* ``"euler"`` (default), semi-implicit (symplectic) Euler:
  ``W_a = W_R_B (a[0:3] + B_w x B_v)``, ``W_v' = W_R_B B_v + h W_a``,
  ``B_w' = B_w + h a[3:6]``, ``qd' = qd + h a[6:]``; then the positions with the new
  velocities: ``W_p' = W_p + h W_v'``, ``W_R_B' = W_R_B exp(h B_w')``, ``q' = q (+) h qd'``;
  and ``B_v' = W_R_B'^T W_v'``. First order in ``h``.
* ``"rk4"``, classical Runge-Kutta 4 on the local coordinates ``y = (dp, theta, dq, W_v,
  B_w, qd)`` about the step's start ``(W_p, W_R_B, q)``: ``W_R_B(theta) = W_R_B
  exp(theta)`` with ``theta' = J_r(theta)^-1 B_w`` (the Runge-Kutta-Munthe-Kaas
  construction: Munthe-Kaas, "High order Runge-Kutta methods on manifolds", Applied
  Numerical Mathematics 29, 1999; ``J_r^-1`` of SO(3) in closed form: Solà, Deray &
  Atchuthan, "A micro Lie theory for state estimation in robotics", 2018, eq. 144),
  the controls held over the step. Fourth order for a smooth right-hand side.

``accel(q, v)`` returns ABA's acceleration at the configuration ``q`` and LOCAL velocity
``v`` with the step's controls held.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

__all__ = ["INTEGRATORS", "euler_step", "jr_inv", "rk4_step"]

#: The physics integrators :class:`~pinuam.sim.full_plant.FullPlant` offers.
INTEGRATORS = ("euler", "rk4")


def _rot(q: np.ndarray) -> np.ndarray:
    """``W_R_B`` of the free-flyer configuration ``q`` (quaternion x, y, z, w at 3:7)."""
    return pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()


def _config(model: pin.Model, q0: np.ndarray, dp: np.ndarray, theta: np.ndarray,
            dq: np.ndarray) -> np.ndarray:  # fmt: skip
    """``(W_p0 + dp, W_R_B0 exp(theta), q0 (+) dq)``: a zero linear twist keeps the origin."""
    q = pin.integrate(model, q0, np.concatenate([np.zeros(3), theta, dq]))
    q[:3] = q0[:3] + dp
    return q


def euler_step(
    model: pin.Model, q: np.ndarray, v: np.ndarray, a: np.ndarray, h: float
) -> tuple[np.ndarray, np.ndarray]:
    """One semi-implicit Euler step with the base's linear velocity in W (module docstring)."""
    R = _rot(q)
    B_v, B_w = v[:3], v[3:6]
    W_v = R @ B_v + h * (R @ (a[:3] + np.cross(B_w, B_v)))
    w_qd = v[3:] + h * a[3:]  # B_w', qd'
    q_next = pin.integrate(model, q, np.concatenate([np.zeros(3), h * w_qd]))
    q_next[:3] = q[:3] + h * W_v
    v_next = np.empty_like(v)
    v_next[:3] = _rot(q_next).T @ W_v
    v_next[3:] = w_qd
    return q_next, v_next


def jr_inv(theta: np.ndarray) -> np.ndarray:
    """The inverse right Jacobian of SO(3) (Solà et al. 2018, eq. 144).

    ``J_r^-1 = I + [theta]/2 + (1/t^2 - (1 + cos t) / (2 t sin t)) [theta]^2``, ``t =
    |theta|``; its series ``1/12 + t^2/720`` below ``t = 1e-4``.
    """
    t2 = float(theta @ theta)
    t = np.sqrt(t2)
    if t < 1e-4:
        c = 1.0 / 12.0 + t2 / 720.0
    else:
        c = 1.0 / t2 - (1.0 + np.cos(t)) / (2.0 * t * np.sin(t))
    S = pin.skew(theta)
    return np.eye(3) + 0.5 * S + c * (S @ S)


def rk4_step(
    model: pin.Model, q: np.ndarray, v: np.ndarray, h: float,
    accel: Callable[[np.ndarray, np.ndarray], np.ndarray], a1: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """One RK4 step with the controls held (module docstring); ``a1``: ``accel(q, v)`` if known."""
    n = model.nv - 6
    R0 = _rot(q)
    y0 = np.zeros(12 + 2 * n)  # dp, theta, dq, W_v, B_w, qd
    y0[6 + n : 9 + n] = R0 @ v[:3]
    y0[9 + n :] = v[3:]

    def f(y: np.ndarray, a: np.ndarray | None) -> np.ndarray:
        theta, W_v, B_w, qd = y[3:6], y[6 + n : 9 + n], y[9 + n : 12 + n], y[12 + n :]
        qy = _config(model, q, y[:3], theta, y[6 : 6 + n])
        R = _rot(qy)
        B_v = R.T @ W_v
        vy = np.concatenate([B_v, y[9 + n :]])
        if a is None:
            a = accel(qy, vy)
        dy = np.empty_like(y)
        dy[:3] = W_v
        dy[3:6] = jr_inv(theta) @ B_w
        dy[6 : 6 + n] = qd
        dy[6 + n : 9 + n] = R @ (a[:3] + np.cross(B_w, B_v))
        dy[9 + n :] = a[3:]
        return dy

    k1 = f(y0, a1)
    k2 = f(y0 + 0.5 * h * k1, None)
    k3 = f(y0 + 0.5 * h * k2, None)
    k4 = f(y0 + h * k3, None)
    y = y0 + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    q_next = _config(model, q, y[:3], y[3:6], y[6 : 6 + n])
    v_next = np.concatenate([_rot(q_next).T @ y[6 + n : 9 + n], y[9 + n :]])
    return q_next, v_next
