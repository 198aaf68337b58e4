// The UAV controllers of the compiled loop: the paper's hover PID and Lee et al.'s
// geometric SE(3) controller. Each maps the state k-1 to the control wrench's last four
// entries (U1 along +z_B [N], body torque [N·m]); step 4 of Section 3.2.
//
// Frames: q[0:3] is the base origin in W, R = W_R_B, v[0:3] and v[3:6] the LOCAL (B)
// linear and angular velocity of the base. SI units.
#pragma once

#include "common.hpp"

#include <algorithm>
#include <cmath>

namespace pinuam {

struct Pid {
  double kP = 0, kD = 0, kI = 0;
};

// The paper's hover PID (eq. 4-5; pinuam.control.uav.HoverController), its gains and
// integrators. Planar: the z and pitch loops only (the paper's planar UAV).
struct HoverPid {
  bool planar = true;
  Pid z, pitch, roll, yaw;
  double hover_thrust = 0, z_ref = 0;
  double tau_trim[3] = {0, 0, 0};
  double int_z = 0, int_roll = 0, int_pitch = 0, int_yaw = 0;

  // One control period dt: the integrators advance, (U1, tau_x, tau_y, tau_z) returned.
  Eigen::Vector4d command(const VecX& q, const VecX& v, const Mat3& R, double dt) {
    const double W_zdot = R(2, 0) * v[0] + R(2, 1) * v[1] + R(2, 2) * v[2];
    const double ez = q[2] - z_ref;
    int_z += ez * dt;
    const double U1 = hover_thrust - z.kP * ez - z.kD * W_zdot - z.kI * int_z;
    double tau_x = 0.0, tau_y, tau_z = 0.0;
    if (planar) {
      const double pitch_angle = std::atan2(R(0, 2), R(2, 2));  // phi about y
      int_pitch += pitch_angle * dt;
      tau_y = tau_trim[1] - pitch.kP * pitch_angle - pitch.kD * v[4] - pitch.kI * int_pitch;
    } else {
      // Z-Y-X Euler angles of R
      const double pitch_angle = std::asin(std::max(-1.0, std::min(1.0, -R(2, 0))));
      const double roll_angle = std::atan2(R(2, 1), R(2, 2));
      const double yaw_angle = std::atan2(R(1, 0), R(0, 0));
      int_roll += roll_angle * dt;
      int_pitch += pitch_angle * dt;
      int_yaw += yaw_angle * dt;
      tau_y = tau_trim[1] - pitch.kP * pitch_angle - pitch.kD * v[4] - pitch.kI * int_pitch;
      tau_x = tau_trim[0] - roll.kP * roll_angle - roll.kD * v[3] - roll.kI * int_roll;
      tau_z = tau_trim[2] - yaw.kP * yaw_angle - yaw.kD * v[5] - yaw.kI * int_yaw;
    }
    return Eigen::Vector4d(U1, tau_x, tau_y, tau_z);
  }
};

// Lee, Leok and McClamroch (IEEE CDC 2010), holding a pose
// (pinuam.control.se3.GeometricController):
//   F = -k_x e_x - k_v e_v + m g e_3,  f = F . R e_3,
//   b_3d = F/|F|, b_2d = b_3d x b_1d / |.|, R_d = [b_2d x b_3d, b_2d, b_3d],
//   e_R = (R_d^T R - R^T R_d)^vee / 2,  M = -k_R e_R - k_Omega Omega + Omega x J Omega + M_trim.
// Stateless: the references are the start's position and heading, Omega_d = 0.
struct Geometric {
  Vec3 k_x = Vec3::Zero(), k_v = Vec3::Zero(), k_R = Vec3::Zero(), k_Omega = Vec3::Zero();
  double mass = 0, g = 0;
  Mat3 B_J = Mat3::Zero();  // rotational inertia about the base origin, in B [kg m^2]
  Vec3 W_p_ref = Vec3::Zero();
  Vec3 b1d = Vec3::UnitX();  // the heading to hold, in W
  Vec3 tau_trim = Vec3::Zero();

  Eigen::Vector4d command(const VecX& q, const VecX& v, const Mat3& R) const {
    const Vec3 W_v = R * v.head<3>();  // LOCAL linear velocity -> W
    const Vec3 B_Omega = v.segment<3>(3);
    Vec3 F = -k_x.cwiseProduct(q.head<3>() - W_p_ref) - k_v.cwiseProduct(W_v);
    F[2] += mass * g;
    const double f = F.dot(R.col(2));
    const Vec3 b3d = F / F.norm();
    const Vec3 b2d = b3d.cross(b1d).normalized();
    Mat3 Rd;
    Rd.col(0) = b2d.cross(b3d);
    Rd.col(1) = b2d;
    Rd.col(2) = b3d;
    const Mat3 E = Rd.transpose() * R - R.transpose() * Rd;
    const Vec3 e_R = 0.5 * Vec3(E(2, 1), E(0, 2), E(1, 0));  // the vee map
    const Vec3 M = -k_R.cwiseProduct(e_R) - k_Omega.cwiseProduct(B_Omega) +
                   B_Omega.cross(B_J * B_Omega) + tau_trim;
    return Eigen::Vector4d(f, M[0], M[1], M[2]);
  }
};

}  // namespace pinuam
