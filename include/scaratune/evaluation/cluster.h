// One study across the processes of an MPI job (mpirun, srun): rank 0, the
// coordinator, runs the search, the journal and every output file; every
// other rank, a worker, only simulates the runs it is sent. Batches are
// spread by ClusterExecutor (a RunExecutor, executor.h), so nothing above the
// Evaluator knows whether a batch ran on threads or on ranks.
//
// Scheduling: the coordinator cuts a batch into chunks of a few requests and
// hands the next chunk to whichever worker returns one (candidates differ in
// cost by 100×); between messages it simulates single runs itself. Records
// are put back in request order, so results do not depend on the rank count.
// Independent searches (RunExecutor::RunJobs: NLopt restarts, ε-constraint
// levels) run on threads of the coordinator whose batches queue for its main
// thread, the only one that calls MPI; their runs are spread the same way.
//
// A worker learns what to run from the task's description (RunTask::Describe),
// sent once per task, and rebuilds the task from it (RebuildRunTask). Before
// any evaluation every rank's study fingerprint is compared on the
// coordinator, so a rank that read another file is caught up front.
//
// Faults: when a worker dies, the launcher ends the job (Open MPI sends
// SIGTERM to the other ranks and SIGKILL a second later); the coordinator
// stops waiting, names the ranks that are gone, and writes what it has.
// Every evaluation finished before is in the journal.
//
// cluster_mpi.cc is built when CMake finds MPI (SCARATUNE_WITH_MPI), else
// cluster_none.cc. Join gives null when this process was not started by an
// MPI launcher, and then MPI is never initialised.
#pragma once

#include <atomic>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/evaluation/executor.h"

namespace scaratune {

// The ranks disagree (another study file on one node, a rank that cannot read it).
class ClusterError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// True if the environment says an MPI launcher started this process
// (Open MPI's OMPI_COMM_WORLD_SIZE, PMIx's PMIX_RANK, SLURM's PMI_RANK).
bool LaunchedByMpiLauncher();

// True if this build has the MPI executor.
bool HaveMpi();

struct ClusterStats {
  long batches = 0;
  long requests = 0;
  long chunks_sent = 0;
  long bytes_sent = 0;      // requests to workers
  long bytes_received = 0;  // records from workers
  double mpi_time_s = 0.0;  // coordinator time inside MPI calls
  double message_time_s = 0.0;  // coordinator time encoding chunks and decoding records (sends included)
  double wall_time_s = 0.0;  // coordinator time spreading batches
  double coordinator_idle_s = 0.0;  // of that, waiting for replies with nothing to run
  long coordinator_runs = 0;  // runs the coordinator simulated itself
  long most_batches_at_once = 0;  // batches spread side by side (jobs, RunExecutor::RunJobs)
  nlohmann::json ToJson() const;
};

namespace cluster_mpi {
class ClusterExecutor;  // src/evaluation/cluster_mpi.cc
}  // namespace cluster_mpi

class Cluster {
 public:
  // MPI_Init_thread if launched by an MPI launcher and built with MPI; else null.
  static std::unique_ptr<Cluster> Join(int* argc, char*** argv);
  Cluster(int rank, int size);  // after MPI_Init: use Join
  ~Cluster();  // tells the workers to exit (coordinator), then MPI_Finalize
  Cluster(const Cluster&) = delete;
  Cluster& operator=(const Cluster&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool coordinator() const { return rank_ == 0; }

  // Collective. Each rank passes its study fingerprint, or "error: ..." if it
  // could not read the study. Returns "" on every rank if all agree; else
  // (on the coordinator) a message naming the first rank that differs.
  std::string Agree(const std::string& fingerprint);

  // Workers: simulate what the coordinator sends, on `threads` threads,
  // until it ends the job, and return the process exit status. Coordinator:
  // note that the workers now serve (they are released at the end) and
  // return nullopt at once.
  std::optional<int> Serve(int threads);

  // Coordinator: batches spread over every rank (this one included, on
  // `threads` threads). Stops waiting when *stop is set.
  std::shared_ptr<RunExecutor> Executor(int threads, const std::atomic<bool>* stop);

  // Coordinator, after a stop: the workers that no longer run, as "rank 1
  // (pid 4242 on node7)"; workers on other hosts cannot be checked.
  std::vector<std::string> LostWorkers() const;

  const ClusterStats& stats() const;

 private:
  struct Impl;
  friend class cluster_mpi::ClusterExecutor;
  std::unique_ptr<Impl> impl_;
  int rank_ = 0;
  int size_ = 1;
};

}  // namespace scaratune
