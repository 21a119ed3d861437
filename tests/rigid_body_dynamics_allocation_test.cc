// No heap allocation in the fixed-size dynamics (rigid_body_dynamics.h): this
// program counts every heap allocation (tests/counting_allocator.h: operator
// new, and malloc where it can) while the algorithms run on
// the six-axis arm, in double and in Jets. The dynamic-size path must show up
// in the count, or the counter sees nothing.
#include <cstdlib>

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "scaratune/model/rigid_body_dynamics.h"
#include "scaratune/model/urdf.h"
#include "counting_allocator.h"

namespace scaratune {
namespace rigid_body_dynamics_allocation_test {

SCARATUNE_COUNTER_SELF_TESTS(RigidBodyDynamicsAllocation)

using counting_allocator::Counting;

const Eigen::Vector3d kGravity(0.0, 0.0, -9.81);

// Every algorithm once, on vectors of the given storage; the count of their
// allocations (the chain and the inputs are made before counting starts).
template <typename T, int kMax>
long AllocationsOfOneOfEach(const Chain& chain) {
  const int n = chain.dof();
  JointVector<T, kMax> q(n), dq(n), ddq(n);
  for (int i = 0; i < n; ++i) {
    q(i) = T(0.1 * i + 0.3);
    dq(i) = T(0.5 - 0.2 * i);
    ddq(i) = T(0.7 * i - 1.0);
  }
  JointMatrix<T, kMax> M(n, n);
  JointVector<T, kMax> bias(n), out(n);
  Counting counting;
  M = MassMatrix(chain, q);
  bias = BiasForces(chain, q, dq, kGravity);
  out = GravityTorques(chain, q, kGravity);
  out = InverseDynamics(chain, q, dq, ddq, kGravity);
  out = dHdq(chain, q, dq, kGravity);
  MassMatrixAndBiasForces(chain, q, dq, kGravity, &M, &bias);
  return counting.count();
}

TEST(RigidBodyDynamicsAllocation, FixedSizeAlgorithmsAllocateNothing) {
  const Chain chain = ReadUrdfChain(std::string(SCARATUNE_SOURCE_DIR) + "/data/robots/ur5_like.urdf");
  EXPECT_EQ((AllocationsOfOneOfEach<double, kMaxFixedDof>(chain)), 0);
  EXPECT_EQ((AllocationsOfOneOfEach<ceres::Jet<double, 12>, kMaxFixedDof>(chain)), 0);
  EXPECT_EQ((AllocationsOfOneOfEach<ceres::Jet<double, 46>, kMaxFixedDof>(chain)), 0);
}

TEST(RigidBodyDynamicsAllocation, DynamicSizeAlgorithmsAllocate) {
  const Chain chain = ReadUrdfChain(std::string(SCARATUNE_SOURCE_DIR) + "/data/robots/ur5_like.urdf");
  EXPECT_GT((AllocationsOfOneOfEach<double, Eigen::Dynamic>(chain)), 0);
}

}  // namespace rigid_body_dynamics_allocation_test
}  // namespace scaratune
