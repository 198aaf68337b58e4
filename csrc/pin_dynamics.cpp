// Pinocchio's dynamics (ABA, CRBA, RNEA, nonLinearEffects) for Model/Data, compiled once
// here: the other units call these overloads (csrc/pin_instances.hpp), each of which calls
// Pinocchio's template (the `<>` keeps the overload itself out of the lookup).
#include "pin_types.hpp"

namespace pinocchio {
const VecX& aba(const ::Model& model, ::Data& data, const Eigen::MatrixBase<VecX>& q,
                const Eigen::MatrixBase<VecX>& v, const Eigen::MatrixBase<VecX>& tau,
                const ForceVector& fext, const Convention convention) {
  return aba<>(model, data, q, v, tau, fext, convention);
}
const MatX& crba(const ::Model& model, ::Data& data, const Eigen::MatrixBase<VecX>& q,
                 const Convention convention) {
  return crba<>(model, data, q, convention);
}
const VecX& rnea(const ::Model& model, ::Data& data, const Eigen::MatrixBase<VecX>& q,
                 const Eigen::MatrixBase<VecX>& v, const Eigen::MatrixBase<VecX>& a) {
  return rnea<>(model, data, q, v, a);
}
const VecX& nonLinearEffects(const ::Model& model, ::Data& data, const Eigen::MatrixBase<VecX>& q,
                             const Eigen::MatrixBase<VecX>& v) {
  return nonLinearEffects<>(model, data, q, v);
}
}  // namespace pinocchio
