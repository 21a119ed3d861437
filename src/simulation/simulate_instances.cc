// The Simulate<T> that simulator.h declares extern, compiled once for the
// library and everything that links it. A translation unit of its own, out of
// the unity batches (CMakeLists.txt): in a batch of 16 sources GCC's inliner
// runs into its unit-growth limits, and the closed loop's Radau IIA steps came
// out about 20 % slower (dynamics_bench's BM_ScaraPaths, 0.49 against 0.40 ms;
// a whole tuning study 10 % slower).
#include "scaratune/simulation/simulator.h"

namespace scaratune {

#define SCARATUNE_SIMULATE_DEFINITION(...)                                                                    \
  template SimulationResult<__VA_ARGS__> Simulate(const ControllerModel&, const ControllerParams<__VA_ARGS__>&, \
                                                  const ScenarioOptions&, const SimulationOptions&);
SCARATUNE_SIMULATE_SCALARS(SCARATUNE_SIMULATE_DEFINITION)
#undef SCARATUNE_SIMULATE_DEFINITION

}  // namespace scaratune
