// The compiled loop's common ground: the headers, the type aliases every part uses, the
// stop codes (pinuam.sim.fast.REASONS) and the helpers that bind numpy rows.
//
// Frames: B_ quantities are in the UAV body frame; Pinocchio's free-flyer velocity
// v[0:6] is the LOCAL base twist (in B). SI units throughout.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "pin_types.hpp"

namespace py = pybind11;

using CArray = py::array_t<double, py::array::c_style>;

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
inline const char* const REASON_NAMES[] = {
    "",         "joint_speed", "uav_translation", "ee_error",
    "singular", "diverged",    "joint_limit",     "interrupted"};

enum Eq17 : int { EQ17_FULL = 0, EQ17_NO_OMEGA = 1, EQ17_NO_ROTATION = 2, EQ17_NO_BASE = 3 };

// A writable C-contiguous float64 array of the given shape, or an error naming it.
inline double* rows_of(CArray& a, py::ssize_t rows, py::ssize_t cols, const char* name) {
  if (a.ndim() != 2 || a.shape(0) < rows || a.shape(1) != cols)
    throw std::invalid_argument(std::string(name) + " must be a C-contiguous float64 array of (" +
                                std::to_string(rows) + ", " + std::to_string(cols) + ")");
  if (!a.writeable()) throw std::invalid_argument(std::string(name) + " must be writeable");
  return a.mutable_data();
}

inline pin::SE3 se3_of(const Eigen::Ref<const Eigen::Matrix4d>& M) {
  return pin::SE3(Mat3(M.topLeftCorner<3, 3>()), Vec3(M.topRightCorner<3, 1>()));
}
