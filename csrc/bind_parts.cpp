// The Python bindings of the parts' faces for the tests (the UAV controllers, the
// allocation, Dynamics), of FullPlant and of Run: csrc/fastloop.cpp's module calls
// bind_parts first (Loop's methods take Run). A translation unit of its own, so that the
// compile of the bindings and of the loop (csrc/fastloop.cpp) is split in two processes.
#include "full_plant.hpp"
#include "run.hpp"
#include "uav.hpp"

void bind_parts(py::module_& m);

void bind_parts(py::module_& m) {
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
                    const std::vector<double>&, const std::vector<Vec3>&, const std::vector<Mat3>&,
                    const Vec3&, int, const Eigen::Matrix4d&, const VecX&>())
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
      .def_readwrite("ff_damping", &FullPlant::ff_damping)
      .def_readwrite("ff_friction", &FullPlant::ff_friction)
      .def_readwrite("ff_v_s", &FullPlant::ff_v_s)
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
             P.passive =
                 pinuam::PassiveJoints{lower, upper, k_stop, d_stop, damping, friction, v_s};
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
}
