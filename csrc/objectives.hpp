// The compiled secondary objectives of the null-space controller (eq. 11: qd0 = k0
// (dw/dq)^T), pinuam.control.objectives: CogOffset (eq. 13-15), JointLimitDistance,
// Manipulability (analytic) and their WeightedSum. Each has its own work arrays,
// allocated once (a term's when it is added, before the run).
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

// JointLimitDistance (Liégeois 1977; pinuam.control.objectives.JointLimitDistance):
//   w = -1/(2n) sum_i ((q_i - q_mid_i) / span_i)^2,  dw/dq_i = -c_i (q_i - q_mid_i),
// c_i = 1 / (n span_i^2), zero for a joint without finite limits [1/rad^2].
struct JointLimitDistance {
  VecX c, q_mid;  // (n) [1/rad^2], (n) [rad]

  // dw/dq (n) [1/rad] at the arm angles q_arm, into g.
  void gradient(const Eigen::Ref<const VecX>& q_arm, VecX& g) const {
    g = -c.cwiseProduct(q_arm - q_mid);
  }
};

// Manipulability (Yoshikawa 1985; pinuam.control.objectives.Manipulability), analytic:
//   w = sqrt(det(J J^T)),  dw/dq_i = w tr((J J^T)^-1 J (dJ/dq_i)^T),
// J the task rows of the EE Jacobian's arm columns (m x n, in B [m/rad]), and for a serial
// chain of 1-DoF joints dv_j/dq_i = omega_i x v_j (i <= j), omega_j x v_i (i > j), with v_j
// and omega_j the linear and angular parts of column j.
struct Manipulability {
  std::vector<int> rows;  // the task rows (0..2)
  int m = 0, n = 0;
  MatX J, K;  // the task Jacobian (m x n) and (J J^T)^-1 J (m x n)
  using Gram = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3, 3>;
  Gram A;
  Eigen::PartialPivLU<Gram> lu;

  Manipulability(const std::vector<int>& task_rows, int n_arm)
      : rows(task_rows),
        m(static_cast<int>(task_rows.size())),
        n(n_arm),
        J(MatX::Zero(m, n_arm)),
        K(MatX::Zero(m, n_arm)),
        A(Gram::Zero(m, m)),
        lu(m) {
    if (m < 1 || m > 3) throw std::invalid_argument("a task has 1 to 3 rows");
  }

  // dw/dq (n) [m^m/rad] from the kinematics of the state, into g.
  void gradient(const BodyKinematics& kin, VecX& g) {
    for (int a = 0; a < m; ++a) J.row(a) = kin.B_J.row(rows[a]).tail(n);
    A.noalias() = J * J.transpose();
    lu.compute(A);
    const double w = std::sqrt(std::max(lu.determinant(), 0.0));
    if (w == 0.0) {
      g.setZero();
      return;
    }
    K = lu.solve(J);
    for (int i = 0; i < n; ++i) {
      const Vec3 v_i = kin.B_J.block<3, 1>(0, 6 + i), om_i = kin.B_J.block<3, 1>(3, 6 + i);
      double s = 0.0;
      for (int j = 0; j < n; ++j) {
        const Vec3 v_j = kin.B_J.block<3, 1>(0, 6 + j), om_j = kin.B_J.block<3, 1>(3, 6 + j);
        const Vec3 d = i <= j ? Vec3(om_i.cross(v_j)) : Vec3(om_j.cross(v_i));  // dv_j/dq_i
        for (int a = 0; a < m; ++a) s += K(a, j) * d[rows[a]];
      }
      g[i] = w * s;
    }
  }
};

// WeightedSum (pinuam.control.objectives.WeightedSum) of compiled objectives: dw/dq =
// sum_t c_t dw_t/dq. A single compiled objective other than the loop's CogOffset is a sum
// of one term. Each term keeps its own work arrays.
struct ObjectiveSum {
  enum Kind : int { COG = 0, JOINT_LIMITS = 1, MANIPULABILITY = 2 };
  struct Term {
    double weight;
    int kind;
    size_t index;  // into the vector of its kind
  };
  std::vector<Term> terms;
  std::vector<CogOffset> cogs;
  std::vector<JointLimitDistance> limits;
  std::vector<Manipulability> manips;
  VecX g;  // one term's gradient (n)

  bool active() const { return !terms.empty(); }

  // k0 dw/dq (eq. 11's qd0) at q, whose kinematics `kin` holds, into qd0.
  void scaled_gradient(const VecX& q, const BodyKinematics& kin, double k0, VecX& qd0) {
    qd0.setZero();
    for (const Term& t : terms) {
      switch (t.kind) {
        case COG:
          cogs[t.index].scaled_gradient(q, kin, g);  // its k0 is 1: the gradient
          break;
        case JOINT_LIMITS:
          limits[t.index].gradient(q.tail(kin.n), g);
          break;
        default:
          manips[t.index].gradient(kin, g);
      }
      qd0 += (k0 * t.weight) * g;
    }
  }
};
