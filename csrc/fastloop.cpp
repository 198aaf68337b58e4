// pinuam._fastloop: the Section 3.2 loop with the paper's and the full plant, compiled
// (pinuam.sim.fast). This file holds the Python module and the Loop's bindings only (the
// other bindings are in bind_parts.cpp); each part of the loop is in its own header
// (docs/architecture.md, "Adding a compiled part"):
//
//   common.hpp       types, stop codes, array helpers
//   pin_types.hpp    Pinocchio's headers, the Eigen aliases, the joint collection, Model/Data
//   pin_instances.hpp  the Pinocchio algorithms compiled in their own translation units,
//                    pin_dynamics.cpp (ABA, CRBA, RNEA) and pin_kinematics.cpp (Jacobians)
//   model.hpp        ModelBuilder, Dynamics (the plant's bodies)
//   kinematics.hpp   BodyKinematics (EE Jacobian, EE position, subtree CoM, in B)
//   eq17.hpp         eq. 17 and its variants
//   uav.hpp          the hover PID (eq. 4-5) and the SE(3) controller
//   ik.hpp           eq. 9 / eq. 10 (MinNorm) and the generalized Jacobian's task
//   objectives.hpp   CogOffset (eq. 13-15)
//   paper_plant.hpp  the paper's plant (eq. 16/20)
//   allocation.hpp   the full plant's control allocation
//   full_plant.hpp   the full plant (rotors, servos, ABA, wind)
//   run.hpp          one run's inputs, settings, state and rows
//   recorder.hpp     the stop checks and the recorder
//   loop.hpp         the loop that composes them
//
// Translation units (setup.py, SOURCES): this file, bind_parts.cpp, pin_dynamics.cpp and
// pin_kinematics.cpp.
//
// The Python loop (pinuam.sim.loop._loop) is the reference; the tests hold the two
// within tolerances and compare each compiled part with its Python version.

#include "loop.hpp"

// csrc/bind_parts.cpp: its own translation unit, so that no compiler process needs 4 GB
void bind_parts(py::module_& m);

PYBIND11_MODULE(_fastloop, m) {
  m.doc() = "The Section 3.2 loop with the paper's plant, compiled (pinuam.sim.fast).";
  m.attr("EIGEN_VERSION") = std::to_string(EIGEN_WORLD_VERSION) + "." +
                            std::to_string(EIGEN_MAJOR_VERSION) + "." +
                            std::to_string(EIGEN_MINOR_VERSION);
  m.attr("PINOCCHIO_VERSION") = std::string(PINOCCHIO_VERSION);

  bind_parts(m);  // the parts' faces, FullPlant and Run (csrc/bind_parts.cpp)

  py::class_<Loop>(m, "Loop")
      .def(py::init<const std::vector<std::string>&, const std::vector<int>&,
                    const std::vector<Eigen::Matrix4d>&, const std::vector<Vec3>&,
                    const std::vector<double>&, const std::vector<Vec3>&, const std::vector<Mat3>&,
                    const Vec3&, int, const Eigen::Matrix4d&, const VecX&, int, const Vec3&,
                    const std::vector<int>&, int, double, const std::vector<int>&, bool, double,
                    int, double, double>())
      .def_property_readonly("nq", &Loop::nq)
      .def_property_readonly("nv", &Loop::nv)
      .def("evaluate", &Loop::evaluate)
      .def("set_generalized", &Loop::set_generalized)
      .def("add_objective", &Loop::add_objective)
      .def("objective_gradient", &Loop::objective_gradient)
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
