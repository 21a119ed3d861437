// No heap allocation in the fixed-size dynamics (rigid_body_dynamics.h): this
// program replaces the global operator new (all forms) with a counting one,
// as tests/allocation_test.cc does, and counts while the algorithms run on
// the six-axis arm, in double and in Jets. The dynamic-size path must show up
// in the count, or the counter sees nothing.
#include <atomic>
#include <cstdlib>
#include <new>

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "scaratune/model/rigid_body_dynamics.h"
#include "scaratune/model/urdf.h"

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};

void* Allocate(std::size_t size, std::size_t alignment) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (size == 0) size = 1;
  void* p = nullptr;
  if (alignment <= alignof(std::max_align_t)) {
    p = std::malloc(size);
  } else if (posix_memalign(&p, alignment, size) != 0) {
    p = nullptr;
  }
  if (!p) throw std::bad_alloc();
  return p;
}
}  // namespace

void* operator new(std::size_t size) { return Allocate(size, 0); }
void* operator new[](std::size_t size) { return Allocate(size, 0); }
void* operator new(std::size_t size, std::align_val_t a) { return Allocate(size, static_cast<std::size_t>(a)); }
void* operator new[](std::size_t size, std::align_val_t a) { return Allocate(size, static_cast<std::size_t>(a)); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return Allocate(size, 0);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return Allocate(size, 0);
  } catch (...) {
    return nullptr;
  }
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace scaratune {
namespace rigid_body_dynamics_allocation_test {

class Counting {
 public:
  Counting() {
    g_allocations = 0;
    g_counting = true;
  }
  ~Counting() { g_counting = false; }
  long count() const { return g_allocations.load(); }
};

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

TEST(RigidBodyDynamicsAllocation, CounterSeesAllocations) {
  long n = 0;
  {
    Counting c;
    // Through a volatile pointer, or the compiler may elide the pair.
    int* volatile p = new int(3);
    delete p;
    n = c.count();
  }
  EXPECT_EQ(n, 1);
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
