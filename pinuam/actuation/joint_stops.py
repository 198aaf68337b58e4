r"""The arm joints' passive torques in the full plant: URDF stops, damping and friction.

The compiled twin is ``csrc/joint_stops.hpp`` (the same formulas; the tests compare the two
within tolerances).

**Stops** (the URDF ``<limit lower upper>``): a unilateral penalty spring-damper acting
in the joint, the compliant-contact model of MuJoCo's soft constraints with its default
``solref`` damping ratio 1 (MuJoCo documentation, *Computation → Soft constraints*,
``solref = (timeconst, dampratio)``, which recommends a time constant of at least twice
the step). Past the lower limit, with penetration ``p = lower - q > 0``,

    tau_stop = max(0, k p - d qd),    k = m omega_s^2,  d = 2 m omega_s,  omega_s = 1 / (2 h)

(the upper stop mirrors it, ``tau_stop = -max(0, k p + d qd)``, ``p = q - upper``): it
only pushes the joint back, never pulls it in (a step whose implicit torque would pull
is taken again without that stop). ``h`` is the physics step; ``m = 1 / (H^-1)_ii``
at the start configuration is the smallest inertia the joint can present (the base
and every other joint free): any real inertia ``m_a >= m`` makes the stop slower
(``sqrt(k / m_a) <= omega_s``) and more damped (ratio ``sqrt(m_a / m) >= 1``), so
``omega_s h = 1/2`` bounds its stiffness at the step. For a joint that reaches its stop
at speed ``qd_in`` while a torque of at most ``tau_max`` (the servo's effort limit)
pushes it on, the linear response bounds the penetration: the impulse response of
``m_a x'' + d x' + k x = 0`` integrates to ``m_a x' + d x + k int x = m_a qd_in``, so
``x <= m_a qd_in / d`` while it rises, and the step response of a damping ratio ``>= 1``
does not overshoot ``tau_max / k``. With ``m_a <= H_ii`` (the base and the other
joints held, the largest inertia the joint can present):

    p_max <= H_ii |qd_in| / d + tau_max / k.                                     (1)

**Damping and friction** (the URDF ``<dynamics damping friction>``, Pinocchio's
``model.damping`` and ``model.friction``): viscous plus Coulomb friction smoothed by a
hyperbolic tangent (a regularised Coulomb law, e.g. Andersson, Söderberg & Björklund,
"Friction models for sliding dry, boundary and fluid lubricated contacts", Tribology
International 40, 2007, eq. 4):

    tau_fric = -d qd - f tanh(qd / v_s),    v_s = 0.01 rad/s (or m/s).

``v_s`` is well below the joint speeds a motion commands: at ``qd = 3 v_s = 0.03 rad/s``
the Coulomb torque is 99.5 % of ``f``.

**Stiffness at the physics step.** The hextilt's wrist (``m = 1.08e-5 kg·m²``, damping
0.1 N·m·s/rad) has a damping time constant ``m/d = 0.1 ms``, shorter than its 0.5 ms
step: treated explicitly it is unstable (``d h / m = 4.6 > 2``). The semi-implicit Euler
step therefore treats these torques implicitly, linearised (backward Euler on the
passive torques, as MuJoCo's Euler integrator does with joint damping: *Computation →
Numerical integration*):

    tau(q + h v', v') ~ tau(q, v) - K h v - (C h + K h^2) a,    v' = v + h a,

with ``C = -dtau/dqd``, ``K = -dtau/dq`` (:meth:`PassiveJoints.torques`). The last term
moves to the left of ``M a = ...`` as an extra armature ``C h + K h^2`` on the joint,
which ABA adds on the diagonal. The torque that acted, ``tau(q, v) - K h v - (C h + K
h^2) a``, is what the result records, so that ABA on the plain model with the recorded
``joint_torque`` gives the recorded ``a`` again.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["COULOMB_SMOOTHING_SPEED", "PassiveJoints", "stop_bound"]

#: The smoothing speed ``v_s`` of the Coulomb friction's ``tanh`` [rad/s or m/s].
COULOMB_SMOOTHING_SPEED = 0.01


@dataclass
class PassiveJoints:
    """Stops, damping and friction of the arm's ``n`` joints (module docstring).

    Attributes:
        lower, upper: Stop positions [rad or m] (``±inf``: no stop).
        k_stop, d_stop: Stop stiffness [N·m/rad] and damping [N·m·s/rad] (0: no stops).
        damping: Viscous damping ``d`` [N·m·s/rad] (0: none).
        friction: Coulomb friction ``f`` [N·m] (0: none).
        v_s: Coulomb smoothing speed [rad/s].
        omega_s: The stops' natural frequency ``1 / (2 h)`` [rad/s] (0: no stops).
        m_max: The largest inertia each joint can present, ``H_ii`` [kg·m²], for (1).
    """

    lower: np.ndarray
    upper: np.ndarray
    k_stop: np.ndarray
    d_stop: np.ndarray
    damping: np.ndarray
    friction: np.ndarray
    v_s: float = COULOMB_SMOOTHING_SPEED
    omega_s: float = 0.0
    m_max: np.ndarray | None = None

    @classmethod
    def build(
        cls, lower: np.ndarray, upper: np.ndarray, m_eff: np.ndarray, m_max: np.ndarray,
        h: float, damping: np.ndarray, friction: np.ndarray, *, stops: bool,
        joint_friction: bool,
    ) -> PassiveJoints:  # fmt: skip
        """Stops from the smallest inertias ``m_eff`` at the physics step ``h``."""
        n = len(m_eff)
        w = 1.0 / (2.0 * h)
        zero = np.zeros(n)
        m = np.asarray(m_eff, dtype=float)
        return cls(
            np.asarray(lower, dtype=float).copy(), np.asarray(upper, dtype=float).copy(),
            m * w * w if stops else zero.copy(), 2.0 * m * w if stops else zero.copy(),
            np.asarray(damping, dtype=float).copy() if joint_friction else zero.copy(),
            np.asarray(friction, dtype=float).copy() if joint_friction else zero.copy(),
            COULOMB_SMOOTHING_SPEED, w if stops else 0.0, np.asarray(m_max, dtype=float).copy(),
        )  # fmt: skip

    def torques(
        self, q: np.ndarray, qd: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(tau_fric, tau_stop, C_fric, C_stop, K_stop)`` at the joint state ``(q, qd)``.

        ``C = -dtau/dqd`` and ``K = -dtau/dq`` (for the implicit step; 0 where a stop is
        not pressing).
        """
        x = qd / self.v_s
        th = np.tanh(x)
        tau_f = -self.damping * qd - self.friction * th
        c_f = self.damping + self.friction * (1.0 - th * th) / self.v_s
        p_lo = self.lower - q
        p_up = q - self.upper
        # only past a stop (an unlimited joint's 1.8e308 would overflow the product)
        f_lo = self.k_stop * np.where(p_lo > 0, p_lo, 0.0) - self.d_stop * qd  # pushes up
        f_up = self.k_stop * np.where(p_up > 0, p_up, 0.0) + self.d_stop * qd  # pushes down
        on_lo = (p_lo > 0) & (f_lo > 0)
        on_up = (p_up > 0) & (f_up > 0)
        tau_s = np.where(on_lo, f_lo, 0.0) - np.where(on_up, f_up, 0.0)
        on = on_lo | on_up
        c_s = np.where(on, self.d_stop, 0.0)
        k_s = np.where(on, self.k_stop, 0.0)
        return tau_f, tau_s, c_f, c_s, k_s

    def to_dict(self) -> dict[str, object]:
        """The model for ``plant_spec`` (what another engine needs)."""
        return {
            "stops": {
                "model": "unilateral penalty spring-damper, k = m w^2, d = 2 m w, w = 1/(2h), "
                "m = 1/(H^-1)_ii at q0; tau = max(0, k p - d qd) past lower, "
                "-max(0, k p + d qd) past upper",
                "lower": [float(x) for x in self.lower],
                "upper": [float(x) for x in self.upper],
                "k_Nm_per_rad": [float(x) for x in self.k_stop],
                "d_Nms_per_rad": [float(x) for x in self.d_stop],
                "omega_s_radps": float(self.omega_s),
                "m_max_kgm2": [] if self.m_max is None else [float(x) for x in self.m_max],
            },
            "friction": {
                "model": "tau = -d qd - f tanh(qd / v_s)",
                "enabled": bool(np.any(self.damping) or np.any(self.friction)),
                "damping_Nms_per_rad": [float(x) for x in self.damping],
                "friction_Nm": [float(x) for x in self.friction],
                "v_s": float(self.v_s),
            },
        }


def stop_bound(qd_in: float, tau_max: float, k: float, d: float, m_max: float) -> float:
    """The penetration bound (1) of the module docstring [rad or m]."""
    return m_max * abs(qd_in) / d + tau_max / k
