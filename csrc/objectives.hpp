// The compiled secondary objectives of the null-space controller (eq. 11: qd0 = k0
// (dw/dq)^T), pinuam.control.objectives. Each has its own work arrays, allocated once.
#pragma once

#include "common.hpp"
#include "kinematics.hpp"
#include "model.hpp"

// CogOffset (eq. 13): w(q) = -sum_{a in axes} (B_p_G[a] - c_base[a])^2, the arm's CoM
// kept over the base's CoG on the chosen axes; its gradient analytic (eq. 14:
// dw/dq = -2 sum_a p_a J_G[a, arm]) or by eq. 15's forward differences of step eps.
struct CogOffset {
  const Model& model_;
  Data data_fd_;  // its own Data for the finite differences
  pin::JointIndex root_;
  Vec3 c_base_;
  std::vector<int> axes_;
  bool fd_;
  double eps_;  // eq. 15's step [rad]
  double k0_;   // eq. 11's gain
  int n_;
  VecX q_fd_, grad_;
  Mat3X JG_fd_;

  CogOffset(const Model& model, int root, const Vec3& c_base, const std::vector<int>& axes,
            bool finite_difference, double epsilon, double k0)
      : model_(model),
        data_fd_(model),
        root_(static_cast<pin::JointIndex>(root)),
        c_base_(c_base),
        axes_(axes),
        fd_(finite_difference),
        eps_(epsilon),
        k0_(k0),
        n_(model.nv - 6),
        q_fd_(pin::neutral(model)),
        grad_(VecX::Zero(n_)),
        JG_fd_(Mat3X::Zero(3, model.nv)) {
    for (int a : axes_)
      if (a < 0 || a > 2) throw std::invalid_argument("CoG axes must be in 0..2");
  }

  // w of eq. 13 at a joint configuration (CogOffset._w, for eq. 15).
  double value(const VecX& q_arm) {
    q_fd_.tail(n_) = q_arm;
    JG_fd_.setZero();
    pin::jacobianSubtreeCenterOfMass(model_, data_fd_, q_fd_, root_, JG_fd_);
    const Vec3 p = data_fd_.com[root_] - c_base_;
    double s = 0.0;
    for (int a : axes_) s += p[a] * p[a];
    return -s;
  }

  // qd0 = k0 (dw/dq)^T of eq. 11 (CogOffset.scaled_gradient) at q, whose kinematics `kin`
  // holds (B_p_G, B_J_G), into qd0_.
  void scaled_gradient(const VecX& q, const BodyKinematics& kin, VecX& qd0_) {
    const Vec3& pG_ = kin.B_p_G;
    const Mat3X& JG_ = kin.B_J_G;
    if (fd_) {  // eq. 15: forward difference, one coordinate at a time
      const VecX q_arm = q.tail(n_);
      const double w0 = value(q_arm);
      for (int i = 0; i < n_; ++i) {
        VecX qp = q_arm;
        qp[i] += eps_;
        grad_[i] = (value(qp) - w0) / eps_;
      }
      qd0_ = k0_ * grad_;
      return;
    }
    if (axes_.size() == 1) {
      const int a = axes_[0];
      qd0_ = (-2.0 * k0_ * pG_[a]) * JG_.row(a).tail(n_).transpose();
      return;
    }
    grad_.setZero();
    for (int j = 0; j < n_; ++j) {
      double s = 0.0;
      for (int a : axes_) s += pG_[a] * JG_(a, 6 + j);
      grad_[j] = -2.0 * s;
    }
    qd0_ = k0_ * grad_;
  }
};
