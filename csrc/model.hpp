// The Pinocchio model of the compiled loop, rebuilt from its joints, inertias and EE
// frame (pinuam/sim/fast.py exports them), header-only: no Pinocchio library is linked,
// so the extension depends on the pip Pinocchio's headers only at build time.
#pragma once

#include "common.hpp"
#include "integrators.hpp"

// ------------------------------------------------------------------------------ model
// Rebuild a Pinocchio model from its joints (1..njoints-1), their inertias and the EE
// frame. kinds: Pinocchio's shortname() of each joint.
struct ModelBuilder {
  static Model build(const std::vector<std::string>& kinds, const std::vector<int>& parents,
                     const std::vector<Eigen::Matrix4d>& placements, const std::vector<Vec3>& axes,
                     const std::vector<double>& masses, const std::vector<Vec3>& levers,
                     const std::vector<Mat3>& inertias, const Vec3& gravity, int ee_parent,
                     const Eigen::Matrix4d& ee_placement, const VecX& armature,
                     pin::FrameIndex& fid) {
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

// What the loop's Data holds from its last CRBA: the arm angles it was run at (valid).
// CRBA in LOCAL convention does not depend on the base's pose (it enters only the
// universe's composite inertia), so a part needing M and Ycrb[1] at the same arm angles
// in the same step reads them instead of running CRBA again.
struct CrbaStamp {
  VecX arm;
  bool valid = false;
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
