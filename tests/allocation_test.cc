// No heap allocation in the integrator's step loop: this binary counts every
// heap allocation (tests/counting_allocator.h: operator new, and malloc where
// it can) while a simulation runs. Radau's Advance on a solution with reserved capacity must
// allocate nothing; a whole Simulate must allocate the same handful of blocks
// (breakpoints, modes, the reserved segment vector) whatever its step count.
#include <cmath>
#include <cstdlib>

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "scaratune/model/urdf.h"
#include "scaratune/simulation/simulator.h"
#include "counting_allocator.h"

namespace scaratune {
namespace {

SCARATUNE_COUNTER_SELF_TESTS(AllocationTest)

using Jet12 = ceres::Jet<double, 12>;

using counting_allocator::Counting;

// The paper's hybrid step through one Radau Advance per breakpoint interval,
// driven by hand so that the counting window holds only the step loops.
template <typename T>
long AllocationsInAdvance(const ControllerParams<T>& controller, const ScenarioOptions& scenario, double rtol,
                          long* steps, const ControllerModel& model = ModelType::kPaper) {
  SimulationOptions options;
  options.integrator.rtol = rtol;
  options.integrator.atol = 1e-3 * rtol;
  ClosedLoop<T> loop(model, controller, scenario);
  const std::vector<double> breaks = Breakpoints(scenario, ControllerValues(controller), options.duration);
  std::vector<DiscreteState<T>> modes(breaks.size());
  DenseSolution<T, 4> solution;
  solution.segments.reserve(100000);
  SolverStats stats;
  Radau5Integrator<T, 4> integrator(options.integrator);
  Vec4<T> x = Vec4<T>::Zero();
  long n = 0;
  {
    Counting counting;
    for (std::size_t b = 0; b + 1 < breaks.size(); ++b) {
      modes[b].t1 = T(controller.t1);
      loop.SetMode(&modes[b]);
      const AdvanceResult r = integrator.Advance(loop, breaks[b], breaks[b + 1], static_cast<int>(b), &x, &solution,
                                                 &stats);
      EXPECT_EQ(r.status, SolverStatus::kOk) << r.message;
    }
    n = counting.count();
  }
  *steps = stats.accepted_steps;
  return n;
}

TEST(AllocationTest, RadauStepLoopAllocatesNothing) {
  for (ControllerType type : {ControllerType::kHybrid, ControllerType::kPch, ControllerType::kBackstepping}) {
    ControllerParams<double> c;
    c.type = type;
    for (ReferenceType ref : {ReferenceType::kStep, ReferenceType::kCosine}) {
      ScenarioOptions s;
      s.reference.type = ref;
      for (double rtol : {1e-6, 1e-9}) {
        long steps = 0;
        EXPECT_EQ(AllocationsInAdvance(c, s, rtol, &steps), 0) << ToString(type) << " rtol " << rtol;
        EXPECT_GT(steps, 100);  // a real run, not a trivial one
      }
    }
  }
}

TEST(AllocationTest, JetStepLoopAllocatesNothing) {
  ControllerParams<Jet12> c = CastGains<Jet12>(ControllerParams<double>());
  c.T_C.v(11) = 1.0;
  c.backstepping.k1(0).v(0) = 1.0;
  long steps = 0;
  EXPECT_EQ(AllocationsInAdvance(c, ScenarioOptions(), 1e-6, &steps), 0);
  EXPECT_GT(steps, 100);
}

// The same on a URDF robot (the paper's SCARA with gravity along its axes, so
// that g(q) is computed and zero) as plant and controller model, and as the
// plant only: the chain's dynamics and laws run on fixed-size storage.
TEST(AllocationTest, RobotStepLoopAllocatesNothing) {
  UrdfRobot robot;
  robot.chain = ReadUrdfChain(std::string(SCARATUNE_SOURCE_DIR) + "/data/robots/paper_scara.urdf");
  const auto shared = std::make_shared<const UrdfRobot>(robot);
  ScenarioOptions s;
  s.plant.robot = shared;
  ControllerParams<double> c;
  for (const ControllerModel& model : {ControllerModel(shared), ControllerModel(ModelType::kConsistent)}) {
    long steps = 0;
    EXPECT_EQ(AllocationsInAdvance(c, s, 1e-6, &steps, model), 0);
    EXPECT_GT(steps, 100);
  }
  ControllerParams<Jet12> cj = CastGains<Jet12>(c);
  cj.T_C.v(11) = 1.0;
  long steps = 0;
  EXPECT_EQ(AllocationsInAdvance(cj, s, 1e-6, &steps, ControllerModel(shared)), 0);
  EXPECT_GT(steps, 100);
}

// A whole Simulate: its allocations are set-up (breakpoints, the reserved mode
// and segment vectors, blend_starts), the same for 4× the steps.
TEST(AllocationTest, SimulateAllocationsDoNotGrowWithSteps) {
  const ControllerParams<double> c;
  const ScenarioOptions s;
  long counts[2] = {0, 0};
  long steps[2] = {0, 0};
  const double rtols[2] = {1e-6, 1e-8};
  for (int i = 0; i < 2; ++i) {
    SimulationOptions o;
    o.integrator.rtol = rtols[i];
    o.integrator.atol = 1e-3 * rtols[i];
    Counting counting;
    const SimulationResult<double> r = Simulate<double>(ModelType::kPaper, c, s, o);
    counts[i] = counting.count();
    steps[i] = r.stats.accepted_steps;
    ASSERT_EQ(r.status, SolverStatus::kOk);
    // The test relies on the run fitting the reserved segment vector: no more
    // segments than were reserved, and the capacity still the reserved one (a
    // reallocation would have grown it).
    ASSERT_LE(r.solution.segments.size(), kReservedSegments);
    ASSERT_EQ(r.solution.segments.capacity(), kReservedSegments);
  }
  EXPECT_GT(steps[1], 2 * steps[0]);
  EXPECT_EQ(counts[0], counts[1]) << "steps " << steps[0] << " and " << steps[1];
  EXPECT_LE(counts[0], 12);
}

}  // namespace
}  // namespace scaratune
