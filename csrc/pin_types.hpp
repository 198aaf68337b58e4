// The compiled loop's Pinocchio ground, with no pybind11: Pinocchio's headers, the Eigen
// aliases, the joint collection and the Model/Data types, and the algorithms' instances
// (pin_instances.hpp). common.hpp includes it; the units that compile the algorithms
// (pin_dynamics.cpp, pin_kinematics.cpp) include only it.
#pragma once

#include <memory>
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

namespace pin = pinocchio;

using VecX = Eigen::VectorXd;
using MatX = Eigen::MatrixXd;
using Mat3X = Eigen::Matrix<double, 3, Eigen::Dynamic>;
using Mat6X = Eigen::Matrix<double, 6, Eigen::Dynamic>;
using Vec3 = Eigen::Vector3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat3 = Eigen::Matrix3d;
using Mat6 = Eigen::Matrix<double, 6, 6>;
// the external forces of ABA, one per joint (Pinocchio 4 takes a plain std::vector)
using ForceVector = std::vector<pin::Force>;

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
  typedef boost::variant<
      JointModelRX, JointModelRY, JointModelRZ, JointModelFreeFlyer, JointModelRevoluteUnaligned,
      JointModelPX, JointModelPY, JointModelPZ, JointModelPrismaticUnaligned,
      boost::recursive_wrapper<pin::JointModelMimicTpl<Scalar, Options, UamJointCollectionTpl>>>
      JointModelVariant;
  typedef boost::variant<
      pin::JointDataRevoluteTpl<Scalar, Options, 0>, pin::JointDataRevoluteTpl<Scalar, Options, 1>,
      pin::JointDataRevoluteTpl<Scalar, Options, 2>, pin::JointDataFreeFlyerTpl<Scalar, Options>,
      pin::JointDataRevoluteUnalignedTpl<Scalar, Options>,
      pin::JointDataPrismaticTpl<Scalar, Options, 0>,
      pin::JointDataPrismaticTpl<Scalar, Options, 1>,
      pin::JointDataPrismaticTpl<Scalar, Options, 2>,
      pin::JointDataPrismaticUnalignedTpl<Scalar, Options>,
      boost::recursive_wrapper<pin::JointDataMimicTpl<Scalar, Options, UamJointCollectionTpl>>>
      JointDataVariant;
};

using Model = pin::ModelTpl<double, 0, UamJointCollectionTpl>;
using Data = pin::DataTpl<double, 0, UamJointCollectionTpl>;

// the algorithms for Model/Data are compiled in their own units (the list, its rules)
#include "pin_instances.hpp"  // IWYU pragma: export
