// No heap allocation in the n-joint laws (chain_laws.h): this program counts
// every heap allocation while the model terms and the three laws run on the
// six-axis arm, in double, with Jet gains on a double state, and with a Jet
// state (tests/counting_allocator.h: operator new, and malloc where it can,
// since Eigen's dynamic-size matrices allocate with std::malloc).
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <type_traits>

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "scaratune/model/chain_laws.h"
#include "scaratune/model/urdf.h"
#include "counting_allocator.h"

namespace scaratune {
namespace chain_laws_allocation_test {

SCARATUNE_COUNTER_SELF_TESTS(ChainLawsAllocation)

using counting_allocator::Counting;

const Eigen::Vector3d kGravity(0.0, 0.0, -9.81);

// Gains of scalar G and a state of scalar T for the chain (made before counting).
template <typename G>
ChainControllerParams<G> Gains(int n) {
  ChainControllerParams<double> c;
  c.backstepping.k1 = JointVector<double>::Constant(n, 10.0);
  c.backstepping.k2 = JointVector<double>::Constant(n, 50.0);
  c.pch.KP = JointVector<double>::Constant(n, 100.0);
  c.pch.KD = JointVector<double>::Constant(n, 5.0);
  c.pch.a = MdEntries<double>::Zero(MdEntryCount(n));
  for (int i = 0, k = 0; i < n; k += n - i, ++i) c.pch.a(k) = 0.1 * (i + 1);  // diagonal entries
  return CastGains<G>(c);
}

// The terms and every law once; the count of their allocations.
template <typename T, typename G>
long AllocationsOfEachLaw(const Chain& chain) {
  const int n = chain.dof();
  const ChainControllerParams<G> c = Gains<G>(n);
  ChainControllerInput<T> in;
  in.q.resize(n);
  in.dq.resize(n);
  for (int i = 0; i < n; ++i) {
    in.q(i) = T(0.1 * i + 0.3);
    in.dq(i) = T(0.5 - 0.2 * i);
  }
  in.ref.qd = JointVector<double>::Constant(n, 0.2);
  in.ref.dqd = JointVector<double>::Constant(n, -0.1);
  in.ref.ddqd = JointVector<double>::Constant(n, 0.4);
  using R = Promoted<T, G>;
  JointVector<R> tau(n);
  Counting counting;
  const ChainModelTerms<T> terms = EvaluateChainModel(chain, in.q, in.dq, kGravity);
  tau = ChainBacksteppingTorque(terms, c.backstepping, in);
  tau += ChainPchTorque(terms, c.pch, in);
  tau += ChainControllerTorque(terms, c, 0.5, c.t1, in);
  tau += ChainControllerTorque(terms, c, 0.0, c.t1, in);  // before t1
  if constexpr (std::is_same<T, G>::value) {
    tau += ChainBacksteppingTorque(chain, kGravity, c.backstepping, in);
    tau += ChainPchTorque(chain, kGravity, c.pch, in);
    tau += ChainControllerTorque(chain, kGravity, c, 0.5, c.t1, in);
  }
  return counting.count();
}

TEST(ChainLawsAllocation, LawsAllocateNothing) {
  const Chain chain = ReadUrdfChain(std::string(SCARATUNE_SOURCE_DIR) + "/data/robots/ur5_like.urdf");
  using Jet12 = ceres::Jet<double, 12>;
  using Jet46 = ceres::Jet<double, 46>;
  EXPECT_EQ((AllocationsOfEachLaw<double, double>(chain)), 0);
  EXPECT_EQ((AllocationsOfEachLaw<double, Jet46>(chain)), 0);
  EXPECT_EQ((AllocationsOfEachLaw<Jet12, Jet12>(chain)), 0);
  EXPECT_EQ((AllocationsOfEachLaw<Jet12, double>(chain)), 0);
}

// The counter sees allocations made inside the laws' calls: a state of the
// wrong length throws, and the exception's message is on the heap.
TEST(ChainLawsAllocation, CounterSeesTheLawsThrowing) {
  const Chain chain = ReadUrdfChain(std::string(SCARATUNE_SOURCE_DIR) + "/data/robots/ur5_like.urdf");
  const ChainControllerParams<double> c = Gains<double>(6);
  ChainControllerInput<double> in;
  in.q = JointVector<double>::Zero(6);
  in.dq = JointVector<double>::Zero(5);  // wrong length
  in.ref.qd = in.ref.dqd = in.ref.ddqd = JointVector<double>::Zero(6);
  long count = 0;
  {
    Counting counting;
    try {
      ChainBacksteppingTorque(chain, kGravity, c.backstepping, in);
    } catch (const std::invalid_argument&) {
    }
    count = counting.count();
  }
  EXPECT_GT(count, 0);
}

}  // namespace chain_laws_allocation_test
}  // namespace scaratune
