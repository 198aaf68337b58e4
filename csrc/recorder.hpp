// The stop checks (pinuam.sim.step.StopChecks, pinuam.sim.loop._loop) and the recorder
// of a run's rows (pinuam.sim.recorder.Recorder): stateless functions on a Run, its rows
// bound once by bind_rows (no allocation in the step).
#pragma once

#include "common.hpp"
#include "run.hpp"

namespace recorder {

// Bind a run's rows (N+1 of them) and clear its state: row 0 is the initial state.
inline void bind_rows(Run& r, int nq, int nv, int n) {
  if (r.n_steps < 1) throw std::invalid_argument("n_steps must be >= 1");
  const py::ssize_t rows = r.n_steps + 1;
  r.pQ = rows_of(r.Q, rows, nq, "Q");
  r.pV = rows_of(r.V, rows, nv, "V");
  r.pA = rows_of(r.A, rows, 6, "A");
  r.pF = rows_of(r.F, rows, 6, "F");
  r.pEE = rows_of(r.EE, rows, 3, "EE");
  r.pPG = rows_of(r.PG, rows, 3, "PG");
  r.pVd = rows_of(r.W_v_des, rows, 3, "W_v_des");
  r.pPd = rows_of(r.W_p_des, rows, 3, "W_p_des");
  r.pTAU = (r.TAU && r.TAU.ndim() == 2) ? rows_of(r.TAU, rows, n, "joint_torque") : nullptr;
  r.q = Eigen::Map<const VecX>(r.pQ, nq);  // row 0: the initial state (at rest)
  r.v = Eigen::Map<const VecX>(r.pV, nv);
  r.qd_prev = VecX::Zero(n);
  r.q_dyn = r.q;
  r.a = VecX::Zero(nv);
  r.f_ctrl = Vec6::Zero();
  r.x0 = r.q[0];
  r.y0 = r.q[1];
  r.reason = RUNNING;
  r.last = 0;
  r.k = 0;
  r.gj_have_prev = false;
  r.gj_qd_prev = VecX::Zero(n);
}

// The run stops with `reason`, its last valid row `last`.
inline int stop(Run& r, int reason, int last) {
  r.reason = reason;
  r.last = last;
  return reason;
}

// The end of a run that reached its last step: the final state passes the same tilt
// check (R_22 = 1 - 2(x^2 + y^2)) and must be finite (pinuam.sim.loop._loop).
inline void finish(Run& r, int nq) {
  const int last = r.n_steps;
  const double* q = r.pQ + static_cast<size_t>(last) * nq;
  bool ok = true;
  for (int i = 0; i < nq; ++i) ok = ok && std::isfinite(q[i]);
  const double x = q[3], y = q[4];
  ok = ok && (1.0 - 2.0 * (x * x + y * y) > r.cos_tilt);
  r.reason = ok ? END : DIVERGED;
  r.last = last;
}

// Row k-1's kinematics: the EE position B_r_EE and the arm's CoM B_p_G, in B [m].
inline void record_kinematics(Run& r, int k, const Vec3& B_r_EE, const Vec3& B_p_G) {
  double* EE = r.pEE + static_cast<size_t>(k - 1) * 3;
  double* PG = r.pPG + static_cast<size_t>(k - 1) * 3;
  for (int i = 0; i < 3; ++i) {
    EE[i] = B_r_EE[i];
    PG[i] = B_p_G[i];
  }
}

// The checks on the state k-1 before step k (StopChecks.before_step and the loop's tilt
// check R_22 > cos(max tilt)): RUNNING, or the stop code (the run stopped at row k-1).
inline int before_step(Run& r, int k, const VecX& q, const Mat3& R, const Vec3& B_r_EE) {
  if (!(R(2, 2) > r.cos_tilt)) return stop(r, DIVERGED, k - 1);
  if (std::isfinite(r.max_ee_error)) {  // |W_p_EE - W_p_des|, W_p_EE = p + R B_r_EE
    const Vec3 W_p_EE = q.head<3>() + R * B_r_EE;
    const Eigen::Map<const Vec3> W_p_des(r.pPd + static_cast<size_t>(k - 1) * 3);
    if ((W_p_EE - W_p_des).norm() > r.max_ee_error) return stop(r, EE_ERROR, k - 1);
  }
  if (std::isfinite(r.max_uav_translation)) {  // StopChecks: a plain sqrt, as in Python
    const double dx = q[0] - r.x0, dy = q[1] - r.y0;
    if (std::sqrt(dx * dx + dy * dy) > r.max_uav_translation)
      return stop(r, UAV_TRANSLATION, k - 1);
  }
  return RUNNING;
}

// Row k of the state after step k: q, v, the base acceleration a_b and the control wrench.
inline void record_state(Run& r, int k, int nq, int nv, const Vec6& a_b) {
  Eigen::Map<VecX>(r.pQ + static_cast<size_t>(k) * nq, nq) = r.q;
  Eigen::Map<VecX>(r.pV + static_cast<size_t>(k) * nv, nv) = r.v;
  Eigen::Map<Vec6>(r.pA + static_cast<size_t>(k) * 6) = a_b;
  Eigen::Map<Vec6>(r.pF + static_cast<size_t>(k) * 6) = r.f_ctrl;
}

// The check after step k (StopChecks.after_step): max |qd_i| above the joint-speed limit.
inline int after_step(Run& r, int k, const VecX& qd) {
  if (std::isfinite(r.max_joint_speed) &&
      std::max(std::abs(qd.maxCoeff()), std::abs(qd.minCoeff())) > r.max_joint_speed)
    return stop(r, JOINT_SPEED, k);
  return RUNNING;
}

}  // namespace recorder
