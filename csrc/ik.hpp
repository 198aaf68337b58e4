// The compiled IK controllers (pinuam.control.ik, pinuam.control.generalized):
//   eq. 9   qd = J^T (J J^T)^-1 b                       (pseudoinverse),
//   eq. 10  qd = qd0 + J^T (J J^T)^-1 (b - J qd0)        (null space, qd0 of eq. 11),
// on the task (J, b) of the EE Jacobian's arm columns and eq. 17's B_v_e (task rows), or
// on the generalized Jacobian's base-aware task (J*, v*). Their work arrays are
// allocated once, never in the step.
#pragma once

#include "common.hpp"
#include "kinematics.hpp"
#include "model.hpp"
#include "run.hpp"

// The minimum-norm solve of eq. 9 / eq. 10 on the task (Jt_, b_) into qd_ (qd0_ with
// `with0`); false when J J^T is singular (det(J J^T) <= tol (tr(J J^T)/m)^m).
struct MinNorm {
  int m_ = 0, n_ = 0;
  double tol_ = 0;
  MatX Jt_;                // the task's Jacobian (m x n)
  Vec3 b_ = Vec3::Zero();  // the task's right-hand side (m entries used)
  VecX qd_, qd0_;          // the joint rates (n) [rad/s] and eq. 11's qd0 (n)

  MinNorm(int m, int n, double tol)
      : m_(m), n_(n), tol_(tol), Jt_(MatX::Zero(m, n)), qd_(VecX::Zero(n)), qd0_(VecX::Zero(n)) {}

  // The task of the EE Jacobian: the arm's columns and B_v_e on the task rows.
  void plain_task(const BodyKinematics& kin, const std::vector<int>& rows_, const Vec3& B_v_e) {
    for (int i = 0; i < m_; ++i) Jt_.row(i) = kin.B_J.row(rows_[i]).tail(n_);
    for (int i = 0; i < m_; ++i) b_[i] = B_v_e[rows_[i]];
  }

  // Eq. 9 / eq. 10 as qd0 + J^T (J J^T)^{-1} (b - J qd0) (pinuam.control.linalg
  // min_norm_solution / solve_gram), into qd_.
  bool solve(bool with0) {
    if (m_ == 2) {  // the planar task: closed form in floats, as in Python
      double a00 = 0, a11 = 0, a01 = 0;
      for (int j = 0; j < n_; ++j) a00 += Jt_(0, j) * Jt_(0, j);
      for (int j = 0; j < n_; ++j) a11 += Jt_(1, j) * Jt_(1, j);
      for (int j = 0; j < n_; ++j) a01 += Jt_(0, j) * Jt_(1, j);
      const double det = a00 * a11 - a01 * a01;
      const double tr = 0.5 * (a00 + a11);
      if (!(det > tol_ * tr * tr)) return false;
      double b0 = b_[0], b1 = b_[1];
      if (with0) {
        double s0 = 0, s1 = 0;
        for (int j = 0; j < n_; ++j) s0 += Jt_(0, j) * qd0_[j];
        for (int j = 0; j < n_; ++j) s1 += Jt_(1, j) * qd0_[j];
        b0 -= s0;
        b1 -= s1;
      }
      const double inv = 1.0 / det;
      const double y0 = (a11 * b0 - a01 * b1) * inv;
      const double y1 = (a00 * b1 - a01 * b0) * inv;
      for (int j = 0; j < n_; ++j)
        qd_[j] =
            with0 ? qd0_[j] + y0 * Jt_(0, j) + y1 * Jt_(1, j) : y0 * Jt_(0, j) + y1 * Jt_(1, j);
      return true;
    }
    if (m_ == 3) return ik3(with0);  // linalg._min_norm_3, in floats
    if (m_ == 1) return ik1(with0);  // linalg._min_norm_1
    VecX b = b_.head(m_);
    if (with0) b -= Jt_ * qd0_;
    const MatX A = Jt_ * Jt_.transpose();
    const double tr = A.trace() / m_;
    Eigen::PartialPivLU<MatX> lu(A);
    if (!(lu.determinant() > tol_ * std::pow(tr, m_))) return false;
    const VecX y = lu.solve(b);
    qd_ = Jt_.transpose() * y;
    if (with0) qd_ = qd0_ + qd_;
    return true;
  }

  // The 1-row task (pinuam.control.linalg._min_norm_1): y = b / (J J^T).
  bool ik1(bool with0) {
    double a = 0;
    for (int j = 0; j < n_; ++j) a += Jt_(0, j) * Jt_(0, j);
    if (!(a > tol_ * a)) return false;
    double b = b_[0];
    if (with0) {
      double s = 0;
      for (int j = 0; j < n_; ++j) s += Jt_(0, j) * qd0_[j];
      b -= s;
    }
    const double y = b / a;
    for (int j = 0; j < n_; ++j) qd_[j] = with0 ? qd0_[j] + y * Jt_(0, j) : y * Jt_(0, j);
    return true;
  }

  // The 3-row task by the adjugate of J J^T (pinuam.control.linalg._min_norm_3).
  bool ik3(bool with0) {
    auto dot = [this](int a, int b) {
      double s = 0;
      for (int j = 0; j < n_; ++j) s += Jt_(a, j) * Jt_(b, j);
      return s;
    };
    const double a00 = dot(0, 0), a11 = dot(1, 1), a22 = dot(2, 2);
    const double a01 = dot(0, 1), a02 = dot(0, 2), a12 = dot(1, 2);
    const double c00 = a11 * a22 - a12 * a12;
    const double c01 = a02 * a12 - a01 * a22;
    const double c02 = a01 * a12 - a02 * a11;
    const double c11 = a00 * a22 - a02 * a02;
    const double c12 = a01 * a02 - a00 * a12;
    const double c22 = a00 * a11 - a01 * a01;
    const double det = a00 * c00 + a01 * c01 + a02 * c02;
    const double tr = (a00 + a11 + a22) / 3.0;
    if (!(det > tol_ * (tr * tr * tr))) return false;
    double b[3] = {b_[0], b_[1], b_[2]};
    if (with0)
      for (int i = 0; i < 3; ++i) {
        double s = 0;
        for (int j = 0; j < n_; ++j) s += Jt_(i, j) * qd0_[j];
        b[i] -= s;
      }
    const double inv = 1.0 / det;
    const double y0 = (c00 * b[0] + c01 * b[1] + c02 * b[2]) * inv;
    const double y1 = (c01 * b[0] + c11 * b[1] + c12 * b[2]) * inv;
    const double y2 = (c02 * b[0] + c12 * b[1] + c22 * b[2]) * inv;
    for (int j = 0; j < n_; ++j)  // left to right, as the Python expression
      qd_[j] = with0 ? qd0_[j] + y0 * Jt_(0, j) + y1 * Jt_(1, j) + y2 * Jt_(2, j)
                     : y0 * Jt_(0, j) + y1 * Jt_(1, j) + y2 * Jt_(2, j);
    return true;
  }
};

// The generalized Jacobian's task (pinuam.control.generalized.GeneralizedJacobian.task)
// into a MinNorm's Jt_ (m x n) and b_ (m), all in B and LOCAL base coordinates:
//   G = H_b^-1 H_bm (CRBA at the arm's angles, base at the identity; eq. 7, 16),
//   d = H_b^-1 (F_ctrl - c_b - g_b) (drift "control"), the previous step's drift
//   (nu - nu_prev + G (qd_prev - qd_prev_prev)) / dt, or none ("momentum"),
//   J* = (J_m - J_b G)[rows],  v* = B_v_e[rows] - (J_b (G qd_prev + dt d))[rows]
//   (+ (J_b - J_b0) nu with the second-order midpoint Jacobians at q + dt qd_prev / 2).
struct GeneralizedTask {
  const Model& model_;
  Data& data_;    // the loop's Data (CRBA at the kinematics' configuration)
  Data data_fd_;  // its own Data for the midpoint Jacobians
  pin::FrameIndex fid_;
  int n_;
  bool on = false, gj_second_ = true;
  int gj_drift_ = 0;          // 0 control, 1 previous step, 2 none (momentum)
  double gj_dt_ = 0;          // the control step [s]
  Vec6 f_gj_ = Vec6::Zero();  // this step's control wrench, for the drift
  MatX gj_G_;                 // H_b^-1 H_bm (6 x n)
  Mat6X gj_Jmid_;             // the EE Jacobian at the step's midpoint (6 x nv)
  Mat3X gj_Jstar_;            // J* (3 x n)
  VecX zero_nv_, q_fd_;

  GeneralizedTask(const Model& model, Data& data, pin::FrameIndex fid)
      : model_(model),
        data_(data),
        data_fd_(model),
        fid_(fid),
        n_(model.nv - 6),
        zero_nv_(VecX::Zero(model.nv)),
        q_fd_(pin::neutral(model)) {}

  void configure(int drift, bool second_order, double dt) {
    if (drift < 0 || drift > 2) throw std::invalid_argument("drift: 0..2");
    if (!(dt > 0)) throw std::invalid_argument("dt must be > 0");
    on = true;
    gj_G_ = MatX::Zero(6, n_);
    gj_Jmid_ = Mat6X::Zero(6, model_.nv);
    gj_Jstar_ = Mat3X::Zero(3, n_);
    gj_drift_ = drift;
    gj_second_ = second_order;
    gj_dt_ = dt;
  }

  // The task at the observed state (q, v) whose kinematics `kin` holds; r (or nullptr, for
  // the tests' face) keeps the previous step of the "previous-step" drift.
  void task(const Vec3& B_v_e, const VecX& q, const VecX& v, const BodyKinematics& kin,
            const std::vector<int>& rows_, Run* r, MinNorm& out) {
    const int m_ = out.m_;
    const Mat6X& J_ = kin.B_J;
    MatX& Jt_ = out.Jt_;
    Vec3& b_ = out.b_;
    pin::crba(model_, data_, kin.q_body, pin::Convention::LOCAL);  // kinematics(q)
    const Mat6 Hinv = data_.Ycrb[1].inverse();
    MatX& G = gj_G_;  // work arrays of the Loop: no allocation per step
    G.noalias() = Hinv * data_.M.topRightCorner(6, n_);
    const Vec6 nu = v.head<6>();
    const auto qd_prev = v.tail(n_);
    Vec6 dnu = G * qd_prev;
    if (gj_drift_ == 0) {  // this step's control wrench, known before the IK (step 4)
      const Vec6 rhs = f_gj_ - pin::rnea(model_, data_, q, v, zero_nv_).head<6>();
      dnu += gj_dt_ * (Hinv * rhs);
    } else if (gj_drift_ == 1 && r != nullptr) {  // the previous step's drift, exact
      if (r->gj_have_prev) dnu += (nu - r->gj_nu_prev) + G * (qd_prev - r->gj_qd_prev);
      r->gj_nu_prev = nu;
      r->gj_qd_prev = qd_prev;
      r->gj_have_prev = true;
    }
    const auto Jb0 = J_.topLeftCorner<3, 6>();
    if (gj_second_) {  // the Jacobians at the midpoint of the step
      q_fd_.tail(n_) = q.tail(n_) + (0.5 * gj_dt_) * qd_prev;
      gj_Jmid_.setZero();
      pin::computeFrameJacobian(model_, data_fd_, q_fd_, fid_, pin::LOCAL_WORLD_ALIGNED, gj_Jmid_);
    }
    const Mat6X& Jsrc = gj_second_ ? gj_Jmid_ : J_;
    const Eigen::Matrix<double, 3, 6> Jb = Jsrc.topLeftCorner<3, 6>();
    Mat3X& Jstar = gj_Jstar_;
    Jstar = Jsrc.block(0, 6, 3, n_);
    Jstar.noalias() -= Jb * G;
    Vec3 corr = Jb * dnu;
    if (gj_second_) corr += (Jb - Jb0) * nu;
    for (int i = 0; i < m_; ++i) {
      Jt_.row(i) = Jstar.row(rows_[i]);
      b_[i] = B_v_e[rows_[i]] - corr[rows_[i]];
    }
  }
};
