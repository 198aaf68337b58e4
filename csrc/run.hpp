// One run of the compiled loop: its inputs, the settings of its per-run parts (the UAV
// controller, the stop thresholds, the Python parts called back), its working state and
// its output rows (pinuam.sim.recorder.Recorder), kept alive by the py::array handles
// while the loop runs without the GIL.
#pragma once

#include "common.hpp"
#include "uav.hpp"

using pinuam::Geometric;
using pinuam::HoverPid;
using pinuam::Pid;

struct FullPlant;  // csrc/full_plant.hpp

// The per-run state and its output rows (pinuam.sim.recorder.Recorder), kept alive by
// the py::array handles while the loop runs without the GIL.
struct Run {
  // inputs: q0 (nq), desired EE velocity / position per row (N+1, 3) in W
  CArray Q, V, A, F, EE, PG, W_v_des, W_p_des;
  CArray TAU;  // the paper plant's joint torques (N+1, n), or empty
  int n_steps = 0;
  int k = 0;  // the last step taken (0 at begin)
  int end_reason = END;
  double dt = 0;
  // the UAV controller (csrc/uav.hpp): the hover PID, or the SE(3) controller when se3
  HoverPid pid;
  bool se3 = false;
  Geometric geometric;
  // stop thresholds (pinuam.sim.step.StopChecks)
  double cos_tilt = -1, max_joint_speed = INFINITY, max_ee_error = INFINITY,
         max_uav_translation = INFINITY;
  double x0 = 0, y0 = 0;
  // result
  int reason = RUNNING;
  int last = 0;
  // working state
  VecX q, v, qd_prev, q_dyn, a, f_ctrl;
  double *pQ = nullptr, *pV = nullptr, *pA = nullptr, *pF = nullptr, *pEE = nullptr, *pPG = nullptr,
         *pTAU = nullptr;
  const double *pVd = nullptr, *pPd = nullptr;
  // the full plant (None: the paper's plant) and the sensor-noise callback
  std::shared_ptr<FullPlant> full;
  py::object observe = py::none();  // (q, v) -> (q_obs, v_obs)
  // Python parts called back at each step k (None: the compiled part runs). They read
  // the step's kinematics through Loop.views() (read-only arrays over the loop's own
  // buffers, filled before each call):
  py::object ik = py::none();         // k -> qd (n): a Python IKController
  py::object objective = py::none();  // k -> k0 dw/dq (n): a Python Objective (null space)
  py::object uav = py::none();        // k -> (U1, tau_x, tau_y, tau_z): a Python UAVController
  // the generalized Jacobian's previous step (its "previous-step" drift)
  bool gj_have_prev = false;
  Vec6 gj_nu_prev = Vec6::Zero();
  VecX gj_qd_prev;
};
