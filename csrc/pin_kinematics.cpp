// Pinocchio's joint Jacobians and subtree CoM Jacobians for Model/Data, compiled once here:
// the other units call these overloads (csrc/pin_instances.hpp), each of which calls
// Pinocchio's template (the `<>` keeps the overload itself out of the lookup).
#include "pin_types.hpp"

namespace pinocchio {
const Mat6X& computeJointJacobians(const ::Model& model, ::Data& data,
                                   const Eigen::MatrixBase<VecX>& q) {
  return computeJointJacobians<>(model, data, q);
}
void jacobianSubtreeCenterOfMass(const ::Model& model, ::Data& data, const JointIndex& root,
                                 const Eigen::MatrixBase<Mat3X>& res) {
  jacobianSubtreeCenterOfMass<>(model, data, root, res);
}
void jacobianSubtreeCenterOfMass(const ::Model& model, ::Data& data,
                                 const Eigen::MatrixBase<VecX>& q, const JointIndex& root,
                                 const Eigen::MatrixBase<Mat3X>& res) {
  jacobianSubtreeCenterOfMass<>(model, data, q, root, res);
}
}  // namespace pinocchio
