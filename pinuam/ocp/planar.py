r"""The paper plant of a planar UAM as a discrete map on a small state (no Crocoddyl).

The state of the redundancy plan is the planar UAM state plus the hover PID's two
integrators, ``n_x = 2 (3 + n) + 2``:

``y = [x, z, phi, q (n), B_vx, B_vz, B_wy, qd (n), int_z, int_phi]``

(base position in W, pitch about +y, joint angles; the LOCAL base twist in B as
Pinocchio's free flyer, joint rates; the PID integrals of eq. 4-5 in m·s and rad·s).
The control is the joint acceleration ``qdd`` (n), held over a step.

One step of ``dt`` is exactly one step of :class:`~pinuam.sim.plant.PaperPlant` under the
planar :class:`~pinuam.control.uav.HoverController` (the loop's order):

1. the PID at the state ``k-1`` advances its integrators and gives ``U1, tau_y``
   (eq. 4-5, the hover feed-forward and the trim torque included);
2. ``qd_k = qd_{k-1} + qdd dt``; the base acceleration is eq. 16 at
   ``(x_b,k-1, q_{k-1} + qd_k dt)``, ``(nu_b,k-1, qd_k)`` with ``qdd``
   (one CRBA and one RNEA);
3. semi-implicit Euler: the base twist first, then the pose by Pinocchio's SE(3)
   exponential and ``q_k = q_{k-1} + qd_k dt``.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..control.uav import HoverController
from ..errors import ModelError, ParameterError
from ..kinematics import BodyKinematics
from ..model import UAM

__all__ = ["check_solver_settings", "PlanarPaperStep", "planar_state", "state_from_result"]


def planar_state(
    q: np.ndarray, v: np.ndarray, int_z: float = 0.0, int_phi: float = 0.0
) -> np.ndarray:
    """The planar state ``y`` of a Pinocchio state ``(q, v)`` and the PID integrals."""
    R = pin.Quaternion(np.asarray(q[3:7])).toRotationMatrix()
    phi = math.atan2(R[0, 2], R[2, 2])
    return np.concatenate([[q[0], q[2], phi], q[7:], [v[0], v[2], v[4]], v[6:], [int_z, int_phi]])


def state_from_result(result, times: np.ndarray, z_ref: float = 0.0) -> np.ndarray:  # noqa: ANN001
    """Planar states (len(times), n_x) of a planar :class:`~pinuam.result.Result`.

    The PID integrals are the rectangle-rule sums the loop's PID accumulated, so a
    state taken from a paper-plant run continues that run exactly.
    """
    dt = result.dt
    rows = np.rint(np.asarray(times) / dt).astype(int)
    rows = np.clip(rows, 0, len(result.t) - 1)
    phi = result.phi
    ez = result.W_p_B[:, 2] - z_ref
    # the PID of step k adds the error of row k-1: row r holds the sums of rows 0..r-1
    int_z = np.concatenate([[0.0], np.cumsum(ez[:-1]) * dt])
    int_phi = np.concatenate([[0.0], np.cumsum(phi[:-1]) * dt])
    nu = result.B_nu_B
    return np.column_stack(
        [
            result.W_p_B[rows, 0],
            result.W_p_B[rows, 2],
            phi[rows],
            result.q[rows],
            nu[rows, 0],
            nu[rows, 2],
            nu[rows, 4],
            result.qd[rows],
            int_z[rows],
            int_phi[rows],
        ]
    )


class PlanarPaperStep:
    """One paper-plant step of a planar UAM under its hover PID (module docstring).

    Args:
        uam: A planar UAM (its arm moves in the body xz plane).
        uav: The run's planar :class:`~pinuam.control.uav.HoverController` (gains,
            feed-forward, trim and altitude reference are read, never advanced).

    Raises:
        ModelError: ``uam`` is not planar.
    """

    def __init__(self, uam: UAM, uav: HoverController) -> None:
        if not uam.is_planar:
            raise ModelError(f"{uam.name}: the redundancy plan needs a planar UAM")
        self.uam, self.model, self.data = uam, uam.model, uam.model.createData()
        self.n = n = uam.n_dof
        self.nx, self.nu = 2 * (3 + n) + 2, n
        self.gz, self.gphi = uav._z, uav._pitch
        self.hover, self.trim, self.z_ref = uav.hover_thrust, uav.tau_trim[1], uav.z_ref
        self._q = pin.neutral(self.model)
        self._v = np.zeros(self.model.nv)
        self._a = np.zeros(self.model.nv)
        self._f = np.zeros(6)
        self.body = BodyKinematics(uam, (0, 2))

    def full_state(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pinocchio ``(q, v)`` of the planar state ``y`` (copies)."""
        n = self.n
        q = pin.neutral(self.model)
        phi = y[2]
        q[0], q[2] = y[0], y[1]
        q[3:7] = [0.0, math.sin(phi / 2), 0.0, math.cos(phi / 2)]
        q[7:] = y[3 : 3 + n]
        v = np.zeros(self.model.nv)
        v[0], v[2], v[4] = y[3 + n : 6 + n]
        v[6:] = y[6 + n : 6 + 2 * n]
        return q, v

    def pid(self, y: np.ndarray, dt: float) -> tuple[float, float, float, float]:
        """``(U1, tau_y, int_z, int_phi)`` of the PID at ``y`` (integrals advanced by ``dt``)."""
        n = self.n
        phi, vx, vz, wy = y[2], y[3 + n], y[4 + n], y[5 + n]
        ez = y[1] - self.z_ref
        int_z = y[-2] + ez * dt
        int_phi = y[-1] + phi * dt
        W_zdot = -math.sin(phi) * vx + math.cos(phi) * vz
        kP, kD, kI = self.gz
        U1 = self.hover - kP * ez - kD * W_zdot - kI * int_z
        kP, kD, kI = self.gphi
        tau = self.trim - kP * phi - kD * wy - kI * int_phi
        return U1, tau, int_z, int_phi

    def step(self, y: np.ndarray, qdd: np.ndarray, dt: float) -> np.ndarray:
        """The state after one step of ``dt`` [s] with joint accelerations ``qdd`` (n)."""
        n, model, data, q, v, a, f = (
            self.n,
            self.model,
            self.data,
            self._q,
            self._v,
            self._a,
            self._f,
        )
        U1, tau, int_z, int_phi = self.pid(y, dt)
        phi = y[2]
        qd = y[6 + n : 6 + 2 * n] + qdd * dt
        q[0], q[2] = y[0], y[1]
        q[3:7] = [0.0, math.sin(phi / 2), 0.0, math.cos(phi / 2)]
        q[7:] = y[3 : 3 + n] + qd * dt
        v[:] = 0.0
        v[0], v[2], v[4] = y[3 + n : 6 + n]
        v[6:] = qd
        a[6:] = qdd
        f[2], f[4] = U1, tau
        pin.crba(model, data, q)
        a_b = data.Ycrb[1].inverse() @ (f - pin.rnea(model, data, q, v, a)[:6])
        v[:6] += a_b * dt
        q[7:] = y[3 : 3 + n]
        q_next = pin.integrate(model, q, v * dt)
        out = np.empty(self.nx)
        out[:2] = q_next[0], q_next[2]
        R = pin.Quaternion(q_next[3:7]).toRotationMatrix()
        d_phi = math.atan2(R[0, 2], R[2, 2]) - phi
        out[2] = phi + (d_phi + math.pi) % (2 * math.pi) - math.pi  # unwrapped pitch
        out[3 : 3 + n] = q_next[7:]
        out[3 + n : 6 + n] = v[0], v[2], v[4]
        out[6 + n : 6 + 2 * n] = qd
        out[-2:] = int_z, int_phi
        return out

    def ee(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """EE position in W ``(x, z)`` (2) and its Jacobian w.r.t. ``[x, z, phi, q]`` (2 x 3+n)."""
        n = self.n
        frame = self.body.frame(y[3 : 3 + n])
        r, J = frame.B_r_EE, frame.B_J_full[:3, 6:]
        c, s = math.cos(y[2]), math.sin(y[2])
        # W_p_EE = W_p_B + Ry(phi) B_r_EE, in the xz plane
        p = np.array([y[0] + c * r[0] + s * r[2], y[1] - s * r[0] + c * r[2]])
        D = np.zeros((2, 3 + n))
        D[0, 0] = D[1, 1] = 1.0
        D[:, 2] = [-s * r[0] + c * r[2], -c * r[0] - s * r[2]]
        D[0, 3:] = c * J[0] + s * J[2]
        D[1, 3:] = -s * J[0] + c * J[2]
        return p, D


def check_solver_settings(knot_dt: float, max_iter: int) -> None:
    """A positive, finite knot step [s] and at least one solver iteration.

    Raises:
        ParameterError: either is out of range.
    """
    if not (math.isfinite(knot_dt) and knot_dt > 0):
        raise ParameterError(f"knot_dt must be positive [s], got {knot_dt}")
    if int(max_iter) != max_iter or max_iter < 1:
        raise ParameterError(f"max_iter must be a whole number >= 1, got {max_iter}")
