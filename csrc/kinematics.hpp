// Body-frame kinematics of the state k-1 (pinuam.kinematics.BodyKinematics.updater): one
// FK pass, the EE Jacobian (LOCAL_WORLD_ALIGNED at the identity base = B), the EE
// position, the arm's subtree CoM and its Jacobian. The configuration's base sits at the
// identity, so Pinocchio's world frame is B. Its buffers are allocated once (Loop.views()
// hands Python read-only arrays over them): every later assignment keeps their size.
#pragma once

#include "common.hpp"
#include "model.hpp"

struct BodyKinematics {
  const Model& model;
  Data& data;  // the loop's Data of model (shared with the parts that run after this one)
  pin::FrameIndex fid;
  pin::JointIndex root;  // the arm's first joint: its subtree is the arm
  Vec3 c_base;           // the base body's CoG in B, subtracted from the arm's CoM
  bool has_c;
  int n;        // arm joints
  VecX q_body;  // q with the base at the identity
  Mat6X B_J;    // EE Jacobian in B (6 x nv): linear rows 0-2, angular rows 3-5
  Mat3X B_J_G;  // Jacobian of B_p_G (3 x nv)
  Vec3 B_r_EE = Vec3::Zero(), B_p_G = Vec3::Zero();  // [m]

  BodyKinematics(const Model& m, Data& d, pin::FrameIndex ee, int arm_root, const Vec3& c)
      : model(m),
        data(d),
        fid(ee),
        root(static_cast<pin::JointIndex>(arm_root)),
        c_base(c),
        has_c(c.cwiseAbs().maxCoeff() != 0.0),
        n(m.nv - 6),
        q_body(pin::neutral(m)),
        B_J(Mat6X::Zero(6, m.nv)),
        B_J_G(Mat3X::Zero(3, m.nv)) {}

  // The kinematics at q (its arm angles; the base is ignored). data.com[root] is in
  // WORLD = B after jacobianSubtreeCenterOfMass.
  void update(const VecX& q) {
    q_body.tail(n) = q.tail(n);
    pin::computeJointJacobians(model, data, q_body);
    B_J.setZero();  // Python hands Pinocchio fresh zero matrices: the calls add into them
    B_J_G.setZero();
    pin::getFrameJacobian(model, data, fid, pin::LOCAL_WORLD_ALIGNED, B_J);
    B_r_EE = pin::updateFramePlacement(model, data, fid).translation();
    pin::jacobianSubtreeCenterOfMass(model, data, root, B_J_G);
    B_p_G = has_c ? Vec3(data.com[root] - c_base) : Vec3(data.com[root]);
  }
};
