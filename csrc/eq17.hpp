// Eq. 17 of the paper (pinuam.sim.step.eq17_plain): the EE velocity the arm
// must produce in B, the desired W_v_des(k) less what the base's motion gives it,
//   B_v_e = W_R_B^T W_v_des - J_b nu   (J_b: the EE Jacobian's base columns, nu = v[0:6]),
// with its variants (pinuam.enums.Eq17Variant) and an optional EE position feedback
// W_v_des + ee_gain (W_p_des(k-1) - W_p_EE).
#pragma once

#include "common.hpp"
#include "kinematics.hpp"

struct Eq17Part {
  int variant = EQ17_FULL;
  double ee_gain = 0.0;  // [1/s]

  // Vd: W_v_des of row k (3) [m/s]; Pd: W_p_des of row k-1 (3) [m]; R = W_R_B; (q, v) the
  // state k-1 whose kinematics `kin` holds.
  Vec3 operator()(const double* Vd, const double* Pd, const Mat3& R, const VecX& q, const VecX& v,
                  const BodyKinematics& kin) const {
    Vec3 W_v = Eigen::Map<const Vec3>(Vd);
    if (ee_gain != 0.0)  // W_p_EE = p + R B_r_EE
      W_v += ee_gain * (Eigen::Map<const Vec3>(Pd) - q.head<3>() - R * kin.B_r_EE);
    const auto J_b = kin.B_J.topLeftCorner<3, 6>();  // J_b nu = B_v_b + B_omega_b x B_r_EE
    const Vec6 nu = v.head<6>();
    switch (variant) {
      case EQ17_FULL:
        return R.transpose() * W_v - J_b * nu;
      case EQ17_NO_OMEGA:
        return R.transpose() * W_v - v.head<3>();
      case EQ17_NO_ROTATION:
        return W_v - R * (J_b * nu);
      default:  // EQ17_NO_BASE
        return R.transpose() * W_v;
    }
  }
};
