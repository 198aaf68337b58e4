// The full plant (pinuam.sim.full_plant.FullPlant): rotors with first-order lag and
// limits, computed-torque servos on the floating-base model, ABA with the rotor (and
// wind) wrench on the base, the joints' stops and friction, semi-implicit Euler (W-frame
// linear velocity) or RK4 at the physics step h. FullPlant holds
// one run's settings, rows and state; FullPlantStep is the loop's part that steps it
// (its methods are the loop's, moved here unchanged: they read the controllers' model
// and Data and the IK's joint rates qd_).
#pragma once

#include "allocation.hpp"
#include "common.hpp"
#include "integrators.hpp"
#include "joint_stops.hpp"
#include "model.hpp"
#include "run.hpp"

#include <cmath>

// The full plant of one run (pinuam.sim.full_plant.FullPlant): rotors with first-order
// lag and limits, computed-torque servos on the floating-base model, ABA with the rotor
// (and wind) wrench on the base, semi-implicit Euler at the physics step h.
struct FullPlant {
  std::shared_ptr<Dynamics> dyn;  // the plant's bodies (read-only)
  std::unique_ptr<Data> data;     // this run's Data of dyn->model (made by prepare)
  bool touched = false;           // a step began: its state is read back
  int n_sub = 1;
  double h = 0;
  MatX A, demand_map;  // allocation matrix (6 x r) and its weighted pinv (r x 6)
  VecX lb, ub, alpha_up, alpha_down, vel_lim, eff_lim;
  double v_min = INFINITY, kp = 0, kd = 0;
  // the servos' friction feed-forward d qd_ref + f tanh(qd_ref / v_s) from the controllers'
  // URDF (JointServos.friction_feedforward; empty: off)
  VecX ff_damping, ff_friction;
  double ff_v_s = 0.01;
  Vec3 c_base = Vec3::Zero();
  py::object allocate = py::none();  // B_f_ctrl[2:] -> thrusts, for a saturated demand
  bool compiled_allocation = false;  // the saturated demand by `allocator` (allocation.hpp)
  pinuam::Allocator allocator;
  py::object wind = py::none();  // () -> W_f (3), one draw per physics step
  // the joints' stops and friction (joint_stops.hpp); rk4: else semi-implicit Euler
  pinuam::PassiveJoints passive;
  bool rk4 = false;
  std::unique_ptr<Model> model_aug;  // dyn->model with the implicit step's extra armature
  VecX arm0, tau_servo, tau_stop, tau_fric;
  pinuam::PassiveJoints::Torques pt;
  // rows (FullPlant._Rows), filled at row k-1 by step k
  CArray r_thrust, r_thrust_cmd, r_thrust_sp, r_tau, r_tau_cmd, r_rate_cmd, r_f_ext, r_a, r_quat,
      r_nu, r_f_applied, r_tau_servo, r_tau_stop, r_tau_fric;
  // state, read back into the Python plant after the run
  VecX thrust, q_ref, qd_cmd_prev, tau, tau_cmd, qd_raw, hold_sp, hold_qd, q_end, v_end;
  Vec6 B_f_ext = Vec6::Zero(), B_f_applied = Vec6::Zero(), hold_f = Vec6::Zero();
  int steps = 0;  // control steps run
  // the servos' floating-base model at the control rate (JointServos.floating_base_model)
  MatX M_eff, G_T;
  VecX h_m, tau_full;
  Vec6 h_b = Vec6::Zero();
  ForceVector fext;
  // servo_model's mass matrix M and h = nonLinearEffects at (q, v) of the control step
  // (work buffers, sized by their first step); when the plant's model is the
  // controllers' (no mismatch), its first physics step solves M a = tau - h (+ the base
  // wrench) with them instead of running ABA (FullPlantStep::forward)
  bool same_model = false;  // P.dyn->model == the controllers' model
  bool m_current = false;   // M_full, h_full are at this physics step's (q, v)
  MatX M_full, G, M_aug;
  VecX h_full, rhs;
  VecX w_qd_cmd, w_qdd_ref, w_demand, w_setpoint, w_q_ref;  // full_plant's per-step vectors
};

struct FullPlantStep {
  const Model& model_;
  Data& data_;       // the loop's Data of model_ (the servos' floating-base model)
  const VecX& qd_;   // the IK's joint rates of this step (n) [rad/s]
  CrbaStamp& crba_;  // data_'s CRBA of this step, if a controller ran one (CrbaStamp)
  int nq_, nv_, n_;

  FullPlantStep(const Model& model, Data& data, const VecX& qd, CrbaStamp& crba)
      : model_(model),
        data_(data),
        qd_(qd),
        crba_(crba),
        nq_(model.nq),
        nv_(model.nv),
        n_(model.nv - 6) {}

  void prepare_full(FullPlant& P, py::ssize_t rows) {
    if (!P.dyn || P.dyn->model.nq != nq_ || P.dyn->model.nv != nv_)
      throw std::invalid_argument("the full plant's model must have the controllers' nq and nv");
    const py::ssize_t nr = P.A.cols();
    if (P.A.rows() != 6 || P.demand_map.rows() != nr || P.demand_map.cols() != 6 ||
        P.lb.size() != nr || P.ub.size() != nr || P.alpha_up.size() != nr ||
        P.alpha_down.size() != nr || P.thrust.size() != nr)
      throw std::invalid_argument("rotor arrays of inconsistent sizes");
    if (P.vel_lim.size() != n_ || P.eff_lim.size() != n_ || P.q_ref.size() != n_ ||
        P.qd_cmd_prev.size() != n_)
      throw std::invalid_argument("joint arrays must have one entry per joint");
    if (P.n_sub < 1 || !(P.h > 0)) throw std::invalid_argument("n_sub >= 1 and h > 0");
    rows_of(P.r_thrust, rows, nr, "rotor_thrust");
    rows_of(P.r_thrust_cmd, rows, nr, "rotor_thrust_cmd");
    rows_of(P.r_thrust_sp, rows, nr, "rotor_thrust_setpoint");
    rows_of(P.r_tau, rows, n_, "joint_torque");
    rows_of(P.r_tau_cmd, rows, n_, "joint_torque_cmd");
    rows_of(P.r_rate_cmd, rows, n_, "joint_rate_cmd");
    rows_of(P.r_f_ext, rows, 6, "B_f_ext");
    rows_of(P.r_a, rows, nv_, "a");
    rows_of(P.r_quat, rows, 4, "quat");
    rows_of(P.r_nu, rows, 6, "nu");
    rows_of(P.r_f_applied, rows, 6, "B_f_applied");
    rows_of(P.r_tau_servo, rows, n_, "joint_servo_torque");
    rows_of(P.r_tau_stop, rows, n_, "joint_stop_torque");
    rows_of(P.r_tau_fric, rows, n_, "joint_friction_torque");
    if (P.ff_damping.size() != P.ff_friction.size() ||
        (P.ff_damping.size() != 0 && P.ff_damping.size() != n_) || !(P.ff_v_s > 0))
      throw std::invalid_argument("servo friction feed-forward: n entries (or none) and v_s > 0");
    if (!P.passive.sized(n_)) throw std::invalid_argument("joint stop arrays must have n entries");
    P.model_aug = std::make_unique<Model>(P.dyn->model);
    P.arm0 = P.dyn->model.armature;
    P.tau_servo = VecX::Zero(n_);
    P.tau_stop = VecX::Zero(n_);
    P.tau_fric = VecX::Zero(n_);
    P.fext.assign(P.dyn->model.njoints, pin::Force::Zero());
    P.data = std::make_unique<Data>(P.dyn->model);
    P.same_model = P.dyn->model == model_;
    P.m_current = false;
    P.touched = false;
    P.tau_full = VecX::Zero(nv_);
    P.tau = VecX::Zero(n_);
    P.tau_cmd = VecX::Zero(n_);
    P.qd_raw = VecX::Zero(n_);
    P.steps = 0;
  }

  // ---------------------------------------------------------------- the full plant
  // One control step of pinuam.sim.full_plant.FullPlant.step: allocation, then n_sub
  // physics steps of h. Advances r.q, r.v; returns the first physics step's base
  // acceleration.
  Vec6 full_plant(Run& r, int k) {
    FullPlant& P = *r.full;
    P.touched = true;
    P.qd_raw = qd_;             // the IK's command, before the speed limits
    VecX& qd_cmd = P.w_qd_cmd;  // the step's vectors in P's buffers (no allocation)
    qd_cmd = qd_;
    if (qd_.cwiseAbs().maxCoeff() > P.v_min) qd_cmd = qd_.cwiseMax(-P.vel_lim).cwiseMin(P.vel_lim);
    VecX& qdd_ref = P.w_qdd_ref;
    qdd_ref = (qd_cmd - P.qd_cmd_prev) / r.dt;
    P.qd_cmd_prev = qd_cmd;
    VecX& demand = P.w_demand;
    demand.noalias() = P.demand_map * r.f_ctrl;  // the pseudoinverse thrusts, unsaturated
    VecX& setpoint = P.w_setpoint;
    if ((demand.array() < P.lb.array()).any() || (demand.array() > P.ub.array()).any()) {
      if (P.compiled_allocation) {  // attitude before altitude (allocation.hpp)
        Vec6 w = Vec6::Zero();
        w.tail<4>() = r.f_ctrl.tail<4>();
        setpoint = P.allocator.allocate(w);
      } else {  // an allocator of the user's own, called back
        py::gil_scoped_acquire gil;
        setpoint = P.allocate(Eigen::Vector4d(r.f_ctrl.tail<4>())).cast<VecX>();
      }
    } else {
      setpoint = demand;
    }
    P.hold_f = r.f_ctrl;
    P.hold_sp = setpoint;
    P.hold_qd = qd_cmd;
    VecX& q = r.q;
    VecX& v = r.v;
    Vec6 a_first = Vec6::Zero();
    for (int s = 0; s < P.n_sub; ++s) {
      for (Eigen::Index i = 0; i < P.thrust.size(); ++i) {  // motor_step, held setpoint
        const double alpha = setpoint[i] > P.thrust[i] ? P.alpha_up[i] : P.alpha_down[i];
        P.thrust[i] = P.thrust[i] + alpha * (setpoint[i] - P.thrust[i]);
      }
      if (s == 0) servo_model(P, q, v);  // at the control rate, from the state k-1
      VecX& q_ref = P.w_q_ref;
      q_ref = P.q_ref + qd_cmd * (static_cast<double>(s) * P.h);
      const VecX a = physics(P, q, v, q_ref, qd_cmd, qdd_ref);
      if (s == 0) {
        P.m_current = false;  // the next physics steps are at other states
        record_row(P, k - 1, q, v, a, demand, setpoint);
        a_first = a.head<6>();
      }
      if (P.rk4)  // the servo torques and the wrench held, the passive torques per stage
        pinuam::rk4_step(
            P.dyn->model, q, v, P.h,
            [&](const VecX& qs, const VecX& vs) { return held_accel(P, qs, vs); }, a);
      else
        pinuam::euler_step(P.dyn->model, q, v, a, P.h);
    }
    P.q_ref = P.q_ref + qd_cmd * r.dt;
    P.q_end = q;
    P.v_end = v;
    P.steps = k;
    return a_first;
  }

  // JointServos.floating_base_model at (q, v), on the controllers' model.
  // Into P's buffers (no allocation after the first step); P.M_full, P.h_full kept.
  void servo_model(FullPlant& P, const VecX& q, const VecX& v) {
    // the generalized Jacobian's CRBA of this step, at the same arm angles (no sensor
    // noise): the same M and Ycrb (CrbaStamp)
    if (!(crba_.valid && crba_.arm == q.tail(n_)))
      pin::crba(model_, data_, q, pin::Convention::LOCAL);
    crba_.valid = false;
    P.M_full = data_.M.selfadjointView<Eigen::Upper>();
    const Mat6 Hinv = data_.Ycrb[1].inverse();
    P.h_full = pin::nonLinearEffects(model_, data_, q, v);
    const auto H_bm = P.M_full.topRightCorner(6, n_);
    P.G.noalias() = Hinv * H_bm;  // H_b^-1 H_bm
    P.M_eff = P.M_full.bottomRightCorner(n_, n_);
    P.M_eff.noalias() -= H_bm.transpose() * P.G;
    P.G_T = P.G.transpose();
    P.h_m = P.h_full.tail(n_);
    P.h_b = P.h_full.head<6>();
    P.m_current = P.same_model;
  }

  // FullPlant._physics: servo torques, rotor (and wind) wrench, ABA at (q, v).
  VecX physics(FullPlant& P, const VecX& q, const VecX& v, const VecX& q_ref, const VecX& qd_ref,
               const VecX& qdd_ref) {
    const Vec6 F_rotor = P.A * P.thrust;
    const VecX a_cmd = qdd_ref + P.kp * (q_ref - q.tail(n_)) + P.kd * (qd_ref - v.tail(n_));
    VecX tau = P.M_eff * a_cmd + P.h_m - P.G_T * (P.h_b - F_rotor);
    if (P.ff_damping.size() != 0)  // the friction the servos know, at the reference rate
      tau += (P.ff_damping.array() * qd_ref.array() +
              P.ff_friction.array() * (qd_ref.array() / P.ff_v_s).tanh())
                 .matrix();
    const VecX sat = tau.cwiseMax(-P.eff_lim).cwiseMin(P.eff_lim);
    if (!P.wind.is_none()) {
      const Mat3 R = Eigen::Quaterniond(q[6], q[3], q[4], q[5]).toRotationMatrix();
      Vec3 W_f;
      {
        py::gil_scoped_acquire gil;
        W_f = P.wind().cast<Vec3>();
      }
      const Vec3 B_f = R.transpose() * W_f;  // wind at the UAV CoG
      P.B_f_ext.head<3>() = B_f;
      P.B_f_ext.tail<3>() = P.c_base.cross(B_f);
      P.B_f_applied = F_rotor + P.B_f_ext;
    } else {
      P.B_f_applied = F_rotor;
    }
    P.fext[1] = pin::Force(P.B_f_applied);
    P.tau_servo = sat;
    P.tau_cmd = tau;
    return passive_aba(P, q, v);
  }

  // The stops' and friction's torques and ABA (joint_stops.hpp; FullPlant._physics).
  VecX passive_aba(FullPlant& P, const VecX& q, const VecX& v) {
    if (!P.m_current)
      return pinuam::passive_aba(P.passive, P.rk4, P.h, P.dyn->model, *P.model_aug, P.arm0, *P.data,
                                 q, v, P.tau_servo, P.tau_full, P.fext, P.pt, P.tau_fric,
                                 P.tau_stop, P.tau);
    auto fwd = [&](const Model&, const VecX& tau_full, const VecX& extra) {
      return forward(P, tau_full, extra);
    };
    return pinuam::passive_forward(fwd, P.passive, P.rk4, P.h, P.dyn->model, *P.model_aug, P.arm0,
                                   q, v, P.tau_servo, P.tau_full, P.pt, P.tau_fric, P.tau_stop,
                                   P.tau);
  }

  // The forward dynamics at servo_model's (q, v), the same as ABA's there (the plant's
  // model is the controllers'): (M + diag(0, extra)) a = tau_full - h + (B_f, 0), the
  // base wrench on the free flyer's LOCAL coordinates, by Cholesky (M is SPD).
  VecX forward(FullPlant& P, const VecX& tau_full, const VecX& extra) {
    P.M_aug = P.M_full;
    P.M_aug.diagonal().tail(n_) += extra;
    P.rhs = tau_full - P.h_full;
    P.rhs.head<6>() += P.fext[1].toVector();
    cholesky_solve(P.M_aug, P.rhs);
    return P.rhs;
  }

  // x <- A^-1 x for a small SPD A by Cholesky A = L L^T, L over A's lower triangle
  // (plain loops: Eigen's LLT costs more than the factorisation itself at this size).
  static void cholesky_solve(MatX& A, VecX& x) {
    const Eigen::Index n = A.rows();
    for (Eigen::Index j = 0; j < n; ++j) {
      double d = A(j, j);
      for (Eigen::Index k = 0; k < j; ++k) d -= A(j, k) * A(j, k);
      const double l = std::sqrt(d);
      A(j, j) = l;
      for (Eigen::Index i = j + 1; i < n; ++i) {
        double s = A(i, j);
        for (Eigen::Index k = 0; k < j; ++k) s -= A(i, k) * A(j, k);
        A(i, j) = s / l;
      }
    }
    for (Eigen::Index i = 0; i < n; ++i) {  // L y = x
      double s = x[i];
      for (Eigen::Index k = 0; k < i; ++k) s -= A(i, k) * x[k];
      x[i] = s / A(i, i);
    }
    for (Eigen::Index i = n - 1; i >= 0; --i) {  // L^T a = y
      double s = x[i];
      for (Eigen::Index k = i + 1; k < n; ++k) s -= A(k, i) * x[k];
      x[i] = s / A(i, i);
    }
  }

  // FullPlant._held_accel: an RK4 stage, the step's servo torques and wrench held.
  VecX held_accel(FullPlant& P, const VecX& q, const VecX& v) {
    return pinuam::held_accel(P.passive, P.dyn->model, *P.data, q, v, P.tau_servo, P.fext);
  }

  // FullPlant._record_row: row k, its state, the inputs applied from it, ABA's a.
  void record_row(FullPlant& P, int k, const VecX& q, const VecX& v, const VecX& a,
                  const VecX& demand, const VecX& setpoint) {
    auto put = [k](CArray& arr, const auto& x) {
      const py::ssize_t c = arr.shape(1);
      double* row = arr.mutable_data() + static_cast<size_t>(k) * c;
      for (py::ssize_t i = 0; i < c; ++i) row[i] = x[i];
    };
    put(P.r_thrust_cmd, demand);
    put(P.r_thrust_sp, setpoint);
    put(P.r_thrust, P.thrust);
    put(P.r_tau, P.tau);
    put(P.r_tau_cmd, P.tau_cmd);
    put(P.r_rate_cmd, P.qd_raw);
    put(P.r_f_ext, P.B_f_ext);
    put(P.r_a, a);
    put(P.r_quat, q.segment<4>(3));
    put(P.r_nu, v.head<6>());
    put(P.r_f_applied, P.B_f_applied);
    put(P.r_tau_servo, P.tau_servo);
    put(P.r_tau_stop, P.tau_stop);
    put(P.r_tau_fric, P.tau_fric);
  }
};
