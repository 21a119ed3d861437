// cluster.h without MPI: Join refuses a multi-process launch (N copies of
// one study would race for one output folder) and gives null otherwise.
#include "scaratune/evaluation/cluster.h"

#include <cstdlib>
#include <stdexcept>
#include <string>

namespace scaratune {

struct Cluster::Impl {
  ClusterStats stats;
};

bool HaveMpi() { return false; }

std::unique_ptr<Cluster> Cluster::Join(int*, char***) {
  const char* size = std::getenv("OMPI_COMM_WORLD_SIZE");
  if (!size) size = std::getenv("PMI_SIZE");
  if (LaunchedByMpiLauncher() && size && std::atoi(size) > 1) {
    throw std::runtime_error("this scaratune was built without MPI (configure with Open MPI installed); "
                             "run it without mpirun/srun");
  }
  return nullptr;
}

Cluster::Cluster(int rank, int size) : impl_(std::make_unique<Impl>()), rank_(rank), size_(size) {}
Cluster::~Cluster() = default;
std::string Cluster::Agree(const std::string&) { return ""; }
std::optional<int> Cluster::Serve(int) { return std::nullopt; }
std::shared_ptr<RunExecutor> Cluster::Executor(int threads, const std::atomic<bool>*) {
  return std::make_shared<ThreadExecutor>(threads);
}
std::vector<std::string> Cluster::LostWorkers() const { return {}; }
const ClusterStats& Cluster::stats() const { return impl_->stats; }

}  // namespace scaratune
