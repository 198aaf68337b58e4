// The Pinocchio algorithms the parts call for Model/Data, compiled once, in their own
// translation units: csrc/pin_dynamics.cpp (ABA, CRBA, RNEA, nonLinearEffects) and
// csrc/pin_kinematics.cpp (joint Jacobians, subtree CoM Jacobians). Splitting them off
// lowers the memory and time of the other units' compile (docs/speed.md, Installing).
//
// How: each is declared here as a plain (non-template) overload in namespace pinocchio
// with exactly the argument types the parts pass. A call such as pin::aba(model, data, q,
// v, tau, fext) then resolves to the overload (a non-template wins over a template
// specialization of equal rank), so the calling unit neither instantiates nor inlines
// Pinocchio's template; the overload's definition calls the template (pin::aba<>(...)).
// `extern template` is not enough: GCC still instantiates such templates at -O3 to inline
// them. A call with other types (an expression such as q.tail(n), a Ref) falls back to
// the template and compiles it in the caller's unit: check with `nm -C` on the objects
// that the pinocchio::impl:: symbols are in these two units only. A new combination gets
// one line here and one definition in the matching .cpp.
//
// Included by pin_types.hpp right after Model and Data are defined.
#pragma once

// ::Model, ::Data: inside namespace pinocchio, Model and Data name its default model
namespace pinocchio {
// csrc/pin_dynamics.cpp
const VecX& aba(const ::Model& model, ::Data& data, const Eigen::MatrixBase<VecX>& q,
                const Eigen::MatrixBase<VecX>& v, const Eigen::MatrixBase<VecX>& tau,
                const ForceVector& fext, const Convention convention = Convention::LOCAL);
const MatX& crba(const ::Model& model, ::Data& data, const Eigen::MatrixBase<VecX>& q,
                 const Convention convention = Convention::LOCAL);
const VecX& rnea(const ::Model& model, ::Data& data, const Eigen::MatrixBase<VecX>& q,
                 const Eigen::MatrixBase<VecX>& v, const Eigen::MatrixBase<VecX>& a);
const VecX& nonLinearEffects(const ::Model& model, ::Data& data, const Eigen::MatrixBase<VecX>& q,
                             const Eigen::MatrixBase<VecX>& v);

// csrc/pin_kinematics.cpp
const Mat6X& computeJointJacobians(const ::Model& model, ::Data& data,
                                   const Eigen::MatrixBase<VecX>& q);
void jacobianSubtreeCenterOfMass(const ::Model& model, ::Data& data, const JointIndex& root,
                                 const Eigen::MatrixBase<Mat3X>& res);
void jacobianSubtreeCenterOfMass(const ::Model& model, ::Data& data,
                                 const Eigen::MatrixBase<VecX>& q, const JointIndex& root,
                                 const Eigen::MatrixBase<Mat3X>& res);
}  // namespace pinocchio
