// The full plant's physics integrators on the free-flyer model
// (pinuam.sim.integrators, whose docstring gives the sources).
//
// Pinocchio's free-flyer velocity (B_v, B_w) is LOCAL and ABA's a[0:3] = d(B_v)/dt is the
// spatial acceleration: W_a = W_R_B (a[0:3] + B_w x B_v) is the classical one
// (Featherstone 2008, sec. 2.11). Both steps carry the base's linear velocity in W, as
// MuJoCo's free joint does, so that a torque-free spin does not rotate B_v explicitly
// (which grows the speed by sqrt(1 + (|w| h)^2) a step).
//
//   euler: W_v' = W_R_B B_v + h W_a, (B_w', qd') = (B_w, qd) + h a[3:],
//          W_p' = W_p + h W_v', W_R_B' = W_R_B exp(h B_w'), q' = q (+) h qd',
//          B_v' = W_R_B'^T W_v'                       (semi-implicit Euler, order 1)
//   rk4:   classical RK4 on y = (dp, theta, dq, W_v, B_w, qd) about the step's start,
//          W_R_B(theta) = W_R_B exp(theta), theta' = J_r(theta)^-1 B_w (Munthe-Kaas 1999;
//          J_r^-1 of SO(3): Sola et al. 2018, eq. 144), the controls held (order 4).
#pragma once

#include "common.hpp"

#include <cmath>

#include <pinocchio/algorithm/joint-configuration.hpp>

namespace pinuam {

inline Mat3 rot_of(const VecX& q) {
  return Eigen::Quaterniond(q[6], q[3], q[4], q[5]).toRotationMatrix();
}

inline Mat3 skew3(const Vec3& t) {
  Mat3 S;
  S << 0.0, -t[2], t[1], t[2], 0.0, -t[0], -t[1], t[0], 0.0;
  return S;
}

// The inverse right Jacobian of SO(3) (pinuam.sim.integrators.jr_inv).
inline Mat3 jr_inv(const Vec3& theta) {
  const double t2 = theta.dot(theta);
  const double t = std::sqrt(t2);
  const double c =
      t < 1e-4 ? 1.0 / 12.0 + t2 / 720.0 : 1.0 / t2 - (1.0 + std::cos(t)) / (2.0 * t * std::sin(t));
  const Mat3 S = skew3(theta);
  return Mat3::Identity() + 0.5 * S + c * (S * S);
}

// (W_p0 + dp, W_R_B0 exp(theta), q0 (+) dq): a zero linear twist keeps the origin.
template <class ModelT>
VecX local_config(const ModelT& model, const VecX& q0, const Vec3& dp, const Vec3& theta,
                  const VecX& dq) {
  VecX t = VecX::Zero(model.nv);
  t.segment<3>(3) = theta;
  t.tail(model.nv - 6) = dq;
  VecX q = pinocchio::integrate(model, q0, t);
  q.head<3>() = q0.head<3>() + dp;
  return q;
}

// One semi-implicit Euler step, in place on (q, v) (pinuam.sim.integrators.euler_step).
template <class ModelT>
void euler_step(const ModelT& model, VecX& q, VecX& v, const VecX& a, double h) {
  const Mat3 R = rot_of(q);
  const Vec3 B_v = v.head<3>();
  const Vec3 B_w = v.segment<3>(3);
  const Vec3 W_v = R * B_v + h * (R * Vec3(a.head<3>() + B_w.cross(B_v)));
  const VecX w_qd = v.tail(model.nv - 3) + h * a.tail(model.nv - 3);
  VecX t = VecX::Zero(model.nv);
  t.tail(model.nv - 3) = h * w_qd;
  VecX q_next = pinocchio::integrate(model, q, t);
  q_next.head<3>() = q.head<3>() + h * W_v;
  v.head<3>() = rot_of(q_next).transpose() * W_v;
  v.tail(model.nv - 3) = w_qd;
  q.swap(q_next);
}

// One RK4 step with the controls held, in place on (q, v); a1 = accel(q, v)
// (pinuam.sim.integrators.rk4_step).
template <class ModelT, class Accel>
void rk4_step(const ModelT& model, VecX& q, VecX& v, double h, Accel&& accel, const VecX& a1) {
  const Eigen::Index n = model.nv - 6;
  const Mat3 R0 = rot_of(q);
  VecX y0 = VecX::Zero(12 + 2 * n);  // dp, theta, dq, W_v, B_w, qd
  y0.segment<3>(6 + n) = R0 * v.head<3>();
  y0.tail(3 + n) = v.tail(3 + n);
  auto f = [&](const VecX& y, const VecX* a_known) {
    const Vec3 theta = y.segment<3>(3);
    const Vec3 W_v = y.segment<3>(6 + n);
    const Vec3 B_w = y.segment<3>(9 + n);
    const VecX qy = local_config(model, q, Vec3(y.head<3>()), theta, VecX(y.segment(6, n)));
    const Mat3 R = rot_of(qy);
    const Vec3 B_v = R.transpose() * W_v;
    VecX vy(model.nv);
    vy.head<3>() = B_v;
    vy.tail(3 + n) = y.tail(3 + n);
    const VecX a = a_known ? *a_known : VecX(accel(qy, vy));
    VecX dy(y.size());
    dy.head<3>() = W_v;
    dy.segment<3>(3) = jr_inv(theta) * B_w;
    dy.segment(6, n) = y.tail(n);
    dy.segment<3>(6 + n) = R * Vec3(a.head<3>() + B_w.cross(B_v));
    dy.tail(3 + n) = a.tail(3 + n);
    return dy;
  };
  const VecX k1 = f(y0, &a1);
  const VecX k2 = f(y0 + (0.5 * h) * k1, nullptr);
  const VecX k3 = f(y0 + (0.5 * h) * k2, nullptr);
  const VecX k4 = f(y0 + h * k3, nullptr);
  const VecX y = y0 + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  const VecX q_next =
      local_config(model, q, Vec3(y.head<3>()), Vec3(y.segment<3>(3)), VecX(y.segment(6, n)));
  v.head<3>() = rot_of(q_next).transpose() * Vec3(y.segment<3>(6 + n));
  v.tail(3 + n) = y.tail(3 + n);
  q = q_next;
}

}  // namespace pinuam
