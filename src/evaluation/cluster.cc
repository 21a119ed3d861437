// The parts of cluster.h that need no MPI; cluster_mpi.cc (built with MPI)
// or cluster_none.cc (without) holds the rest.
#include "scaratune/evaluation/cluster.h"

#include <cstdlib>
#include <stdexcept>

namespace scaratune {

using nlohmann::json;

bool LaunchedByMpiLauncher() {
  for (const char* var : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"}) {
    if (std::getenv(var)) return true;
  }
  return false;
}

json ClusterStats::ToJson() const {
  return {{"batches", batches},           {"requests", requests},
          {"chunks_sent", chunks_sent},   {"bytes_sent", bytes_sent},
          {"bytes_received", bytes_received}, {"mpi_time_s", mpi_time_s},
          {"message_time_s", message_time_s},
          {"wall_time_s", wall_time_s}, {"coordinator_idle_s", coordinator_idle_s},
          {"coordinator_runs", coordinator_runs},
          {"most_batches_at_once", most_batches_at_once}};
}

}  // namespace scaratune
