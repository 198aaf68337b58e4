// The arm joints' passive torques of the full plant: URDF stops, damping and Coulomb
// friction (pinuam.actuation.joint_stops.PassiveJoints, whose docstring derives them).
//
//   stops:    past lower, p = lower - q > 0:  tau = max(0, k p - d qd)
//             past upper, p = q - upper > 0:  tau = -max(0, k p + d qd)
//             k = m w^2, d = 2 m w, w = 1/(2h) (MuJoCo's soft-constraint solref with
//             dampratio 1, timeconst 2h); m the joint's free-base effective inertia
//   friction: tau = -damping qd - friction tanh(qd / v_s)  (regularised Coulomb)
//
// torques() also returns C = -dtau/dqd and K = -dtau/dq, with which the semi-implicit
// Euler step treats these torques implicitly (linearised backward Euler: an extra
// armature C h + K h^2 in ABA).
#pragma once

#include "common.hpp"

#include <cmath>

#include <pinocchio/algorithm/aba.hpp>

namespace pinuam {

struct PassiveJoints {
  VecX lower, upper, k_stop, d_stop, damping, friction;
  double v_s = 0.01;

  struct Torques {
    VecX tau_f, tau_s, c_f, c_s, k_s;
  };

  // The formulas of PassiveJoints.torques (its oracle in the tests).
  void torques(const VecX& q, const VecX& qd, Torques& out) const {
    const Eigen::Index n = q.size();
    out.tau_f.resize(n);
    out.tau_s.resize(n);
    out.c_f.resize(n);
    out.c_s.resize(n);
    out.k_s.resize(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const double th = std::tanh(qd[i] / v_s);
      out.tau_f[i] = -damping[i] * qd[i] - friction[i] * th;
      out.c_f[i] = damping[i] + friction[i] * (1.0 - th * th) / v_s;
      const double p_lo = lower[i] - q[i];
      const double p_up = q[i] - upper[i];
      // only past a stop (as in Python, where an unlimited joint's 1.8e308 would overflow)
      const double f_lo = k_stop[i] * (p_lo > 0 ? p_lo : 0.0) - d_stop[i] * qd[i];
      const double f_up = k_stop[i] * (p_up > 0 ? p_up : 0.0) + d_stop[i] * qd[i];
      const bool on_lo = p_lo > 0 && f_lo > 0;
      const bool on_up = p_up > 0 && f_up > 0;
      out.tau_s[i] = (on_lo ? f_lo : 0.0) - (on_up ? f_up : 0.0);
      out.c_s[i] = (on_lo || on_up) ? d_stop[i] : 0.0;
      out.k_s[i] = (on_lo || on_up) ? k_stop[i] : 0.0;
    }
  }

  bool sized(Eigen::Index n) const {
    return lower.size() == n && upper.size() == n && k_stop.size() == n && d_stop.size() == n &&
           damping.size() == n && friction.size() == n && v_s > 0;
  }
};

// ABA with the passive torques on top of the servos' tau_servo (FullPlant._physics):
// rk4, explicit (the stages evaluate them again); else the semi-implicit Euler's implicit,
// linearised form, an extra armature C h + K h^2 on model_aug, a step whose stop torque
// would pull taken again without that stop. tau_fric, tau_stop, tau: what acted.
// forward(m, tau_full, extra) is the forward dynamics at (q, v) with the joint torques
// tau_full (and the step's external wrench) on the model m, whose armature is model's plus extra on
// the arm joints (n): pinocchio::aba on m (passive_aba), or a solve with the mass matrix
// already at hand (FullPlantStep::forward).
template <class ModelT, class Forward>
VecX passive_forward(Forward&& forward, const PassiveJoints& pj, bool rk4, double h,
                     const ModelT& model, ModelT& model_aug, const VecX& arm0, const VecX& q,
                     const VecX& v, const VecX& tau_servo, VecX& tau_full,
                     PassiveJoints::Torques& t, VecX& tau_fric, VecX& tau_stop, VecX& tau) {
  const Eigen::Index n = tau_servo.size();
  pj.torques(q.tail(n), v.tail(n), t);
  if (rk4) {
    tau_full.tail(n) = tau_servo + t.tau_f + t.tau_s;
    tau = tau_full.tail(n);
    tau_fric = t.tau_f;
    tau_stop = t.tau_s;
    return forward(model, tau_full, VecX::Zero(n));
  }
  const VecX arm_f = h * t.c_f;
  VecX arm_s = h * t.c_s + (h * h) * t.k_s;
  const VecX push = t.tau_s.array().sign();  // +1 at a lower stop, -1 at an upper one
  VecX tau_s = t.tau_s - (h * t.k_s).cwiseProduct(v.tail(n));
  model_aug.armature.tail(n) = arm0.tail(n) + arm_f + arm_s;
  tau_full.tail(n) = tau_servo + t.tau_f + tau_s;
  VecX a = forward(model_aug, tau_full, arm_f + arm_s);
  VecX acted = tau_s - arm_s.cwiseProduct(a.tail(n));
  bool release = false;  // a stop that would pull: the joint leaves it in this step
  for (Eigen::Index i = 0; i < n; ++i)
    if (acted[i] * push[i] < 0) {
      release = true;
      tau_s[i] = 0.0;
      arm_s[i] = 0.0;
    }
  if (release) {  // this step without those stops (unilateral: they only push)
    model_aug.armature.tail(n) = arm0.tail(n) + arm_f + arm_s;
    tau_full.tail(n) = tau_servo + t.tau_f + tau_s;
    a = forward(model_aug, tau_full, arm_f + arm_s);
    acted = tau_s - arm_s.cwiseProduct(a.tail(n));
  }
  tau_fric = t.tau_f - arm_f.cwiseProduct(a.tail(n));
  tau_stop = acted;
  tau = tau_servo + tau_fric + tau_stop;
  return a;
}

// passive_forward with ABA on the model it is given.
template <class ModelT, class DataT, class ForceVec>
VecX passive_aba(const PassiveJoints& pj, bool rk4, double h, const ModelT& model,
                 ModelT& model_aug, const VecX& arm0, DataT& data, const VecX& q, const VecX& v,
                 const VecX& tau_servo, VecX& tau_full, const ForceVec& fext,
                 PassiveJoints::Torques& t, VecX& tau_fric, VecX& tau_stop, VecX& tau) {
  auto aba = [&](const ModelT& m, const VecX& tf, const VecX&) {
    return VecX(pinocchio::aba(m, data, q, v, tf, fext));
  };
  return passive_forward(aba, pj, rk4, h, model, model_aug, arm0, q, v, tau_servo, tau_full, t,
                         tau_fric, tau_stop, tau);
}

// ABA at (q, v) with the held servo torques and wrench and the passive torques there
// (an RK4 stage: FullPlant._held_accel).
template <class ModelT, class DataT, class ForceVec>
VecX held_accel(const PassiveJoints& pj, const ModelT& model, DataT& data, const VecX& q,
                const VecX& v, const VecX& tau_servo, const ForceVec& fext) {
  const Eigen::Index n = tau_servo.size();
  PassiveJoints::Torques t;
  pj.torques(q.tail(n), v.tail(n), t);
  VecX tau_full = VecX::Zero(model.nv);
  tau_full.tail(n) = tau_servo + t.tau_f + t.tau_s;
  return pinocchio::aba(model, data, q, v, tau_full, fext);
}

}  // namespace pinuam
