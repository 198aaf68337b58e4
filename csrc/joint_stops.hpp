// The arm joints' passive torques of the full plant: URDF stops, damping and Coulomb
// friction (pinuam.actuation.joint_stops.PassiveJoints, whose docstring derives them).
//
//   stops:    past lower, p = lower - q > 0:  tau = max(0, k p - d qd)
//             past upper, p = q - upper > 0:  tau = -max(0, k p + d qd)
//             k = m w^2, d = 2 m w, w = 1/(2h) (MuJoCo's soft-constraint solref with
//             dampratio 1, timeconst 2h); m the joint's free-base effective inertia
//   friction: tau = -damping qd - friction tanh(qd / v_s)  (regularised Coulomb)
//
// torques() also returns C = -dtau/dqd and K = -dtau/dq, with which the semi-implicit
// Euler step treats these torques implicitly (linearised backward Euler: an extra
// armature C h + K h^2 in ABA).
// Included by fastloop.cpp after its type aliases (VecX).
#pragma once

#include <cmath>

namespace pinuam {

struct PassiveJoints {
  VecX lower, upper, k_stop, d_stop, damping, friction;
  double v_s = 0.01;

  struct Torques {
    VecX tau_f, tau_s, c_f, c_s, k_s;
  };

  // The same operations, in the same order, as PassiveJoints.torques.
  void torques(const VecX& q, const VecX& qd, Torques& out) const {
    const Eigen::Index n = q.size();
    out.tau_f.resize(n);
    out.tau_s.resize(n);
    out.c_f.resize(n);
    out.c_s.resize(n);
    out.k_s.resize(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const double th = std::tanh(qd[i] / v_s);
      out.tau_f[i] = -damping[i] * qd[i] - friction[i] * th;
      out.c_f[i] = damping[i] + friction[i] * (1.0 - th * th) / v_s;
      const double p_lo = lower[i] - q[i];
      const double p_up = q[i] - upper[i];
      const double f_lo = k_stop[i] * p_lo - d_stop[i] * qd[i];
      const double f_up = k_stop[i] * p_up + d_stop[i] * qd[i];
      const bool on_lo = p_lo > 0 && f_lo > 0;
      const bool on_up = p_up > 0 && f_up > 0;
      out.tau_s[i] = (on_lo ? f_lo : 0.0) - (on_up ? f_up : 0.0);
      out.c_s[i] = (on_lo || on_up) ? d_stop[i] : 0.0;
      out.k_s[i] = (on_lo || on_up) ? k_stop[i] : 0.0;
    }
  }

  bool sized(Eigen::Index n) const {
    return lower.size() == n && upper.size() == n && k_stop.size() == n &&
           d_stop.size() == n && damping.size() == n && friction.size() == n && v_s > 0;
  }
};

}  // namespace pinuam
