// Eq. 17 of the paper (pinuam.sim.step.eq17_fast / eq17_plain): the EE velocity the arm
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
    const Vec3& ee_ = kin.B_r_EE;
    if (variant == EQ17_FULL && ee_gain == 0.0) {  // eq17_fast, in floats
      const double dx = Vd[0], dy = Vd[1], dz = Vd[2];
      const double vx = v[0], vy = v[1], vz = v[2], wx = v[3], wy = v[4], wz = v[5];
      const double rx = ee_[0], ry = ee_[1], rz = ee_[2];
      return Vec3(R(0, 0) * dx + R(1, 0) * dy + R(2, 0) * dz - vx - wy * rz + wz * ry,
                  R(0, 1) * dx + R(1, 1) * dy + R(2, 1) * dz - vy - wz * rx + wx * rz,
                  R(0, 2) * dx + R(1, 2) * dy + R(2, 2) * dz - vz - wx * ry + wy * rx);
    }
    Vec3 W_v(Vd[0], Vd[1], Vd[2]);
    if (ee_gain != 0.0) {
      const Vec3 err = Vec3(Pd[0], Pd[1], Pd[2]) - q.head<3>() - fixed_mv(R, ee_);
      W_v = W_v + ee_gain * err;
    }
    const Mat3 Rt = R.transpose();
    const Vec6 nu = v.head<6>();
    switch (variant) {  // eq17_plain, its products in the fixed order of pinuam.linalg
      case EQ17_FULL:
        return fixed_mv(Rt, W_v) - fixed_mv(kin.B_J.topLeftCorner<3, 6>(), nu);
      case EQ17_NO_OMEGA:
        return fixed_mv(Rt, W_v) - v.head<3>();
      case EQ17_NO_ROTATION:
        return W_v - fixed_mv(R, fixed_mv(kin.B_J.topLeftCorner<3, 6>(), nu));
      default:
        return fixed_mv(Rt, W_v);
    }
  }
};
