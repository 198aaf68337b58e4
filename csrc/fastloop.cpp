// pinuam._fastloop: the Section 3.2 loop with the paper's plant, compiled.
//
// This is the compiled twin of pinuam/sim/loop.py::_loop driven by
// pinuam.sim.plant.PaperPlant, pinuam.kinematics.BodyKinematics.updater,
// pinuam.control.ik (eq. 9-11), pinuam.control.objectives.CogOffset (eq. 13-15),
// pinuam.sim.step (eq. 17, stop checks) and pinuam.control.uav.HoverController
// (eq. 4-5). The Python loop is the reference: every formula below names the Python
// function it mirrors, in the same order of floating-point operations wherever the
// Python code works on floats, so that the two agree to ~1e-15 per step (tests hold
// them to 1e-12 over whole runs).
//
// Frames: B_ quantities are in the UAV body frame; Pinocchio's free-flyer velocity
// v[0:6] is the LOCAL base twist (in B). Body-frame kinematics are evaluated at a
// configuration whose base sits at the identity, so Pinocchio's world frame is B.
// SI units throughout.
//
// The Pinocchio model is rebuilt here from its joints, inertias and EE frame
// (pinuam/sim/fast.py exports them), header-only: no Pinocchio library is linked,
// so the extension depends on the pip Pinocchio's headers only at build time.

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <mutex>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>

namespace py = pybind11;
namespace pin = pinocchio;

// The joint types pinuam's arms use (the compiled model refuses any other), plus the
// mimic joint Pinocchio 4's model code requires: 10 types instead of Pinocchio's 25, so
// every algorithm is instantiated for fewer types. Measured on the 2-core machine: 73 s
// and 2.8 GB peak for the compile, against about 180 s and 7-9 GB with the default.
template <typename Scalar, int Options>
struct UamJointCollectionTpl {
  typedef pin::JointModelFreeFlyerTpl<Scalar, Options> JointModelFreeFlyer;
  typedef pin::JointModelRevoluteTpl<Scalar, Options, 0> JointModelRX;
  typedef pin::JointModelRevoluteTpl<Scalar, Options, 1> JointModelRY;
  typedef pin::JointModelRevoluteTpl<Scalar, Options, 2> JointModelRZ;
  typedef pin::JointModelRevoluteUnalignedTpl<Scalar, Options> JointModelRevoluteUnaligned;
  typedef pin::JointModelPrismaticTpl<Scalar, Options, 0> JointModelPX;
  typedef pin::JointModelPrismaticTpl<Scalar, Options, 1> JointModelPY;
  typedef pin::JointModelPrismaticTpl<Scalar, Options, 2> JointModelPZ;
  typedef pin::JointModelPrismaticUnalignedTpl<Scalar, Options> JointModelPrismaticUnaligned;
  typedef boost::variant<JointModelRX, JointModelRY, JointModelRZ, JointModelFreeFlyer,
                         JointModelRevoluteUnaligned, JointModelPX, JointModelPY, JointModelPZ,
                         JointModelPrismaticUnaligned,
                         boost::recursive_wrapper<
                             pin::JointModelMimicTpl<Scalar, Options, UamJointCollectionTpl>>>
      JointModelVariant;
  typedef boost::variant<
      pin::JointDataRevoluteTpl<Scalar, Options, 0>, pin::JointDataRevoluteTpl<Scalar, Options, 1>,
      pin::JointDataRevoluteTpl<Scalar, Options, 2>, pin::JointDataFreeFlyerTpl<Scalar, Options>,
      pin::JointDataRevoluteUnalignedTpl<Scalar, Options>,
      pin::JointDataPrismaticTpl<Scalar, Options, 0>, pin::JointDataPrismaticTpl<Scalar, Options, 1>,
      pin::JointDataPrismaticTpl<Scalar, Options, 2>,
      pin::JointDataPrismaticUnalignedTpl<Scalar, Options>,
      boost::recursive_wrapper<pin::JointDataMimicTpl<Scalar, Options, UamJointCollectionTpl>>>
      JointDataVariant;
};

using Model = pin::ModelTpl<double, 0, UamJointCollectionTpl>;
using Data = pin::DataTpl<double, 0, UamJointCollectionTpl>;
using VecX = Eigen::VectorXd;
using MatX = Eigen::MatrixXd;
using Mat3X = Eigen::Matrix<double, 3, Eigen::Dynamic>;
using Mat6X = Eigen::Matrix<double, 6, Eigen::Dynamic>;
using Vec3 = Eigen::Vector3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat3 = Eigen::Matrix3d;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using CArray = py::array_t<double, py::array::c_style>;
// the external forces of ABA, one per joint (Pinocchio 4 takes a plain std::vector)
using ForceVector = std::vector<pin::Force>;

#include "allocation.hpp"
#include "integrators.hpp"
#include "joint_stops.hpp"
#include "uav.hpp"
using pinuam::Geometric;
using pinuam::HoverPid;
using pinuam::Pid;

namespace {

// Stop codes, in the order of pinuam.sim.fast.REASONS.
enum Reason : int {
  RUNNING = -1,
  END = 0,  // the plan's end reason (completed or time cap)
  JOINT_SPEED = 1,
  UAV_TRANSLATION = 2,
  EE_ERROR = 3,
  SINGULAR = 4,
  DIVERGED = 5,
  JOINT_LIMIT = 6,
  INTERRUPTED = 7,  // Ctrl-C (a KeyboardInterrupt pending between blocks)
};

// The StopReason values of the codes above (pinuam.enums.StopReason), for a callback's stop.
const char* const REASON_NAMES[] = {"", "joint_speed", "uav_translation", "ee_error",
                                    "singular", "diverged", "joint_limit", "interrupted"};

enum Eq17 : int { EQ17_FULL = 0, EQ17_NO_OMEGA = 1, EQ17_NO_ROTATION = 2, EQ17_NO_BASE = 3 };

// A writable C-contiguous float64 array of the given shape, or an error naming it.
double* rows_of(CArray& a, py::ssize_t rows, py::ssize_t cols, const char* name) {
  if (a.ndim() != 2 || a.shape(0) < rows || a.shape(1) != cols)
    throw std::invalid_argument(std::string(name) + " must be a C-contiguous float64 array of (" +
                                std::to_string(rows) + ", " + std::to_string(cols) + ")");
  if (!a.writeable()) throw std::invalid_argument(std::string(name) + " must be writeable");
  return a.mutable_data();
}

pin::SE3 se3_of(const Eigen::Ref<const Eigen::Matrix4d>& M) {
  return pin::SE3(Mat3(M.topLeftCorner<3, 3>()), Vec3(M.topRightCorner<3, 1>()));
}

// Products in the fixed order of pinuam.linalg.matvec / matmul: column by column,
// j = 0, 1, ..., one rounding per multiply and per add (built with -ffp-contract=off).
template <class M, class V>
VecX fixed_mv(const M& A, const V& x) {
  VecX out(A.rows());
  for (Eigen::Index i = 0; i < A.rows(); ++i) out[i] = A(i, 0) * x[0];
  for (Eigen::Index j = 1; j < A.cols(); ++j)
    for (Eigen::Index i = 0; i < A.rows(); ++i) out[i] = out[i] + A(i, j) * x[j];
  return out;
}

template <class MA, class MB>
MatX fixed_mm(const MA& A, const MB& B) {
  MatX out(A.rows(), B.cols());
  for (Eigen::Index i = 0; i < A.rows(); ++i)
    for (Eigen::Index l = 0; l < B.cols(); ++l) out(i, l) = A(i, 0) * B(0, l);
  for (Eigen::Index k = 1; k < A.cols(); ++k)
    for (Eigen::Index i = 0; i < A.rows(); ++i)
      for (Eigen::Index l = 0; l < B.cols(); ++l) out(i, l) = out(i, l) + A(i, k) * B(k, l);
  return out;
}

}  // namespace

// ------------------------------------------------------------------------------ model
// Rebuild a Pinocchio model from its joints (1..njoints-1), their inertias and the EE
// frame. kinds: Pinocchio's shortname() of each joint.
struct ModelBuilder {
  static Model build(const std::vector<std::string>& kinds, const std::vector<int>& parents,
                     const std::vector<Eigen::Matrix4d>& placements,
                     const std::vector<Vec3>& axes, const std::vector<double>& masses,
                     const std::vector<Vec3>& levers, const std::vector<Mat3>& inertias,
                     const Vec3& gravity, int ee_parent, const Eigen::Matrix4d& ee_placement,
                     const VecX& armature, pin::FrameIndex& fid) {
    Model model;
    const size_t nj = kinds.size();
    if (parents.size() != nj || placements.size() != nj || axes.size() != nj ||
        masses.size() != nj || levers.size() != nj || inertias.size() != nj)
      throw std::invalid_argument("joint descriptions of different lengths");
    for (size_t j = 0; j < nj; ++j) {
      const std::string& k = kinds[j];
      const pin::SE3 M = se3_of(placements[j]);
      const std::string name = "j" + std::to_string(j + 1);
      const pin::JointIndex parent = static_cast<pin::JointIndex>(parents[j]);
      pin::JointIndex id;
      if (k == "JointModelFreeFlyer")
        id = model.addJoint(parent, pin::JointModelFreeFlyer(), M, name);
      else if (k == "JointModelRX")
        id = model.addJoint(parent, pin::JointModelRX(), M, name);
      else if (k == "JointModelRY")
        id = model.addJoint(parent, pin::JointModelRY(), M, name);
      else if (k == "JointModelRZ")
        id = model.addJoint(parent, pin::JointModelRZ(), M, name);
      else if (k == "JointModelRevoluteUnaligned")
        id = model.addJoint(parent, pin::JointModelRevoluteUnaligned(axes[j]), M, name);
      else if (k == "JointModelPX")
        id = model.addJoint(parent, pin::JointModelPX(), M, name);
      else if (k == "JointModelPY")
        id = model.addJoint(parent, pin::JointModelPY(), M, name);
      else if (k == "JointModelPZ")
        id = model.addJoint(parent, pin::JointModelPZ(), M, name);
      else if (k == "JointModelPrismaticUnaligned")
        id = model.addJoint(parent, pin::JointModelPrismaticUnaligned(axes[j]), M, name);
      else
        throw std::invalid_argument("joint type " + k + " is not supported by the compiled loop");
      model.inertias[id] = pin::Inertia(masses[j], levers[j], inertias[j]);
    }
    model.gravity = pin::Motion(gravity, Vec3::Zero());
    if (armature.size() != model.nv) throw std::invalid_argument("armature must have nv entries");
    model.armature = armature;  // CRBA, RNEA and ABA add it on the diagonal
    fid = model.addFrame(pin::Frame("ee", static_cast<pin::JointIndex>(ee_parent),
                                    se3_of(ee_placement), pin::OP_FRAME));
    return model;
  }
};


// ------------------------------------------------------------------------------ plant model
// The model the full plant integrates (the controllers' model, or one with the bodies
// of a ModelMismatch), with its own data.
// Read-only once built (shared between runs and threads; each run has its own Data).
struct Dynamics {
  Model model;
  pin::FrameIndex fid;
  Dynamics(const std::vector<std::string>& kinds, const std::vector<int>& parents,
           const std::vector<Eigen::Matrix4d>& placements, const std::vector<Vec3>& axes,
           const std::vector<double>& masses, const std::vector<Vec3>& levers,
           const std::vector<Mat3>& inertias, const Vec3& gravity, int ee_parent,
           const Eigen::Matrix4d& ee_placement, const VecX& armature)
      : model(ModelBuilder::build(kinds, parents, placements, axes, masses, levers, inertias,
                                  gravity, ee_parent, ee_placement, armature, fid)) {}
  // ABA with an external wrench on the base body (joint 1, LOCAL): for the self-check.
  VecX aba(const VecX& q, const VecX& v, const VecX& tau, const Vec6& B_f) const {
    Data data(model);
    ForceVector fext(model.njoints, pin::Force::Zero());
    fext[1] = pin::Force(B_f);
    return pin::aba(model, data, q, v, tau, fext);
  }
  // One physics step (csrc/integrators.hpp) with tau and B_f held: for the tests.
  std::pair<VecX, VecX> step(const VecX& q0, const VecX& v0, const VecX& tau, const Vec6& B_f,
                             double h, const std::string& integrator) const {
    Data data(model);
    ForceVector fext(model.njoints, pin::Force::Zero());
    fext[1] = pin::Force(B_f);
    VecX q = q0, v = v0;
    auto accel = [&](const VecX& qs, const VecX& vs) {
      return VecX(pin::aba(model, data, qs, vs, tau, fext));
    };
    const VecX a = accel(q, v);
    if (integrator == "euler")
      pinuam::euler_step(model, q, v, a, h);
    else if (integrator == "rk4")
      pinuam::rk4_step(model, q, v, h, accel, a);
    else
      throw std::invalid_argument("integrator must be euler or rk4");
    return {q, v};
  }
};

// The full plant of one run (pinuam.sim.full_plant.FullPlant): rotors with first-order
// lag and limits, computed-torque servos on the floating-base model, ABA with the rotor
// (and wind) wrench on the base, semi-implicit Euler at the physics step h.
struct FullPlant {
  std::shared_ptr<Dynamics> dyn;  // the plant's bodies (read-only)
  std::unique_ptr<Data> data;     // this run's Data of dyn->model (made by prepare)
  bool touched = false;           // a step began: its state is read back
  int n_sub = 1;
  double h = 0;
  MatX A, demand_map;             // allocation matrix (6 x r) and its weighted pinv (r x 6)
  VecX lb, ub, alpha_up, alpha_down, vel_lim, eff_lim;
  double v_min = INFINITY, kp = 0, kd = 0;
  Vec3 c_base = Vec3::Zero();
  py::object allocate = py::none();   // B_f_ctrl[2:] -> thrusts, for a saturated demand
  bool compiled_allocation = false;   // the saturated demand by `allocator` (allocation.hpp)
  pinuam::Allocator allocator;
  py::object wind = py::none();       // () -> W_f (3), one draw per physics step
  // the joints' stops and friction (joint_stops.hpp); rk4: else semi-implicit Euler
  pinuam::PassiveJoints passive;
  bool rk4 = false;
  std::unique_ptr<Model> model_aug;  // dyn->model with the implicit step's extra armature
  VecX arm0, tau_servo, tau_stop, tau_fric;
  pinuam::PassiveJoints::Torques pt;
  // rows (FullPlant._Rows), filled at row k-1 by step k
  CArray r_thrust, r_thrust_cmd, r_thrust_sp, r_tau, r_tau_cmd, r_rate_cmd, r_f_ext, r_a,
      r_quat, r_nu, r_f_applied, r_tau_servo, r_tau_stop, r_tau_fric;
  // state, read back into the Python plant after the run
  VecX thrust, q_ref, qd_cmd_prev, tau, tau_cmd, qd_raw, hold_sp, hold_qd, q_end, v_end;
  Vec6 B_f_ext = Vec6::Zero(), B_f_applied = Vec6::Zero(), hold_f = Vec6::Zero();
  int steps = 0;  // control steps run
  // the servos' floating-base model at the control rate (JointServos.floating_base_model)
  MatX M_eff, G_T;
  VecX h_m, tau_full;
  Vec6 h_b = Vec6::Zero();
  ForceVector fext;
};

// ------------------------------------------------------------------------------ one run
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
  double *pQ = nullptr, *pV = nullptr, *pA = nullptr, *pF = nullptr, *pEE = nullptr,
         *pPG = nullptr, *pTAU = nullptr;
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

// ------------------------------------------------------------------------------ the loop
class Loop {
 public:
  Loop(const std::vector<std::string>& kinds, const std::vector<int>& parents,
       const std::vector<Eigen::Matrix4d>& placements, const std::vector<Vec3>& axes,
       const std::vector<double>& masses, const std::vector<Vec3>& levers,
       const std::vector<Mat3>& inertias, const Vec3& gravity, int ee_parent,
       const Eigen::Matrix4d& ee_placement, const VecX& armature, int arm_root,
       const Vec3& c_base,
       const std::vector<int>& task_rows, int controller, double k0,
       const std::vector<int>& cog_axes, bool finite_difference, double epsilon, int eq17,
       double ee_gain, double singular_tol)
      : model_(ModelBuilder::build(kinds, parents, placements, axes, masses, levers, inertias,
                                   gravity, ee_parent, ee_placement, armature, fid_)),
        data_(model_),
        data_fd_(model_),
        root_(static_cast<pin::JointIndex>(arm_root)),
        c_base_(c_base),
        has_c_(c_base.cwiseAbs().maxCoeff() != 0.0),
        rows_(task_rows),
        nullspace_(controller == 1),
        k0_(k0),
        axes_(cog_axes),
        fd_(finite_difference),
        eps_(epsilon),
        eq17_(eq17),
        ee_gain_(ee_gain),
        tol_(singular_tol) {
    if (model_.nq != model_.nv + 1) throw std::invalid_argument("the arm must have 1-DoF joints");
    if (controller != 0 && controller != 1) throw std::invalid_argument("controller: 0 or 1");
    if (eq17 < 0 || eq17 > 3) throw std::invalid_argument("eq17: 0..3");
    for (int r : rows_)
      if (r < 0 || r > 2) throw std::invalid_argument("task rows must be in 0..2");
    for (int a : axes_)
      if (a < 0 || a > 2) throw std::invalid_argument("CoG axes must be in 0..2");
    nq_ = model_.nq;
    nv_ = model_.nv;
    n_ = nv_ - 6;
    m_ = static_cast<int>(rows_.size());
    q_body_ = pin::neutral(model_);
    q_fd_ = q_body_;
    J_ = Mat6X::Zero(6, nv_);
    JG_ = Mat3X::Zero(3, nv_);
    JG_fd_ = Mat3X::Zero(3, nv_);
    Jt_ = MatX::Zero(m_, n_);
    qd_ = VecX::Zero(n_);
    qd0_ = VecX::Zero(n_);
    grad_ = VecX::Zero(n_);
    q_next_ = VecX::Zero(nq_);
    // allocated once: Loop.views() hands Python arrays over these buffers, so they must
    // never be reallocated (every later assignment keeps their size)
    q_obs_ = pin::neutral(model_);
    v_obs_ = VecX::Zero(nv_);
    R_ = Mat3::Identity();
    bve_ = Vec3::Zero();
    f_view_ = Vec6::Zero();
    zero_nv_ = VecX::Zero(nv_);
  }

  // The IK is the generalized Jacobian (GeneralizedJacobian): its drift model (0 control,
  // 1 previous step, 2 momentum), its second-order midpoint Jacobians, the step dt, and
  // whether a secondary objective acts in its null space (k0 > 0).
  void set_generalized(int drift, bool second_order, double dt, bool with_objective) {
    if (drift < 0 || drift > 2) throw std::invalid_argument("drift: 0..2");
    if (!(dt > 0)) throw std::invalid_argument("dt must be > 0");
    gj_ = true;
    gj_G_ = MatX::Zero(6, n_);
    gj_Jmid_ = Mat6X::Zero(6, nv_);
    gj_Jstar_ = Mat3X::Zero(3, n_);
    gj_drift_ = drift;
    gj_second_ = second_order;
    gj_dt_ = dt;
    nullspace_ = with_objective;
  }

  // The generalized Jacobian's task (J*, v*) at (q, v) with the control wrench f and the
  // eq. 17 velocity B_v_e, for the tests' oracle (GeneralizedJacobian.task).
  py::tuple generalized(const VecX& q, const VecX& v, const Vec6& f, const Vec3& B_v_e) {
    if (!gj_) throw std::invalid_argument("this loop's IK is not the generalized Jacobian");
    if (q.size() != nq_ || v.size() != nv_) throw std::invalid_argument("q (nq) and v (nv)");
    MatX J;
    VecX b;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      q_obs_ = q;
      v_obs_ = v;
      kinematics(q);
      f_gj_ = f;
      generalized_task(B_v_e, q, nullptr);
      J = Jt_;
      b = b_.head(m_);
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
    d["B_r_EE"] = view(ee_.data(), 3, -1);
    d["B_J_full"] = view(J_.data(), 6, nv_);
    d["B_p_G"] = view(pG_.data(), 3, -1);
    d["B_J_G"] = view(JG_.data(), 3, nv_);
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
      kinematics(q);
      Data d(model_);
      pin::crba(model_, d, q, pin::Convention::LOCAL);
      M = d.M.selfadjointView<Eigen::Upper>();
      tau = pin::rnea(model_, d, q, v, a);
      ee = ee_;
      pG = pG_;
      J = J_;
      JG = JG_.rightCols(n_);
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
          finish(r);  // reached its last step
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
        for (Run* r : active) stop(*r, INTERRUPTED, r->k);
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
  // pinuam.kinematics.BodyKinematics.updater: one FK pass, EE Jacobian (LOCAL_WORLD_ALIGNED
  // at the identity base = B), EE position, subtree CoM and its Jacobian (data.com[root]
  // is in WORLD = B after jacobianSubtreeCenterOfMass).
  void kinematics(const VecX& q) {
    q_body_.tail(n_) = q.tail(n_);
    pin::computeJointJacobians(model_, data_, q_body_);
    J_.setZero();  // Python hands Pinocchio fresh zero matrices: the calls add into them
    JG_.setZero();
    pin::getFrameJacobian(model_, data_, fid_, pin::LOCAL_WORLD_ALIGNED, J_);
    ee_ = pin::updateFramePlacement(model_, data_, fid_).translation();
    pin::jacobianSubtreeCenterOfMass(model_, data_, root_, JG_);
    pG_ = has_c_ ? Vec3(data_.com[root_] - c_base_) : Vec3(data_.com[root_]);
  }

  void prepare(Run& r) {
    if (r.n_steps < 1) throw std::invalid_argument("n_steps must be >= 1");
    const py::ssize_t rows = r.n_steps + 1;
    r.pQ = rows_of(r.Q, rows, nq_, "Q");
    r.pV = rows_of(r.V, rows, nv_, "V");
    r.pA = rows_of(r.A, rows, 6, "A");
    r.pF = rows_of(r.F, rows, 6, "F");
    r.pEE = rows_of(r.EE, rows, 3, "EE");
    r.pPG = rows_of(r.PG, rows, 3, "PG");
    r.pVd = rows_of(r.W_v_des, rows, 3, "W_v_des");
    r.pPd = rows_of(r.W_p_des, rows, 3, "W_p_des");
    r.pTAU = (r.TAU && r.TAU.ndim() == 2) ? rows_of(r.TAU, rows, n_, "joint_torque") : nullptr;
    r.q = Eigen::Map<const VecX>(r.pQ, nq_);  // row 0: the initial state (at rest)
    r.v = Eigen::Map<const VecX>(r.pV, nv_);
    r.qd_prev = VecX::Zero(n_);
    r.q_dyn = r.q;
    r.a = VecX::Zero(nv_);
    r.f_ctrl = Vec6::Zero();
    r.x0 = r.q[0];
    r.y0 = r.q[1];
    r.reason = RUNNING;
    r.last = 0;
    r.k = 0;
    r.gj_have_prev = false;
    r.gj_qd_prev = VecX::Zero(n_);
    if (r.full) prepare_full(*r.full, rows);
  }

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
    if (!P.passive.sized(n_)) throw std::invalid_argument("joint stop arrays must have n entries");
    P.model_aug = std::make_unique<Model>(P.dyn->model);
    P.arm0 = P.dyn->model.armature;
    P.tau_servo = VecX::Zero(n_);
    P.tau_stop = VecX::Zero(n_);
    P.tau_fric = VecX::Zero(n_);
    P.fext.assign(P.dyn->model.njoints, pin::Force::Zero());
    P.data = std::make_unique<Data>(P.dyn->model);
    P.touched = false;
    P.tau_full = VecX::Zero(nv_);
    P.tau = VecX::Zero(n_);
    P.tau_cmd = VecX::Zero(n_);
    P.qd_raw = VecX::Zero(n_);
    P.steps = 0;
  }

  // The end of a run that reached its last step: the final state passes the same tilt
  // check (R_22 = 1 - 2(x^2 + y^2)) and must be finite (pinuam.sim.loop._loop).
  void finish(Run& r) {
    const int last = r.n_steps;
    const double* q = r.pQ + static_cast<size_t>(last) * nq_;
    bool ok = true;
    for (int i = 0; i < nq_; ++i) ok = ok && std::isfinite(q[i]);
    const double x = q[3], y = q[4];
    ok = ok && (1.0 - 2.0 * (x * x + y * y) > r.cos_tilt);
    r.reason = ok ? END : DIVERGED;
    r.last = last;
  }

  int stop(Run& r, int reason, int last) {
    r.reason = reason;
    r.last = last;
    return reason;
  }

  // One step k of Section 3.2 (pinuam.sim.loop._loop).
  int step(Run& r, int k) {
    k_ = k;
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
    kinematics(q);  // kinematics of the state k-1, in B
    // pin.XYZQUATToSE3(q[:7]).rotation: Eigen's quaternion (w, x, y, z) to matrix
    const Mat3 R = Eigen::Quaterniond(q[6], q[3], q[4], q[5]).toRotationMatrix();
    double* EE = r.pEE + static_cast<size_t>(k - 1) * 3;
    double* PG = r.pPG + static_cast<size_t>(k - 1) * 3;
    for (int i = 0; i < 3; ++i) {
      EE[i] = ee_[i];
      PG[i] = pG_[i];
    }
    if (!(R(2, 2) > r.cos_tilt)) return stop(r, DIVERGED, k - 1);
    if (std::isfinite(r.max_ee_error)) {  // StopChecks.before_step
      const Vec3 W_p_EE = q.head<3>() + fixed_mv(R, ee_);
      const double* Pd = r.pPd + static_cast<size_t>(k - 1) * 3;
      const double d = std::sqrt((W_p_EE[0] - Pd[0]) * (W_p_EE[0] - Pd[0]) +
                                 (W_p_EE[1] - Pd[1]) * (W_p_EE[1] - Pd[1]) +
                                 (W_p_EE[2] - Pd[2]) * (W_p_EE[2] - Pd[2]));
      if (d > r.max_ee_error) return stop(r, EE_ERROR, k - 1);
    }
    if (std::isfinite(r.max_uav_translation)) {  // StopChecks: a plain sqrt, as in Python
      const double dx = q[0] - r.x0, dy = q[1] - r.y0;
      if (std::sqrt(dx * dx + dy * dy) > r.max_uav_translation)
        return stop(r, UAV_TRANSLATION, k - 1);
    }
    const Vec3 B_v_e = eq17(r, k, R, q, v);              // step 2
    if (r.ik.is_none() && r.objective.is_none() && r.uav.is_none()) {
      hover(r, q, v, R);                                  // step 4 -> f_ctrl[2:]
      f_gj_ = r.f_ctrl;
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
    Vec6 a_b;                                             // step 5
    if (r.full) {
      if (!r.f_ctrl.allFinite()) return stop(r, DIVERGED, k - 1);
      try {
        a_b = full_plant(r, k);
      } catch (py::error_already_set& e) {  // a callback (wind, allocation) raised
        const int code = callback_stop(e);
        if (code < 0) throw;
        return stop(r, code, k - 1);
      }
    } else {
      a_b = plant(r, k);
    }
    Eigen::Map<VecX>(r.pQ + static_cast<size_t>(k) * nq_, nq_) = r.q;
    Eigen::Map<VecX>(r.pV + static_cast<size_t>(k) * nv_, nv_) = r.v;
    Eigen::Map<Vec6>(r.pA + static_cast<size_t>(k) * 6) = a_b;
    Eigen::Map<Vec6>(r.pF + static_cast<size_t>(k) * 6) = r.f_ctrl;
    if (std::isfinite(r.max_joint_speed) &&
        std::max(std::abs(qd_.maxCoeff()), std::abs(qd_.minCoeff())) > r.max_joint_speed)
      return stop(r, JOINT_SPEED, k);
    return RUNNING;
  }

  // Steps 4, 1 and 3 when a Python part is among the UAV controller, the IK controller
  // and the objective: each compiled part runs in C++, each Python one is called back
  // with the GIL held only around its call. RUNNING, or SINGULAR from the compiled IK.
  int mixed_control(Run& r, int k, const Vec3& B_v_e, const VecX& q, const VecX& v,
                    const Mat3& R) {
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
      f_gj_ = r.f_ctrl;
      return ik(B_v_e, q, &r) ? RUNNING : SINGULAR;
    }
    f_view_ = r.f_ctrl;
    py::gil_scoped_acquire gil;
    const VecX qd = r.ik(k).cast<VecX>();
    if (qd.size() != n_)
      throw std::invalid_argument("an IK controller's joint_velocity must have one rate per joint");
    qd_ = qd;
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

  // ---------------------------------------------------------------- the full plant
  // One control step of pinuam.sim.full_plant.FullPlant.step: allocation, then n_sub
  // physics steps of h. Advances r.q, r.v; returns the first physics step's base
  // acceleration.
  Vec6 full_plant(Run& r, int k) {
    FullPlant& P = *r.full;
    P.touched = true;
    P.qd_raw = qd_;  // the IK's command, before the speed limits
    VecX qd_cmd = qd_;
    if (qd_.cwiseAbs().maxCoeff() > P.v_min) qd_cmd = qd_.cwiseMax(-P.vel_lim).cwiseMin(P.vel_lim);
    const VecX qdd_ref = (qd_cmd - P.qd_cmd_prev) / r.dt;
    P.qd_cmd_prev = qd_cmd;
    const VecX demand = fixed_mv(P.demand_map, r.f_ctrl);  // the pseudoinverse thrusts, unsaturated
    VecX setpoint;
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
      const VecX q_ref = P.q_ref + qd_cmd * (static_cast<double>(s) * P.h);
      const VecX a = physics(P, q, v, q_ref, qd_cmd, qdd_ref);
      if (s == 0) {
        record_row(P, k - 1, q, v, a, demand, setpoint);
        a_first = a.head<6>();
      }
      if (P.rk4)  // the servo torques and the wrench held, the passive torques per stage
        pinuam::rk4_step(P.dyn->model, q, v, P.h,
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
  void servo_model(FullPlant& P, const VecX& q, const VecX& v) {
    pin::crba(model_, data_, q, pin::Convention::LOCAL);
    const MatX M = data_.M.selfadjointView<Eigen::Upper>();
    const Mat6 Hinv = data_.Ycrb[1].inverse();
    const VecX& h = pin::nonLinearEffects(model_, data_, q, v);
    const MatX H_bm = M.topRightCorner(6, n_);
    const MatX G = fixed_mm(Hinv, H_bm);  // H_b^-1 H_bm
    P.M_eff = M.bottomRightCorner(n_, n_) - fixed_mm(MatX(H_bm.transpose()), G);
    P.G_T = G.transpose();
    P.h_m = h.tail(n_);
    P.h_b = h.head<6>();
  }

  // FullPlant._physics: servo torques, rotor (and wind) wrench, ABA at (q, v).
  VecX physics(FullPlant& P, const VecX& q, const VecX& v, const VecX& q_ref,
               const VecX& qd_ref, const VecX& qdd_ref) {
    const Vec6 F_rotor = fixed_mv(P.A, P.thrust);
    const VecX a_cmd = qdd_ref + P.kp * (q_ref - q.tail(n_)) + P.kd * (qd_ref - v.tail(n_));
    const VecX tau = fixed_mv(P.M_eff, a_cmd) + P.h_m - fixed_mv(P.G_T, Vec6(P.h_b - F_rotor));
    const VecX sat = tau.cwiseMax(-P.eff_lim).cwiseMin(P.eff_lim);
    if (!P.wind.is_none()) {
      const Mat3 R = Eigen::Quaterniond(q[6], q[3], q[4], q[5]).toRotationMatrix();
      Vec3 W_f;
      {
        py::gil_scoped_acquire gil;
        W_f = P.wind().cast<Vec3>();
      }
      const Vec3 B_f = fixed_mv(Mat3(R.transpose()), W_f);  // wind at the UAV CoG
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
    return pinuam::passive_aba(P.passive, P.rk4, P.h, P.dyn->model, *P.model_aug, P.arm0,
                               *P.data, q, v, P.tau_servo, P.tau_full, P.fext, P.pt, P.tau_fric,
                               P.tau_stop, P.tau);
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

  // Eq. 17 (pinuam.sim.step.eq17_fast / eq17_plain); v is the state k-1.
  Vec3 eq17(const Run& r, int k, const Mat3& R, const VecX& q, const VecX& v) const {
    const double* Vd = r.pVd + static_cast<size_t>(k) * 3;
    if (eq17_ == EQ17_FULL && ee_gain_ == 0.0) {  // eq17_fast, in floats
      const double dx = Vd[0], dy = Vd[1], dz = Vd[2];
      const double vx = v[0], vy = v[1], vz = v[2], wx = v[3], wy = v[4], wz = v[5];
      const double rx = ee_[0], ry = ee_[1], rz = ee_[2];
      return Vec3(R(0, 0) * dx + R(1, 0) * dy + R(2, 0) * dz - vx - wy * rz + wz * ry,
                  R(0, 1) * dx + R(1, 1) * dy + R(2, 1) * dz - vy - wz * rx + wx * rz,
                  R(0, 2) * dx + R(1, 2) * dy + R(2, 2) * dz - vz - wx * ry + wy * rx);
    }
    Vec3 W_v(Vd[0], Vd[1], Vd[2]);
    if (ee_gain_ != 0.0) {
      const double* Pd = r.pPd + static_cast<size_t>(k - 1) * 3;
      const Vec3 err = Vec3(Pd[0], Pd[1], Pd[2]) - q.head<3>() - fixed_mv(R, ee_);
      W_v = W_v + ee_gain_ * err;
    }
    const Mat3 Rt = R.transpose();
    const Vec6 nu = v.head<6>();
    switch (eq17_) {  // eq17_plain, its products in the fixed order of pinuam.linalg
      case EQ17_FULL:
        return fixed_mv(Rt, W_v) - fixed_mv(J_.topLeftCorner<3, 6>(), nu);
      case EQ17_NO_OMEGA:
        return fixed_mv(Rt, W_v) - v.head<3>();
      case EQ17_NO_ROTATION:
        return W_v - fixed_mv(R, fixed_mv(J_.topLeftCorner<3, 6>(), nu));
      default:
        return fixed_mv(Rt, W_v);
    }
  }

  // Step 4: the compiled UAV controller (csrc/uav.hpp) -> f_ctrl[2:].
  void hover(Run& r, const VecX& q, const VecX& v, const Mat3& R) const {
    r.f_ctrl.tail<4>() = r.se3 ? r.geometric.command(q, v, R) : r.pid.command(q, v, R, r.dt);
  }

  // w of eq. 13 at a joint configuration (CogOffset._w, for eq. 15).
  double cog_value(const VecX& q_arm) {
    q_fd_.tail(n_) = q_arm;
    JG_fd_.setZero();
    pin::jacobianSubtreeCenterOfMass(model_, data_fd_, q_fd_, root_, JG_fd_);
    const Vec3 p = data_fd_.com[root_] - c_base_;
    double s = 0.0;
    for (int a : axes_) s += p[a] * p[a];
    return -s;
  }

  // qd0 = k0 (dw/dq)^T of eq. 11 (CogOffset.scaled_gradient, or a Python objective's
  // scaled_gradient called back), into qd0_.
  void secondary(const VecX& q, const Run* r) {
    if (r != nullptr && !r->objective.is_none()) {
      py::gil_scoped_acquire gil;
      const VecX g = r->objective(k_).cast<VecX>();
      if (g.size() != n_)
        throw std::invalid_argument("an objective's gradient must have one entry per joint");
      qd0_ = g;
      return;
    }
    if (fd_) {  // eq. 15: forward difference, one coordinate at a time
      const VecX q_arm = q.tail(n_);
      const double w0 = cog_value(q_arm);
      for (int i = 0; i < n_; ++i) {
        VecX qp = q_arm;
        qp[i] += eps_;
        grad_[i] = (cog_value(qp) - w0) / eps_;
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

  // Eq. 9 / eq. 10 as qd0 + J^T (J J^T)^{-1} (b - J qd0) (pinuam.control.linalg
  // min_norm_solution / solve_gram), into qd_. False when J J^T is singular.
  bool ik(const Vec3& B_v_e, const VecX& q, Run* r = nullptr) {
    if (gj_) {  // the base-aware task (J*, v*) of the generalized Jacobian
      generalized_task(B_v_e, q, r);
    } else {
      for (int i = 0; i < m_; ++i) Jt_.row(i) = J_.row(rows_[i]).tail(n_);
      for (int i = 0; i < m_; ++i) b_[i] = B_v_e[rows_[i]];
    }
    if (nullspace_) secondary(q, r);
    return min_norm(nullspace_);
  }

  // Eq. 9 / eq. 10 on the task (Jt_, b_) into qd_; qd0_ with `with0`. False when J J^T is
  // singular (det(J J^T) <= tol (tr(J J^T)/m)^m).
  bool min_norm(bool with0) {
    if (m_ == 2) {  // the planar task: closed form in floats, as in Python
      double a00 = 0, a11 = 0, a01 = 0;
      for (int j = 0; j < n_; ++j) a00 += Jt_(0, j) * Jt_(0, j);
      for (int j = 0; j < n_; ++j) a11 += Jt_(1, j) * Jt_(1, j);
      for (int j = 0; j < n_; ++j) a01 += Jt_(0, j) * Jt_(1, j);
      const double det = a00 * a11 - a01 * a01;
      const double tr = 0.5 * (a00 + a11);
      if (!(det > tol_ * tr * tr)) return false;
      double b0 = b_[0], b1 = b_[1];
      if (with0) {
        double s0 = 0, s1 = 0;
        for (int j = 0; j < n_; ++j) s0 += Jt_(0, j) * qd0_[j];
        for (int j = 0; j < n_; ++j) s1 += Jt_(1, j) * qd0_[j];
        b0 -= s0;
        b1 -= s1;
      }
      const double inv = 1.0 / det;
      const double y0 = (a11 * b0 - a01 * b1) * inv;
      const double y1 = (a00 * b1 - a01 * b0) * inv;
      for (int j = 0; j < n_; ++j)
        qd_[j] = with0 ? qd0_[j] + y0 * Jt_(0, j) + y1 * Jt_(1, j)
                       : y0 * Jt_(0, j) + y1 * Jt_(1, j);
      return true;
    }
    if (m_ == 3) return ik3(with0);  // linalg._min_norm_3, in floats
    if (m_ == 1) return ik1(with0);  // linalg._min_norm_1
    VecX b = b_.head(m_);
    if (with0) b -= Jt_ * qd0_;
    const MatX A = Jt_ * Jt_.transpose();
    const double tr = A.trace() / m_;
    Eigen::PartialPivLU<MatX> lu(A);
    if (!(lu.determinant() > tol_ * std::pow(tr, m_))) return false;
    const VecX y = lu.solve(b);
    qd_ = Jt_.transpose() * y;
    if (with0) qd_ = qd0_ + qd_;
    return true;
  }

  // The generalized Jacobian's task (pinuam.control.generalized.GeneralizedJacobian.task)
  // into Jt_ (m x n) and b_ (m), all in B and LOCAL base coordinates:
  //   G = H_b^-1 H_bm (CRBA at the arm's angles, base at the identity; eq. 7, 16),
  //   d = H_b^-1 (F_ctrl - c_b - g_b) (drift "control"), the previous step's drift
  //   (nu - nu_prev + G (qd_prev - qd_prev_prev)) / dt, or none ("momentum"),
  //   J* = (J_m - J_b G)[rows],  v* = B_v_e[rows] - (J_b (G qd_prev + dt d))[rows]
  //   (+ (J_b - J_b0) nu with the second-order midpoint Jacobians at q + dt qd_prev / 2).
  void generalized_task(const Vec3& B_v_e, const VecX& q, Run* r) {
    const VecX& v = v_obs_;
    pin::crba(model_, data_, q_body_, pin::Convention::LOCAL);  // q_body_: kinematics(q)
    const Mat6 Hinv = data_.Ycrb[1].inverse();
    MatX& G = gj_G_;  // work arrays of the Loop: no allocation per step
    G.noalias() = Hinv * data_.M.topRightCorner(6, n_);
    const Vec6 nu = v.head<6>();
    const auto qd_prev = v.tail(n_);
    Vec6 dnu = G * qd_prev;
    if (gj_drift_ == 0) {  // this step's control wrench, known before the IK (step 4)
      const Vec6 rhs = f_gj_ - pin::rnea(model_, data_, q, v, zero_nv_).head<6>();
      dnu += gj_dt_ * (Hinv * rhs);
    } else if (gj_drift_ == 1 && r != nullptr) {  // the previous step's drift, exact
      if (r->gj_have_prev) dnu += (nu - r->gj_nu_prev) + G * (qd_prev - r->gj_qd_prev);
      r->gj_nu_prev = nu;
      r->gj_qd_prev = qd_prev;
      r->gj_have_prev = true;
    }
    const auto Jb0 = J_.topLeftCorner<3, 6>();
    if (gj_second_) {  // the Jacobians at the midpoint of the step
      q_fd_.tail(n_) = q.tail(n_) + (0.5 * gj_dt_) * qd_prev;
      gj_Jmid_.setZero();
      pin::computeFrameJacobian(model_, data_fd_, q_fd_, fid_, pin::LOCAL_WORLD_ALIGNED,
                                gj_Jmid_);
    }
    const Mat6X& Jsrc = gj_second_ ? gj_Jmid_ : J_;
    const Eigen::Matrix<double, 3, 6> Jb = Jsrc.topLeftCorner<3, 6>();
    Mat3X& Jstar = gj_Jstar_;
    Jstar = Jsrc.block(0, 6, 3, n_);
    Jstar.noalias() -= Jb * G;
    Vec3 corr = Jb * dnu;
    if (gj_second_) corr += (Jb - Jb0) * nu;
    for (int i = 0; i < m_; ++i) {
      Jt_.row(i) = Jstar.row(rows_[i]);
      b_[i] = B_v_e[rows_[i]] - corr[rows_[i]];
    }
  }

  // The 1-row task (pinuam.control.linalg._min_norm_1): y = b / (J J^T).
  bool ik1(bool with0) {
    double a = 0;
    for (int j = 0; j < n_; ++j) a += Jt_(0, j) * Jt_(0, j);
    if (!(a > tol_ * a)) return false;
    double b = b_[0];
    if (with0) {
      double s = 0;
      for (int j = 0; j < n_; ++j) s += Jt_(0, j) * qd0_[j];
      b -= s;
    }
    const double y = b / a;
    for (int j = 0; j < n_; ++j) qd_[j] = with0 ? qd0_[j] + y * Jt_(0, j) : y * Jt_(0, j);
    return true;
  }

  // The 3-row task by the adjugate of J J^T (pinuam.control.linalg._min_norm_3).
  bool ik3(bool with0) {
    auto dot = [this](int a, int b) {
      double s = 0;
      for (int j = 0; j < n_; ++j) s += Jt_(a, j) * Jt_(b, j);
      return s;
    };
    const double a00 = dot(0, 0), a11 = dot(1, 1), a22 = dot(2, 2);
    const double a01 = dot(0, 1), a02 = dot(0, 2), a12 = dot(1, 2);
    const double c00 = a11 * a22 - a12 * a12;
    const double c01 = a02 * a12 - a01 * a22;
    const double c02 = a01 * a12 - a02 * a11;
    const double c11 = a00 * a22 - a02 * a02;
    const double c12 = a01 * a02 - a00 * a12;
    const double c22 = a00 * a11 - a01 * a01;
    const double det = a00 * c00 + a01 * c01 + a02 * c02;
    const double tr = (a00 + a11 + a22) / 3.0;
    if (!(det > tol_ * (tr * tr * tr))) return false;
    double b[3] = {b_[0], b_[1], b_[2]};
    if (with0)
      for (int i = 0; i < 3; ++i) {
        double s = 0;
        for (int j = 0; j < n_; ++j) s += Jt_(i, j) * qd0_[j];
        b[i] -= s;
      }
    const double inv = 1.0 / det;
    const double y0 = (c00 * b[0] + c01 * b[1] + c02 * b[2]) * inv;
    const double y1 = (c01 * b[0] + c11 * b[1] + c12 * b[2]) * inv;
    const double y2 = (c02 * b[0] + c12 * b[1] + c22 * b[2]) * inv;
    for (int j = 0; j < n_; ++j)  // left to right, as the Python expression
      qd_[j] = with0 ? qd0_[j] + y0 * Jt_(0, j) + y1 * Jt_(1, j) + y2 * Jt_(2, j)
                     : y0 * Jt_(0, j) + y1 * Jt_(1, j) + y2 * Jt_(2, j);
    return true;
  }

  // Steps 3 and 5 (pinuam.sim.plant.PaperPlant): prescribed joints, eq. 16 base
  // acceleration from one CRBA (H_b = Ycrb[1]) and one RNEA (gravity inside, counted
  // once), semi-implicit Euler and Pinocchio's integrate. Advances r.q and r.v.
  Vec6 plant(Run& r, int k) {
    const double dt = r.dt;
    r.a.tail(n_) = (qd_ - r.qd_prev) / dt;  // qdd_k
    r.qd_prev = qd_;
    r.v.tail(n_) = qd_;
    r.q_dyn = r.q;
    r.q_dyn.tail(n_) += qd_ * dt;
    pin::crba(model_, data_, r.q_dyn, pin::Convention::LOCAL);
    const Mat6 Hinv = data_.Ycrb[1].inverse();
    const VecX& tau = pin::rnea(model_, data_, r.q_dyn, r.v, r.a);
    const Vec6 a_b = fixed_mv(Hinv, Vec6(r.f_ctrl - tau.head<6>()));
    if (r.pTAU != nullptr) {  // joint torques: rnea(q, v, [0, qdd])_m + H_bm^T a_b
      double* row = r.pTAU + static_cast<size_t>(k) * n_;
      for (int j = 0; j < n_; ++j) {
        double s = 0;
        for (int i = 0; i < 6; ++i) s += data_.M(i, 6 + j) * a_b[i];
        row[j] = tau[6 + j] + s;
      }
    }
    r.v.head<6>() += a_b * dt;
    pin::integrate(model_, r.q, r.v * dt, q_next_);
    r.q.swap(q_next_);  // no allocation per step: the two buffers trade places
    return a_b;
  }

  Model model_;
  std::mutex mutex_;
  py::object stop_class_ = py::none();
  pin::FrameIndex fid_;  // set by ModelBuilder::build in the initializer of model_
  Data data_, data_fd_;
  pin::JointIndex root_;
  Vec3 c_base_;
  bool has_c_;
  std::vector<int> rows_;
  bool nullspace_;
  double k0_;
  std::vector<int> axes_;
  bool fd_;
  double eps_;
  int eq17_;
  double ee_gain_;
  double tol_;
  int nq_ = 0, nv_ = 0, n_ = 0, m_ = 0;
  int k_ = 0;  // the step being taken (for the callbacks)
  bool interrupt_ = false;  // a callback met Ctrl-C: the batch stops after this block
  VecX q_body_, q_fd_;
  Mat6X J_;
  Mat3X JG_, JG_fd_;
  MatX Jt_;
  VecX qd_, qd0_, grad_, q_obs_, v_obs_, q_next_;
  Vec3 ee_, pG_, bve_;
  Vec3 b_ = Vec3::Zero();  // the task's right-hand side (m entries used)
  // the generalized Jacobian (set_generalized): drift 0 control, 1 previous step, 2 none
  bool gj_ = false, gj_second_ = true;
  int gj_drift_ = 0;
  double gj_dt_ = 0;
  Vec6 f_gj_ = Vec6::Zero();  // this step's control wrench, for the drift
  MatX gj_G_;                 // H_b^-1 H_bm (6 x n)
  Mat6X gj_Jmid_;             // the EE Jacobian at the step's midpoint (6 x nv)
  Mat3X gj_Jstar_;            // J* (3 x n)
  VecX zero_nv_;
  Mat3 R_;
  Vec6 f_view_;
};

PYBIND11_MODULE(_fastloop, m) {
  m.doc() = "The Section 3.2 loop with the paper's plant, compiled (pinuam.sim.fast).";
  m.attr("EIGEN_VERSION") = std::to_string(EIGEN_WORLD_VERSION) + "." +
                            std::to_string(EIGEN_MAJOR_VERSION) + "." +
                            std::to_string(EIGEN_MINOR_VERSION);
  m.attr("PINOCCHIO_VERSION") = std::string(PINOCCHIO_VERSION);

  // Python faces of the compiled UAV controllers (csrc/uav.hpp), one call each, for the
  // tests' oracles (pinuam.control.se3.GeometricController, uav.HoverController)
  m.def("geometric_command",
        [](const Vec3& k_x, const Vec3& k_v, const Vec3& k_R, const Vec3& k_Omega, double mass,
           double g, const Mat3& B_J, const Vec3& W_p_ref, const Vec3& b1d, const Vec3& tau_trim,
           const VecX& q, const VecX& v, const Mat3& R) {
          if (q.size() < 3 || v.size() < 6) throw std::invalid_argument("q (>= 3) and v (>= 6)");
          const Geometric c{k_x, k_v, k_R, k_Omega, mass, g, B_J, W_p_ref, b1d, tau_trim};
          return c.command(q, v, R);
        });

  // Python face of the compiled allocation (csrc/allocation.hpp), for the tests' oracle
  // (pinuam.actuation.allocation.Allocator.allocate): (thrusts, saturated)
  m.def("allocate",
        [](const MatX& A, const Vec6& W, const VecX& lb, const VecX& ub, const Vec6& w) {
          bool saturated = false;
          const VecX T = pinuam::Allocator(A, W, lb, ub).allocate(w, &saturated);
          return py::make_tuple(T, saturated);
        });

  py::class_<Dynamics, std::shared_ptr<Dynamics>>(m, "Dynamics")
      .def(py::init<const std::vector<std::string>&, const std::vector<int>&,
                    const std::vector<Eigen::Matrix4d>&, const std::vector<Vec3>&,
                    const std::vector<double>&, const std::vector<Vec3>&,
                    const std::vector<Mat3>&, const Vec3&, int, const Eigen::Matrix4d&,
                    const VecX&>())
      .def("aba", &Dynamics::aba)
      .def("step", &Dynamics::step, py::arg("q"), py::arg("v"), py::arg("tau"), py::arg("B_f"),
           py::arg("h"), py::arg("integrator"));

  py::class_<FullPlant, std::shared_ptr<FullPlant>>(m, "FullPlant")
      .def(py::init<>())
      .def_readwrite("dyn", &FullPlant::dyn)
      .def_readwrite("n_sub", &FullPlant::n_sub)
      .def_readwrite("h", &FullPlant::h)
      .def_readwrite("A", &FullPlant::A)
      .def_readwrite("demand_map", &FullPlant::demand_map)
      .def_readwrite("lb", &FullPlant::lb)
      .def_readwrite("ub", &FullPlant::ub)
      .def_readwrite("alpha_up", &FullPlant::alpha_up)
      .def_readwrite("alpha_down", &FullPlant::alpha_down)
      .def_readwrite("vel_lim", &FullPlant::vel_lim)
      .def_readwrite("eff_lim", &FullPlant::eff_lim)
      .def_readwrite("v_min", &FullPlant::v_min)
      .def_readwrite("kp", &FullPlant::kp)
      .def_readwrite("kd", &FullPlant::kd)
      .def_readwrite("c_base", &FullPlant::c_base)
      .def_readwrite("allocate", &FullPlant::allocate)
      .def("set_allocator",
           [](FullPlant& P, const MatX& A, const Vec6& W, const VecX& lb, const VecX& ub) {
             P.allocator = pinuam::Allocator(A, W, lb, ub);
             P.compiled_allocation = true;
           })
      .def_readwrite("wind", &FullPlant::wind)
      .def_readwrite("rotor_thrust", &FullPlant::r_thrust)
      .def_readwrite("rotor_thrust_cmd", &FullPlant::r_thrust_cmd)
      .def_readwrite("rotor_thrust_setpoint", &FullPlant::r_thrust_sp)
      .def_readwrite("joint_torque", &FullPlant::r_tau)
      .def_readwrite("joint_torque_cmd", &FullPlant::r_tau_cmd)
      .def_readwrite("joint_rate_cmd", &FullPlant::r_rate_cmd)
      .def_readwrite("B_f_ext_rows", &FullPlant::r_f_ext)
      .def_readwrite("a_rows", &FullPlant::r_a)
      .def_readwrite("quat_rows", &FullPlant::r_quat)
      .def_readwrite("nu_rows", &FullPlant::r_nu)
      .def_readwrite("B_f_applied_rows", &FullPlant::r_f_applied)
      .def_readwrite("joint_servo_torque", &FullPlant::r_tau_servo)
      .def_readwrite("joint_stop_torque", &FullPlant::r_tau_stop)
      .def_readwrite("joint_friction_torque", &FullPlant::r_tau_fric)
      .def_readwrite("rk4", &FullPlant::rk4)
      .def("set_joints",
           [](FullPlant& P, const VecX& lower, const VecX& upper, const VecX& k_stop,
              const VecX& d_stop, const VecX& damping, const VecX& friction, double v_s) {
             P.passive = pinuam::PassiveJoints{lower, upper, k_stop, d_stop, damping, friction, v_s};
           })
      .def_readonly("tau_servo", &FullPlant::tau_servo)
      .def_readonly("tau_stop", &FullPlant::tau_stop)
      .def_readonly("tau_fric", &FullPlant::tau_fric)
      .def_readwrite("thrust", &FullPlant::thrust)
      .def_readwrite("q_ref", &FullPlant::q_ref)
      .def_readwrite("qd_cmd_prev", &FullPlant::qd_cmd_prev)
      .def_readwrite("B_f_ext", &FullPlant::B_f_ext)
      .def_readwrite("B_f_applied", &FullPlant::B_f_applied)
      .def_readonly("tau", &FullPlant::tau)
      .def_readonly("tau_cmd", &FullPlant::tau_cmd)
      .def_readonly("qd_raw", &FullPlant::qd_raw)
      .def_readonly("hold_f", &FullPlant::hold_f)
      .def_readonly("hold_sp", &FullPlant::hold_sp)
      .def_readonly("hold_qd", &FullPlant::hold_qd)
      .def_readonly("q_end", &FullPlant::q_end)
      .def_readonly("v_end", &FullPlant::v_end)
      .def_readonly("steps", &FullPlant::steps)
      .def_readonly("touched", &FullPlant::touched);

  py::class_<Run>(m, "Run")
      .def(py::init<>())
      .def_readwrite("full", &Run::full)
      .def_readwrite("observe", &Run::observe)
      .def_readwrite("ik", &Run::ik)
      .def_readwrite("objective", &Run::objective)
      .def_readwrite("uav", &Run::uav)
      .def_readwrite("Q", &Run::Q)
      .def_readwrite("V", &Run::V)
      .def_readwrite("A", &Run::A)
      .def_readwrite("F", &Run::F)
      .def_readwrite("EE", &Run::EE)
      .def_readwrite("PG", &Run::PG)
      .def_readwrite("W_v_des", &Run::W_v_des)
      .def_readwrite("W_p_des", &Run::W_p_des)
      .def_readwrite("joint_torque", &Run::TAU)
      .def_readwrite("n_steps", &Run::n_steps)
      .def_readwrite("end_reason", &Run::end_reason)
      .def_readwrite("dt", &Run::dt)
      .def_property(
          "planar_uav", [](const Run& r) { return r.pid.planar; },
          [](Run& r, bool planar) { r.pid.planar = planar; })
      .def("set_gains",
           [](Run& r, const std::vector<double>& z, const std::vector<double>& pitch,
              const std::vector<double>& roll, const std::vector<double>& yaw) {
             auto set = [](Pid& p, const std::vector<double>& g) {
               if (g.size() != 3) throw std::invalid_argument("gains are (kP, kD, kI)");
               p = Pid{g[0], g[1], g[2]};
             };
             set(r.pid.z, z);
             set(r.pid.pitch, pitch);
             set(r.pid.roll, roll);
             set(r.pid.yaw, yaw);
           })
      .def("set_hover",
           [](Run& r, double hover_thrust, double z_ref, const Vec3& trim) {
             r.pid.hover_thrust = hover_thrust;
             r.pid.z_ref = z_ref;
             for (int i = 0; i < 3; ++i) r.pid.tau_trim[i] = trim[i];
           })
      .def("set_integrators",
           [](Run& r, double z, double roll, double pitch, double yaw) {
             r.pid.int_z = z;
             r.pid.int_roll = roll;
             r.pid.int_pitch = pitch;
             r.pid.int_yaw = yaw;
           })
      .def("integrators",
           [](const Run& r) {
             return py::make_tuple(r.pid.int_z, r.pid.int_roll, r.pid.int_pitch, r.pid.int_yaw);
           })
      .def("set_geometric",
           [](Run& r, const Vec3& k_x, const Vec3& k_v, const Vec3& k_R, const Vec3& k_Omega,
              double mass, double g, const Mat3& B_J, const Vec3& W_p_ref, const Vec3& b1d,
              const Vec3& tau_trim) {
             r.se3 = true;
             r.geometric = Geometric{k_x, k_v, k_R, k_Omega, mass, g, B_J, W_p_ref, b1d, tau_trim};
           })
      .def_readwrite("cos_tilt", &Run::cos_tilt)
      .def_readwrite("max_joint_speed", &Run::max_joint_speed)
      .def_readwrite("max_ee_error", &Run::max_ee_error)
      .def_readwrite("max_uav_translation", &Run::max_uav_translation)
      .def_readonly("k", &Run::k)
      .def_readonly("reason", &Run::reason)
      .def_readonly("last", &Run::last);

  py::class_<Loop>(m, "Loop")
      .def(py::init<const std::vector<std::string>&, const std::vector<int>&,
                    const std::vector<Eigen::Matrix4d>&, const std::vector<Vec3>&,
                    const std::vector<double>&, const std::vector<Vec3>&,
                    const std::vector<Mat3>&, const Vec3&, int, const Eigen::Matrix4d&,
                    const VecX&, int, const Vec3&, const std::vector<int>&, int, double,
                    const std::vector<int>&, bool, double, int, double, double>())
      .def_property_readonly("nq", &Loop::nq)
      .def_property_readonly("nv", &Loop::nv)
      .def("evaluate", &Loop::evaluate)
      .def("set_generalized", &Loop::set_generalized)
      .def("generalized", &Loop::generalized)
      .def("views", [](py::object self) { return self.cast<Loop&>().views(self); })
      .def("set_stop_class", &Loop::set_stop_class)
      .def(
          "run_batch",
          [](Loop& loop, std::vector<Run*> runs, int block) { loop.run_batch(runs, block); },
          py::arg("runs"), py::arg("block") = 32)
      .def(
          "begin", [](Loop& loop, std::vector<Run*> runs) { loop.begin(runs); }, py::arg("runs"))
      .def(
          "advance",
          [](Loop& loop, std::vector<Run*> runs, long long n, int block) {
            loop.advance(runs, n, block);
          },
          py::arg("runs"), py::arg("n"), py::arg("block") = 32);
}
