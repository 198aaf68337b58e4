"""Test oracle: the planar whole-body problem on a custom Crocoddyl action model.

This is the model pinuam used before issue 21 moved the whole-body problem onto
Crocoddyl's own multibody models (:mod:`pinuam.ocp.whole_body`): the planar state
``y = [x, z, phi, q (n), B_vx, B_vz, B_wy, qd (n)]``, group thrusts of :func:`rotor_pairs`
(the front and back pair of the quad X share a thrust) and joint torques, Pinocchio's ABA
with semi-implicit Euler, forward finite-difference dynamics derivatives. The tests solve
the same problem with both and compare the optimal costs. The control weight is a vector
here (``w_u``) so that a group thrust can carry the weight of the two rotors it drives.
"""

from __future__ import annotations

import math
from typing import Any

import crocoddyl
import numpy as np
import pinocchio as pin

from pinuam.actuation.rotors import RotorSet
from pinuam.control.uav import HoverController
from pinuam.errors import ModelError
from pinuam.model import UAM
from pinuam.ocp.planar import PlanarPaperStep
from pinuam.ocp.whole_body import WholeBodyWeights
from pinuam.sim.setup import build_uav


def rotor_pairs(rotors: RotorSet) -> np.ndarray:
    """The (r, g) map from the planar thrust groups to the rotors' thrusts.

    Rotors with the same vertical force and pitch torque columns share one thrust: the
    only thrusts of a symmetric layout (quad X) that keep the side force, the roll and the
    yaw torques zero, i.e. keep the UAM in its plane.

    Raises:
        ModelError: the grouped rotors do not cancel the out-of-plane wrench.
    """
    A = rotors.allocation_matrix()
    keys = [(round(float(A[2, i]), 9), round(float(A[4, i]), 9)) for i in range(len(rotors))]
    groups = sorted(set(keys))
    P = np.zeros((len(rotors), len(groups)))
    for i, key in enumerate(keys):
        P[i, groups.index(key)] = 1.0
    if not np.allclose((A @ P)[[0, 1, 3, 5]], 0.0, atol=1e-9):
        raise ModelError("the rotor layout cannot keep a planar UAM in its plane")
    return P


class WholeBodyActionModel(crocoddyl.ActionModelAbstract):
    """One knot of the whole-body optimum: ABA under thrusts and torques, and its cost.

    Args:
        plant: The planar maps (:class:`WholeBodyPlant`).
        p_des: Desired EE ``(x, z)`` in W at this knot [m].
        y_ref: The start state (the base and arm references).
        weights: Cost weights; ``knot_dt``: the knot time [s] (0 for the terminal knot).
    """

    def __init__(
        self,
        plant: WholeBodyPlant,
        p_des: np.ndarray,
        y_ref: np.ndarray,
        weights: WholeBodyWeights,
        knot_dt: float,
        fd_eps: float = 1e-7,
        w_u: np.ndarray | None = None,
    ) -> None:
        crocoddyl.ActionModelAbstract.__init__(self, crocoddyl.StateVector(plant.nx), plant.nu, 1)
        self.plant, self.p_des, self.y_ref, self.w = plant, np.asarray(p_des, float), y_ref, weights
        self.h, self.eps = float(knot_dt), fd_eps
        self.terminal = knot_dt == 0.0
        self._scale = 1.0 if self.terminal else self.h
        n = plant.n
        self._diag = np.zeros(plant.nx)
        self._diag[0] = self._diag[1] = weights.base_translation
        self._diag[2] = weights.base_rotation
        self._diag[3 : 3 + n] = weights.q_arm
        self._diag[3 + n :] = weights.terminal_v if self.terminal else weights.v
        self.u_lb, self.u_ub = plant.u_lb, plant.u_ub
        self.w_u = np.full(plant.nu, weights.control) if w_u is None else np.asarray(w_u)

    def _cost(self, x: np.ndarray, u: np.ndarray | None) -> float:
        p = self.plant.paper.ee(x)[0]
        dx = x - self.y_ref
        c = self.w.ee * np.sum((p - self.p_des) ** 2) + float(self._diag @ (dx * dx))
        if u is not None:
            c += np.sum(self.w_u * (u - self.plant.u_hover) ** 2)
        return 0.5 * self._scale * float(c)

    def calc(self, data: Any, x: np.ndarray, u: np.ndarray | None = None) -> None:
        """Next state and cost of the knot."""
        if u is None or self.terminal:
            data.xnext[:] = x
            data.cost = self._cost(x, None)
            return
        data.xnext[:] = self.plant.step(x, u, self.h)
        data.cost = self._cost(x, u)

    def calcDiff(self, data: Any, x: np.ndarray, u: np.ndarray | None = None) -> None:
        """Finite-difference dynamics derivatives, analytic Gauss-Newton cost derivatives."""
        p, D = self.plant.paper.ee(x)
        npos, s, nx = D.shape[1], self._scale, self.plant.nx
        Lx = self._diag * (x - self.y_ref)
        Lxx = np.diag(self._diag)
        Lx[:npos] += self.w.ee * D.T @ (p - self.p_des)
        Lxx[:npos, :npos] += self.w.ee * D.T @ D
        data.Lx[:] = s * Lx
        data.Lxx[:, :] = s * Lxx
        if u is None or self.terminal:
            return
        data.Lu[:] = s * self.w_u * (u - self.plant.u_hover)
        data.Luu[:, :] = s * np.diag(self.w_u)
        f0, step, h = self.plant.step(x, u, self.h), self.plant.step, self.h
        for i in range(nx):
            e = self.eps * max(1.0, abs(x[i]))
            xp = x.copy()
            xp[i] += e
            data.Fx[:, i] = (step(xp, u, h) - f0) / e
        for i in range(self.plant.nu):
            e = self.eps * max(1.0, abs(u[i]))
            up = u.copy()
            up[i] += e
            data.Fu[:, i] = (step(x, up, h) - f0) / e


class WholeBodyPlant:
    """The planar whole-body dynamics: ABA with the rotor wrench, semi-implicit Euler.

    State ``y = [x, z, phi, q (n), B_vx, B_vz, B_wy, qd (n)]`` (the layout of
    :class:`~pinuam.ocp.planar.PlanarPaperStep` without the PID integrals); control
    ``u = [T_g (g), tau_arm (n)]``, the group thrusts of :func:`rotor_pairs`.

    Args:
        uam: A generated planar UAM.
        rotors: Its rotor set.
    """

    def __init__(self, uam: UAM, rotors: RotorSet) -> None:
        if not uam.is_planar:
            raise ModelError(f"{uam.name}: the whole-body optimum needs a planar UAM")
        q0 = uam.configuration(np.zeros(uam.n_dof))
        uav = build_uav(uam, q0, planar=True, trim=None, gains=None, uav=None)
        assert isinstance(uav, HoverController)
        self.paper = PlanarPaperStep(uam, uav)  # its state maps and EE kinematics
        self.uam, self.model, self.data = uam, uam.model, uam.model.createData()
        self.n = n = uam.n_dof
        self.P = rotor_pairs(rotors)
        self.A = rotors.allocation_matrix()
        self.AP = self.A @ self.P
        g = self.P.shape[1]
        self.nx, self.nu = 2 * (3 + n), g + n
        lim = np.asarray(uam.model.effortLimit)[6:]
        grp = self.P.T.astype(bool)
        tmin = np.array([rotors.thrust_min[m].max() for m in grp])
        tmax = np.array([rotors.thrust_max[m].min() for m in grp])
        self.u_lb, self.u_ub = np.concatenate([tmin, -lim]), np.concatenate([tmax, lim])
        self._tau = np.zeros(uam.model.nv)
        self.u_hover = np.zeros(self.nu)

    def hover(self, y: np.ndarray) -> np.ndarray:
        """The control that holds ``y`` at rest (least-squares group thrusts, gravity torques)."""
        q, _ = self.paper.full_state(y)
        gg = pin.computeGeneralizedGravity(self.model, self.data, q)
        T = np.linalg.lstsq(self.AP, gg[:6], rcond=None)[0]
        return np.concatenate([T, gg[6:]])

    def full_input(self, u: np.ndarray) -> np.ndarray:
        """The generalized force ``[A T (6), tau_arm]`` of ``u``."""
        g = self.P.shape[1]
        self._tau[:6] = self.AP @ u[:g]
        self._tau[6:] = u[g:]
        return self._tau

    def step(self, y: np.ndarray, u: np.ndarray, h: float) -> np.ndarray:
        """The state after ``h`` [s]: ``v += ABA(q, v, tau) h``, ``q = q (+) v h``."""
        n = self.n
        q, v = self.paper.full_state(y)
        a = pin.aba(self.model, self.data, q, v, self.full_input(u))
        v = v + a * h
        q = pin.integrate(self.model, q, v * h)
        out = np.empty(self.nx)
        out[:2] = q[0], q[2]
        R = pin.Quaternion(q[3:7]).toRotationMatrix()
        d_phi = math.atan2(R[0, 2], R[2, 2]) - y[2]
        out[2] = y[2] + (d_phi + math.pi) % (2 * math.pi) - math.pi
        out[3 : 3 + n] = q[7:]
        out[3 + n : 6 + n] = v[0], v[2], v[4]
        out[6 + n :] = v[6:]
        return out


def oracle_problem(
    plant: WholeBodyPlant,
    P_des: np.ndarray,
    y0: np.ndarray,
    weights: WholeBodyWeights,
    knot_dt: float,
    w_u: np.ndarray | None = None,
) -> crocoddyl.ShootingProblem:
    """The bounded shooting problem over the knots of ``P_des`` (K+1, 2) from ``y0``."""
    plant.u_hover = plant.hover(y0)
    running = [WholeBodyActionModel(plant, p, y0, weights, knot_dt, w_u=w_u) for p in P_des[:-1]]
    terminal = WholeBodyActionModel(plant, P_des[-1], y0, weights, 0.0)
    return crocoddyl.ShootingProblem(np.asarray(y0, float), running, terminal)
