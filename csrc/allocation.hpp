// Control allocation of the full plant: a desired body wrench to rotor thrusts within
// their limits (pinuam.actuation.allocation.Allocator, its oracle in the tests).
//
//   min_{lb <= T <= ub} || W (A T - w_d) ||^2,   W = diag(1, 1, 1, w_tau, w_tau, w_tau),
//
// 1. the weighted pseudoinverse solution T = (W A)^+ W w_d when it is within the limits;
// 2. otherwise bounded-variable least squares (Stark & Parker 1995, "Bounded-Variable
//    Least-Squares: an Algorithm and Applications", Computational Statistics 10): an
//    active set, attitude winning over altitude through w_tau; then the torque rows
//    solved exactly on the rotors not at a limit, when they can be, the force rows fitted
//    in their null space (lexicographic least squares).
//
// Frames: A (6 x r) maps thrusts [N] to the wrench at the base origin in B [N; N m].
// Least squares are minimum-norm (complete orthogonal decomposition), as numpy's lstsq.
#pragma once

#include "common.hpp"

#include <Eigen/QR>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace pinuam {

// Columns of M where mask is set.
inline MatX columns(const MatX& M, const std::vector<bool>& mask) {
  int n = 0;
  for (bool b : mask) n += b;
  MatX out(M.rows(), n);
  for (int j = 0, c = 0; j < static_cast<int>(mask.size()); ++j)
    if (mask[j]) out.col(c++) = M.col(j);
  return out;
}

inline VecX lstsq(const MatX& C, const VecX& d) {
  return Eigen::CompleteOrthogonalDecomposition<MatX>(C).solve(d);
}

struct Allocator {
  MatX A, WA, WA_pinv;            // (6 x r), W A, (W A)^+
  Eigen::Matrix<double, 6, 6> P;  // projector on the range of W A
  Vec6 W = Vec6::Ones();
  VecX lb, ub;

  Allocator() = default;
  Allocator(const MatX& A_, const Vec6& W_, const VecX& lb_, const VecX& ub_)
      : A(A_), W(W_), lb(lb_), ub(ub_) {
    if (A.rows() != 6 || lb.size() != A.cols() || ub.size() != A.cols())
      throw std::invalid_argument("allocation: A (6 x r), lb and ub (r)");
    WA = W.asDiagonal() * A;
    WA_pinv = WA.completeOrthogonalDecomposition().pseudoInverse();
    P = WA * WA_pinv;
  }

  // The thrusts for the wrench w (6) and whether the limits were active.
  VecX allocate(const Vec6& w, bool* saturated = nullptr) const {
    const Vec6 Ww = W.asDiagonal() * w;
    VecX T = WA_pinv * Ww;
    const bool sat = ((T.array() < lb.array() - 1e-9) || (T.array() > ub.array() + 1e-9)).any();
    if (sat) {
      T = bvls(WA, Ww, T.cwiseMax(lb).cwiseMin(ub));
      T = torque_exact(T, w);
    }
    if (saturated != nullptr) *saturated = sat;
    return T.cwiseMax(lb).cwiseMin(ub);
  }

  // min_{lb <= x <= ub} |C x - d|^2 / 2 by the active set of Stark & Parker.
  VecX bvls(const MatX& C, const VecX& d, VecX x) const {
    const int n = static_cast<int>(C.cols());
    std::vector<bool> at_lb(n), at_ub(n, false), pinned(n);
    for (int j = 0; j < n; ++j) {
      pinned[j] = ub[j] - lb[j] <= 1e-12;
      at_lb[j] = pinned[j];
      if (pinned[j]) x[j] = lb[j];
    }
    const double cmax = C.cwiseAbs().maxCoeff();
    const double dmax = d.size() ? d.cwiseAbs().maxCoeff() : 0.0;
    const double tol_g = 1e-11 * std::max(1.0, cmax * cmax * std::max(1.0, dmax));
    for (int it = 0; it < 10 * n + 20; ++it) {
      inner(C, d, x, at_lb, at_ub);
      const VecX g = C.transpose() * (C * x - d);
      int best = -1;
      double score_max = -std::numeric_limits<double>::infinity();
      for (int j = 0; j < n; ++j) {  // the multiplier of the wrong sign, largest first
        const double s = pinned[j] ? 0.0 : (at_lb[j] ? -g[j] : 0.0) + (at_ub[j] ? g[j] : 0.0);
        if (s > score_max) {
          score_max = s;
          best = j;
        }
      }
      if (best < 0 || score_max <= tol_g) break;
      at_lb[best] = at_ub[best] = false;
    }
    return x;
  }

  // The inner loop: move x to the free variables' optimum, or to the first new bound.
  void inner(const MatX& C, const VecX& d, VecX& x, std::vector<bool>& at_lb,
             std::vector<bool>& at_ub) const {
    const int n = static_cast<int>(C.cols());
    for (int pass = 0; pass <= n; ++pass) {
      std::vector<bool> free(n), bound(n);
      std::vector<int> idx;
      for (int j = 0; j < n; ++j) {
        free[j] = !(at_lb[j] || at_ub[j]);
        bound[j] = !free[j];
        if (free[j]) idx.push_back(j);
      }
      if (idx.empty()) return;
      VecX x_bound(n - static_cast<int>(idx.size()));
      for (int j = 0, c = 0; j < n; ++j)
        if (bound[j]) x_bound[c++] = x[j];
      const VecX rhs = d - columns(C, bound) * x_bound;
      const VecX z = lstsq(columns(C, free), rhs);
      const int m = static_cast<int>(idx.size());
      bool inside = true;
      for (int i = 0; i < m; ++i)
        inside = inside && z[i] >= lb[idx[i]] - 1e-12 && z[i] <= ub[idx[i]] + 1e-12;
      if (inside) {
        for (int i = 0; i < m; ++i) x[idx[i]] = std::clamp(z[i], lb[idx[i]], ub[idx[i]]);
        return;
      }
      // the step towards z as far as the bounds allow
      double a = std::numeric_limits<double>::infinity();
      int first = -1;
      std::vector<double> alpha(m, std::numeric_limits<double>::infinity());
      for (int i = 0; i < m; ++i) {
        const int j = idx[i];
        const double dz = z[i] - x[j];
        if (z[i] < lb[j])
          alpha[i] = (lb[j] - x[j]) / dz;
        else if (z[i] > ub[j])
          alpha[i] = (ub[j] - x[j]) / dz;
        if (std::isnan(alpha[i])) alpha[i] = std::numeric_limits<double>::infinity();
        if (alpha[i] < a) {
          a = alpha[i];
          first = i;
        }
      }
      a = std::clamp(a, 0.0, 1.0);
      bool hit = false;
      std::vector<double> xf(m);
      for (int i = 0; i < m; ++i) {
        const int j = idx[i];
        xf[i] = std::clamp(x[j] + a * (z[i] - x[j]), lb[j], ub[j]);
      }
      for (int i = 0; i < m; ++i) {
        const int j = idx[i];
        x[j] = xf[i];
        const bool lo = z[i] < lb[j] && xf[i] <= lb[j] + 1e-12;
        const bool hi = z[i] > ub[j] && xf[i] >= ub[j] - 1e-12;
        at_lb[j] = at_lb[j] || lo;
        at_ub[j] = at_ub[j] || hi;
        hit = hit || lo || hi;
      }
      if (!hit && first >= 0) {  // numerical safety: fix the first blocker
        const int j = idx[first];
        if (z[first] < lb[j]) {
          at_lb[j] = true;
          x[j] = lb[j];
        } else if (z[first] > ub[j]) {
          at_ub[j] = true;
          x[j] = ub[j];
        }
      }
    }
  }

  // The torque rows exactly on the rotors not at a limit, the force rows fitted in their
  // null space; T unchanged when the torque cannot be met there or a limit would break.
  VecX torque_exact(const VecX& T, const Vec6& w) const {
    const int n = static_cast<int>(T.size());
    std::vector<bool> free(n), bound(n);
    int nf = 0;
    for (int j = 0; j < n; ++j) {
      free[j] = T[j] > lb[j] + 1e-9 && T[j] < ub[j] - 1e-9;
      bound[j] = !free[j];
      nf += free[j];
    }
    if (nf == 0) return T;
    VecX T_bound(n - nf);
    for (int j = 0, c = 0; j < n; ++j)
      if (bound[j]) T_bound[c++] = T[j];
    const MatX At = A.bottomRows(3), Af = A.topRows(3);
    const Vec3 rt = w.tail<3>() - columns(At, bound) * T_bound;
    const Vec3 rf = w.head<3>() - columns(Af, bound) * T_bound;
    const MatX Atf = columns(At, free);
    VecX xp = lstsq(Atf, rt);
    if ((Atf * xp - rt).norm() > 1e-9 * std::max(1.0, w.tail<3>().norm())) return T;
    Eigen::JacobiSVD<MatX> svd(Atf, Eigen::ComputeFullV);
    const VecX s = svd.singularValues();
    const double smax = s.size() ? s.maxCoeff() : 0.0;
    int rank = 0;
    for (int i = 0; i < s.size(); ++i) rank += s[i] > 1e-10 * std::max(1.0, smax);
    const MatX null = svd.matrixV().rightCols(nf - rank);
    if (null.cols() > 0) {
      const MatX Aff = columns(Af, free);
      xp += null * lstsq(Aff * null, rf - Aff * xp);
    }
    VecX out = T;
    for (int j = 0, c = 0; j < n; ++j) {
      if (!free[j]) continue;
      if (xp[c] < lb[j] - 1e-9 || xp[c] > ub[j] + 1e-9) return T;
      out[j] = xp[c++];
    }
    return out;
  }
};

}  // namespace pinuam
