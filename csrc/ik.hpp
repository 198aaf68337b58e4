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
  // the m x m Gram system J J^T y = b - J qd0, at most 3 x 3: no heap in the step
  using Gram = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3, 3>;
  using Small = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 3, 1>;
  Gram gram_;
  Small y_;
  Eigen::PartialPivLU<Gram> lu_;

  MinNorm(int m, int n, double tol)
      : m_(m),
        n_(n),
        tol_(tol),
        Jt_(MatX::Zero(m, n)),
        qd_(VecX::Zero(n)),
        qd0_(VecX::Zero(n)),
        gram_(Gram::Zero(m, m)),
        y_(Small::Zero(m)),
        lu_(m) {
    if (m < 1 || m > 3) throw std::invalid_argument("a task has 1 to 3 rows");
  }

  // The task of the EE Jacobian: the arm's columns and B_v_e on the task rows.
  void plain_task(const BodyKinematics& kin, const std::vector<int>& rows_, const Vec3& B_v_e) {
    for (int i = 0; i < m_; ++i) Jt_.row(i) = kin.B_J.row(rows_[i]).tail(n_);
    for (int i = 0; i < m_; ++i) b_[i] = B_v_e[rows_[i]];
  }

  // Eq. 9 / eq. 10 as qd0 + J^T (J J^T)^{-1} (b - J qd0) (pinuam.control.linalg
  // min_norm_solution / solve_gram), into qd_, by an LU of the m x m Gram matrix.
  bool solve(bool with0) {
    Small rhs = b_.head(m_);
    if (with0) rhs.noalias() -= Jt_ * qd0_;
    gram_.noalias() = Jt_ * Jt_.transpose();
    const double tr = gram_.trace() / m_;
    lu_.compute(gram_);
    if (!(lu_.determinant() > tol_ * std::pow(tr, m_))) return false;
    y_ = lu_.solve(rhs);
    qd_.noalias() = Jt_.transpose() * y_;
    if (with0) qd_ += qd0_;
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

  CrbaStamp& crba_;  // the loop's: this task's CRBA, reused by the full plant's servos

  GeneralizedTask(const Model& model, Data& data, pin::FrameIndex fid, CrbaStamp& crba)
      : model_(model),
        data_(data),
        data_fd_(model),
        fid_(fid),
        n_(model.nv - 6),
        zero_nv_(VecX::Zero(model.nv)),
        q_fd_(pin::neutral(model)),
        crba_(crba) {}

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
    crba_.arm = kin.q_body.tail(n_);
    crba_.valid = true;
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
