// The compiled loop of Section 3.2 (pinuam.sim.loop._loop): it owns time and composes
// the parts, each in its own header with its own buffers (allocated once, never in the
// step): the body kinematics (kinematics.hpp), eq. 17 (eq17.hpp), the UAV controller
// (uav.hpp), the IK controllers (ik.hpp) and their objective (objectives.hpp), the paper
// plant (paper_plant.hpp) or the full plant (full_plant.hpp), the stop checks and the
// recorder (recorder.hpp). A part that is a Python object is called back once per step,
// with the GIL held only around the call.
//
// Frames: B_ quantities are in the UAV body frame; Pinocchio's free-flyer velocity
// v[0:6] is the LOCAL base twist (in B). Body-frame kinematics are evaluated at a
// configuration whose base sits at the identity, so Pinocchio's world frame is B.
// SI units throughout.
#pragma once

#include "common.hpp"
#include "eq17.hpp"
#include "full_plant.hpp"
#include "ik.hpp"
#include "kinematics.hpp"
#include "model.hpp"
#include "objectives.hpp"
#include "paper_plant.hpp"
#include "recorder.hpp"
#include "run.hpp"
#include "uav.hpp"

class Loop {
 public:
  Loop(const std::vector<std::string>& kinds, const std::vector<int>& parents,
       const std::vector<Eigen::Matrix4d>& placements, const std::vector<Vec3>& axes,
       const std::vector<double>& masses, const std::vector<Vec3>& levers,
       const std::vector<Mat3>& inertias, const Vec3& gravity, int ee_parent,
       const Eigen::Matrix4d& ee_placement, const VecX& armature, int arm_root, const Vec3& c_base,
       const std::vector<int>& task_rows, int controller, double k0,
       const std::vector<int>& cog_axes, bool finite_difference, double epsilon, int eq17,
       double ee_gain, double singular_tol)
      : model_(ModelBuilder::build(kinds, parents, placements, axes, masses, levers, inertias,
                                   gravity, ee_parent, ee_placement, armature, fid_)),
        data_(model_),
        kin_(model_, data_, fid_, arm_root, c_base),
        eq17_{eq17, ee_gain},
        ik_(static_cast<int>(task_rows.size()), model_.nv - 6, singular_tol),
        gj_(model_, data_, fid_, crba_),
        cog_(model_, arm_root, c_base, cog_axes, finite_difference, epsilon, k0),
        paper_(model_, data_),
        full_(model_, data_, ik_.qd_, crba_),
        rows_(task_rows),
        nullspace_(controller == 1),
        k0_(k0) {
    if (model_.nq != model_.nv + 1) throw std::invalid_argument("the arm must have 1-DoF joints");
    if (controller != 0 && controller != 1) throw std::invalid_argument("controller: 0 or 1");
    if (eq17 < 0 || eq17 > 3) throw std::invalid_argument("eq17: 0..3");
    for (int r : rows_)
      if (r < 0 || r > 2) throw std::invalid_argument("task rows must be in 0..2");
    nq_ = model_.nq;
    nv_ = model_.nv;
    n_ = nv_ - 6;
    m_ = static_cast<int>(rows_.size());
    // allocated once: Loop.views() hands Python arrays over these buffers, so they must
    // never be reallocated (every later assignment keeps their size)
    q_obs_ = pin::neutral(model_);
    v_obs_ = VecX::Zero(nv_);
    R_ = Mat3::Identity();
    bve_ = Vec3::Zero();
    f_view_ = Vec6::Zero();
  }

  // The IK is the generalized Jacobian (GeneralizedJacobian): its drift model (0 control,
  // 1 previous step, 2 momentum), its second-order midpoint Jacobians, the step dt, and
  // whether a secondary objective acts in its null space (k0 > 0).
  void set_generalized(int drift, bool second_order, double dt, bool with_objective) {
    gj_.configure(drift, second_order, dt);
    nullspace_ = with_objective;
  }

  // A term c dw/dq of the compiled objective (ObjectiveSum, csrc/objectives.hpp), which
  // then replaces the CoG objective of the constructor: kind 0 CogOffset (axes, fd, eps),
  // 1 JointLimitDistance (c, q_mid: n each), 2 Manipulability (analytic).
  void add_objective(int kind, double weight, const std::vector<int>& axes, bool fd, double eps,
                     const VecX& c, const VecX& q_mid) {
    const size_t index = kind == ObjectiveSum::COG            ? objectives_.cogs.size()
                         : kind == ObjectiveSum::JOINT_LIMITS ? objectives_.limits.size()
                                                              : objectives_.manips.size();
    if (kind == ObjectiveSum::COG) {
      objectives_.cogs.emplace_back(model_, static_cast<int>(kin_.root), kin_.c_base, axes, fd, eps,
                                    1.0);
    } else if (kind == ObjectiveSum::JOINT_LIMITS) {
      if (c.size() != n_ || q_mid.size() != n_)
        throw std::invalid_argument("joint-limit weights and midpoints: one per joint");
      objectives_.limits.push_back(JointLimitDistance{c, q_mid});
    } else if (kind == ObjectiveSum::MANIPULABILITY) {
      objectives_.manips.emplace_back(rows_, n_);
    } else {
      throw std::invalid_argument("objective kind: 0..2");
    }
    objectives_.terms.push_back({weight, kind, index});
    objectives_.g = VecX::Zero(n_);
  }

  // The compiled objective's gradient dw/dq (n) at q (its arm angles), for the tests'
  // oracle (the Python objective's gradient).
  VecX objective_gradient(const VecX& q) {
    if (!objectives_.active()) throw std::invalid_argument("no compiled objective was added");
    if (q.size() != nq_) throw std::invalid_argument("q must have nq entries");
    VecX g = VecX::Zero(n_);
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      kin_.update(q);
      objectives_.scaled_gradient(q, kin_, 1.0, g);
    }
    return g;
  }

  // The generalized Jacobian's task (J*, v*) at (q, v) with the control wrench f and the
  // eq. 17 velocity B_v_e, for the tests' oracle (GeneralizedJacobian.task).
  py::tuple generalized(const VecX& q, const VecX& v, const Vec6& f, const Vec3& B_v_e) {
    if (!gj_.on) throw std::invalid_argument("this loop's IK is not the generalized Jacobian");
    if (q.size() != nq_ || v.size() != nv_) throw std::invalid_argument("q (nq) and v (nv)");
    MatX J;
    VecX b;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      q_obs_ = q;
      v_obs_ = v;
      kin_.update(q);
      gj_.f_gj_ = f;
      gj_.task(B_v_e, q, v_obs_, kin_, rows_, nullptr, ik_);
      J = ik_.Jt_;
      b = ik_.b_.head(m_);
    }
    return py::make_tuple(J, b);
  }

  // Read-only numpy views of the buffers a Python part reads at each step (they keep
  // this Loop alive): q, v (the observed state k-1), W_R_B, B_r_EE, B_J_full (6 x nv),
  // B_p_G, B_J_G (3 x nv, the arm's columns from 6), B_v_e (eq. 17, 3), B_f_ctrl (6).
  py::dict views(py::object self) {
    auto view = [&self](double* data, py::ssize_t rows, py::ssize_t cols) {
      py::array_t<double> a;
      if (cols < 0) {
        a = py::array_t<double>({rows}, {static_cast<py::ssize_t>(sizeof(double))}, data, self);
      } else {  // Eigen's column-major layout
        const auto e = static_cast<py::ssize_t>(sizeof(double));
        a = py::array_t<double>({rows, cols}, {e, e * rows}, data, self);
      }
      a.attr("setflags")(py::arg("write") = false);
      return a;
    };
    py::dict d;
    d["q"] = view(q_obs_.data(), nq_, -1);
    d["v"] = view(v_obs_.data(), nv_, -1);
    d["W_R_B"] = view(R_.data(), 3, 3);
    d["B_r_EE"] = view(kin_.B_r_EE.data(), 3, -1);
    d["B_J_full"] = view(kin_.B_J.data(), 6, nv_);
    d["B_p_G"] = view(kin_.B_p_G.data(), 3, -1);
    d["B_J_G"] = view(kin_.B_J_G.data(), 3, nv_);
    d["B_v_e"] = view(bve_.data(), 3, -1);
    d["B_f_ctrl"] = view(f_view_.data(), 6, -1);
    return d;
  }

  int nq() const { return nq_; }
  int nv() const { return nv_; }

  // Body-frame kinematics of a joint configuration (for the tests and the self-check):
  // (B_r_EE, B_J_full, B_p_G, B_J_G, H (crba at q), rnea(q, v, a)).
  py::tuple evaluate(const VecX& q, const VecX& v, const VecX& a) {
    Vec3 ee, pG;
    MatX J, JG, M;
    VecX tau;
    {
      py::gil_scoped_release release;  // the lock is never waited for with the GIL held
      std::lock_guard<std::mutex> lock(mutex_);
      kin_.update(q);
      Data d(model_);
      pin::crba(model_, d, q, pin::Convention::LOCAL);
      M = d.M.selfadjointView<Eigen::Upper>();
      tau = pin::rnea(model_, d, q, v, a);
      ee = kin_.B_r_EE;
      pG = kin_.B_p_G;
      J = kin_.B_J;
      JG = kin_.B_J_G.rightCols(n_);
    }
    return py::make_tuple(ee, J, pG, JG, M, tau);
  }

  // The Python class whose exceptions stop a run (pinuam.errors.StopSimulation), for the
  // plant's callbacks: the Python loop turns them into a stop reason, so must this one.
  void set_stop_class(py::object cls) { stop_class_ = std::move(cls); }

  // Start every run of the batch at its row 0 (binds its rows, clears its state).
  void begin(std::vector<Run*>& runs) {
    for (Run* r : runs) prepare(*r);
  }

  // Advance every run of the batch by up to `n` steps (to its end at most) in lockstep,
  // `block` steps at a time (runs advance together block by block; within a block one
  // run's state stays in cache); a run that stops drops out. A run resumes where the
  // previous call left it (Run.k), so begin + advance(n) + advance(m) is the same run as
  // begin + advance(n + m).
  void advance(std::vector<Run*>& runs, long long n, int block) {
    if (block < 1) throw std::invalid_argument("block must be >= 1");
    if (n < 0) throw std::invalid_argument("the number of steps must be >= 0");
    py::gil_scoped_release release;
    // one thread at a time: the Loop's Data and work arrays are shared by its runs
    // (taken without the GIL, so a thread waiting here never blocks one that needs it)
    std::lock_guard<std::mutex> lock(mutex_);
    interrupt_ = false;
    std::vector<Run*> active;
    std::vector<int> until;
    for (Run* r : runs) {
      if (r->pQ == nullptr) throw std::invalid_argument("advance() of a run not begun");
      if (r->reason != RUNNING) continue;
      active.push_back(r);
      until.push_back(static_cast<int>(std::min<long long>(r->n_steps, r->k + n)));
    }
    while (!active.empty()) {
      size_t keep = 0;
      for (size_t i = 0; i < active.size(); ++i) {
        Run& r = *active[i];
        const int k_end = std::min(r.k + block, until[i]);
        bool running = true;
        while (running && r.k < k_end) {
          running = step(r, r.k + 1) == RUNNING;
          if (running) ++r.k;
        }
        if (running && r.k == r.n_steps) {
          recorder::finish(r, nq_);  // reached its last step
          running = false;
        }
        if (running && r.k < until[i]) {
          active[keep] = active[i];
          until[keep++] = until[i];
        }
      }
      active.resize(keep);
      until.resize(keep);
      if (!active.empty() && (interrupt_ || interrupted())) {
        for (Run* r : active) recorder::stop(*r, INTERRUPTED, r->k);
        active.clear();
      }
    }
  }

  // Run every run of the batch from its row 0 to its end or its stop.
  void run_batch(std::vector<Run*>& runs, int block) {
    begin(runs);
    advance(runs, std::numeric_limits<long long>::max(), block);
  }

 private:
  // Bind a run's rows and clear its state (and its full plant's).
  void prepare(Run& r) {
    recorder::bind_rows(r, nq_, nv_, n_);
    if (r.full) full_.prepare_full(*r.full, r.n_steps + 1);
  }

  int stop(Run& r, int reason, int last) { return recorder::stop(r, reason, last); }

  // One step k of Section 3.2 (pinuam.sim.loop._loop).
  int step(Run& r, int k) {
    k_ = k;
    crba_.valid = false;         // only this step's CRBA is reused (CrbaStamp)
    if (!r.observe.is_none()) {  // what the controllers see: the state with sensor noise
      py::gil_scoped_acquire gil;
      py::tuple obs = r.observe(r.q, r.v);
      const VecX qo = obs[0].cast<VecX>(), vo = obs[1].cast<VecX>();
      if (qo.size() != nq_ || vo.size() != nv_)
        throw std::invalid_argument("the plant's observe() must return q (nq) and v (nv)");
      q_obs_ = qo;  // copies into the buffers Loop.views() points at
      v_obs_ = vo;
    } else {
      q_obs_ = r.q;
      v_obs_ = r.v;
    }
    const VecX& q = q_obs_;
    const VecX& v = v_obs_;
    kin_.update(q);  // kinematics of the state k-1, in B
    // pin.XYZQUATToSE3(q[:7]).rotation: Eigen's quaternion (w, x, y, z) to matrix
    const Mat3 R = Eigen::Quaterniond(q[6], q[3], q[4], q[5]).toRotationMatrix();
    recorder::record_kinematics(r, k, kin_.B_r_EE, kin_.B_p_G);
    const int checked = recorder::before_step(r, k, q, R, kin_.B_r_EE);
    if (checked != RUNNING) return checked;
    const Vec3 B_v_e = eq17_(r.pVd + static_cast<size_t>(k) * 3,  // step 2
                             r.pPd + static_cast<size_t>(k - 1) * 3, R, q, v, kin_);
    if (r.ik.is_none() && r.objective.is_none() && r.uav.is_none()) {
      hover(r, q, v, R);  // step 4 -> f_ctrl[2:]
      gj_.f_gj_ = r.f_ctrl;
      if (!ik(B_v_e, q, &r)) return stop(r, SINGULAR, k - 1);  // steps 1 and 3 -> qd_
    } else {  // a Python part among them: its StopSimulation is a stop reason
      R_ = R;
      bve_ = B_v_e;
      try {
        const int code = mixed_control(r, k, B_v_e, q, v, R);
        if (code != RUNNING) return stop(r, code, k - 1);
      } catch (py::error_already_set& e) {
        const int code = callback_stop(e);
        if (code < 0) throw;
        return stop(r, code, k - 1);
      }
    }
    Vec6 a_b;  // step 5
    if (r.full) {
      if (!r.f_ctrl.allFinite()) return stop(r, DIVERGED, k - 1);
      try {
        a_b = full_.full_plant(r, k);
      } catch (py::error_already_set& e) {  // a callback (wind, allocation) raised
        const int code = callback_stop(e);
        if (code < 0) throw;
        return stop(r, code, k - 1);
      }
    } else {
      a_b = paper_.step(r, k, ik_.qd_);
    }
    recorder::record_state(r, k, nq_, nv_, a_b);
    return recorder::after_step(r, k, ik_.qd_);
  }

  // Steps 4, 1 and 3 when a Python part is among the UAV controller, the IK controller
  // and the objective: each compiled part runs in C++, each Python one is called back
  // with the GIL held only around its call. RUNNING, or SINGULAR from the compiled IK.
  int mixed_control(Run& r, int k, const Vec3& B_v_e, const VecX& q, const VecX& v, const Mat3& R) {
    if (r.uav.is_none()) {
      hover(r, q, v, R);
    } else {
      py::gil_scoped_acquire gil;
      const VecX u = r.uav(k).cast<VecX>();
      if (u.size() != 4)
        throw std::invalid_argument("a UAV controller's command must have 4 entries");
      r.f_ctrl.tail<4>() = u;
    }
    if (r.ik.is_none()) {
      f_view_ = r.f_ctrl;
      gj_.f_gj_ = r.f_ctrl;
      return ik(B_v_e, q, &r) ? RUNNING : SINGULAR;
    }
    f_view_ = r.f_ctrl;
    py::gil_scoped_acquire gil;
    const VecX qd = r.ik(k).cast<VecX>();
    if (qd.size() != n_)
      throw std::invalid_argument("an IK controller's joint_velocity must have one rate per joint");
    ik_.qd_ = qd;
    return RUNNING;
  }

  // A Ctrl-C pending (checked between blocks, in the main thread: Python runs its signal
  // handlers there only). The KeyboardInterrupt is taken: the runs stop "interrupted"
  // and Python raises pinuam.errors.RunInterrupted with their rows. Any other error a
  // signal handler raised goes on to the caller.
  bool interrupted() {
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() == 0) return false;
    if (!PyErr_ExceptionMatches(PyExc_KeyboardInterrupt)) throw py::error_already_set();
    PyErr_Clear();
    return true;
  }

  // The stop code of a StopSimulation raised in a callback, or -1 for any other error.
  int callback_stop(py::error_already_set& e) {
    py::gil_scoped_acquire gil;
    if (e.matches(PyExc_KeyboardInterrupt)) {  // Ctrl-C inside a callback: the batch stops
      interrupt_ = true;
      return INTERRUPTED;
    }
    if (stop_class_.is_none() || !e.matches(stop_class_)) return -1;
    const std::string reason = py::str(e.value().attr("reason"));
    for (int code = 1; code <= JOINT_LIMIT; ++code)
      if (reason == REASON_NAMES[code]) return code;
    return -1;
  }
  // Step 4: the compiled UAV controller (csrc/uav.hpp) -> f_ctrl[2:].
  void hover(Run& r, const VecX& q, const VecX& v, const Mat3& R) const {
    r.f_ctrl.tail<4>() = r.se3 ? r.geometric.command(q, v, R) : r.pid.command(q, v, R, r.dt);
  }

  // qd0 = k0 (dw/dq)^T of eq. 11 (CogOffset.scaled_gradient, or a Python objective's
  // scaled_gradient called back), into the IK's qd0_.
  void secondary(const VecX& q, const Run* r) {
    if (r != nullptr && !r->objective.is_none()) {
      py::gil_scoped_acquire gil;
      const VecX g = r->objective(k_).cast<VecX>();
      if (g.size() != n_)
        throw std::invalid_argument("an objective's gradient must have one entry per joint");
      ik_.qd0_ = g;
      return;
    }
    if (objectives_.active())
      objectives_.scaled_gradient(q, kin_, k0_, ik_.qd0_);
    else
      cog_.scaled_gradient(q, kin_, ik_.qd0_);
  }

  // Steps 1 and 3: the task (the EE Jacobian's, or the generalized Jacobian's), the
  // objective's qd0 in the null space, eq. 9 / eq. 10 into the IK's qd_. False when
  // J J^T is singular.
  bool ik(const Vec3& B_v_e, const VecX& q, Run* r = nullptr) {
    if (gj_.on)  // the base-aware task (J*, v*) of the generalized Jacobian
      gj_.task(B_v_e, q, v_obs_, kin_, rows_, r, ik_);
    else
      ik_.plain_task(kin_, rows_, B_v_e);
    if (nullspace_) secondary(q, r);
    return ik_.solve(nullspace_);
  }

  Model model_;
  pin::FrameIndex fid_;  // set by ModelBuilder::build in the initializer of model_
  Data data_;            // the loop's Data of model_, shared by the parts in turn
  CrbaStamp crba_;       // the arm angles of data_'s last CRBA (GeneralizedTask's)
  BodyKinematics kin_;
  Eq17Part eq17_;
  MinNorm ik_;
  GeneralizedTask gj_;
  CogOffset cog_;
  ObjectiveSum objectives_;  // the compiled objective added by add_objective, if any
  PaperPlant paper_;
  FullPlantStep full_;
  std::mutex mutex_;
  py::object stop_class_ = py::none();
  std::vector<int> rows_;
  bool nullspace_;
  double k0_;  // eq. 11's gain
  int nq_ = 0, nv_ = 0, n_ = 0, m_ = 0;
  int k_ = 0;               // the step being taken (for the callbacks)
  bool interrupt_ = false;  // a callback met Ctrl-C: the batch stops after this block
  VecX q_obs_, v_obs_;      // the observed state k-1 (Loop.views())
  Mat3 R_;
  Vec3 bve_;
  Vec6 f_view_;
};
