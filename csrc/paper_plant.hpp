// The paper's plant (pinuam.sim.plant.PaperPlant), steps 3 and 5 of Section 3.2: the
// joints follow the IK's rates exactly, the base accelerates by eq. 16,
//   H_b a_b = F_ctrl - (H_bm qdd + c_b + g_b)   (one CRBA, H_b = Ycrb[1]; one RNEA),
// semi-implicit Euler and Pinocchio's integrate; the joint torques of eq. 20 on request.
#pragma once

#include "common.hpp"
#include "model.hpp"
#include "run.hpp"

struct PaperPlant {
  const Model& model_;
  Data& data_;  // the loop's Data
  int n_;
  VecX q_next_;

  PaperPlant(const Model& model, Data& data)
      : model_(model), data_(data), n_(model.nv - 6), q_next_(VecX::Zero(model.nq)) {}

  // Step k with the IK's joint rates qd_ (n) [rad/s]: prescribed joints, eq. 16 base
  // acceleration from one CRBA (H_b = Ycrb[1]) and one RNEA (gravity inside, counted
  // once), semi-implicit Euler and Pinocchio's integrate. Advances r.q and r.v; returns
  // the base acceleration a_b (LOCAL) [m/s^2; rad/s^2].
  Vec6 step(Run& r, int k, const VecX& qd_) {
    const double dt = r.dt;
    r.a.tail(n_) = (qd_ - r.qd_prev) / dt;  // qdd_k
    r.qd_prev = qd_;
    r.v.tail(n_) = qd_;
    r.q_dyn = r.q;
    r.q_dyn.tail(n_) += qd_ * dt;
    pin::crba(model_, data_, r.q_dyn, pin::Convention::LOCAL);
    const Mat6 Hinv = data_.Ycrb[1].inverse();
    const VecX& tau = pin::rnea(model_, data_, r.q_dyn, r.v, r.a);
    const Vec6 a_b = Hinv * (r.f_ctrl - tau.head<6>());
    if (r.pTAU != nullptr)  // joint torques (eq. 20): rnea(q, v, [0, qdd])_m + H_bm^T a_b
      Eigen::Map<VecX>(r.pTAU + static_cast<size_t>(k) * n_, n_).noalias() =
          tau.tail(n_) + data_.M.topRightCorner(6, n_).transpose() * a_b;
    r.v.head<6>() += a_b * dt;
    pin::integrate(model_, r.q, r.v * dt, q_next_);
    r.q.swap(q_next_);  // no allocation per step: the two buffers trade places
    return a_b;
  }
};
