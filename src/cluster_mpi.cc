#include "scaratune/cluster.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <mpi.h>

#include "scaratune/candidate.h"
#include "scaratune/journal.h"
#include "scaratune/spec.h"

namespace scaratune {

using nlohmann::json;

namespace {

enum Tag : int { kTask = 1, kWork = 2, kDone = 3, kStop = 4 };

constexpr std::size_t kFingerprintBytes = 512;

std::string HostName() {
  char buf[256] = {0};
  if (::gethostname(buf, sizeof(buf) - 1) != 0) return "?";
  return buf;
}

// Seconds spent in MPI calls, for ClusterStats.
class MpiTimer {
 public:
  explicit MpiTimer(double* total) : total_(total), start_(MPI_Wtime()) {}
  ~MpiTimer() { *total_ += MPI_Wtime() - start_; }

 private:
  double* total_;
  double start_;
};

json RecordJson(const RunRecord& r) {
  return {{"status", static_cast<int>(r.result.status)},
          {"t_stop", JournalNumber(r.result.t_stop)},
          {"message", r.result.message},
          {"stats", ToJson(r.result.stats)},
          {"metrics", r.metrics ? JournalJson(*r.metrics) : json()},
          {"rejection", r.rejection},
          {"sample_rejected", r.sample_rejected},
          {"cancelled", r.cancelled}};
}

void RecordFrom(const json& j, RunRecord* r) {
  r->result.status = static_cast<SolverStatus>(j.at("status").get<int>());
  r->result.t_stop = JournalNumberFrom(j.at("t_stop"));
  r->result.message = j.at("message").get<std::string>();
  const json& s = j.at("stats");
  r->result.stats.accepted_steps = s.at("accepted_steps").get<long>();
  r->result.stats.rejected_steps = s.at("rejected_steps").get<long>();
  r->result.stats.rhs_evaluations = s.at("rhs_evaluations").get<long>();
  r->result.stats.jacobian_evaluations = s.at("jacobian_evaluations").get<long>();
  r->result.stats.lu_decompositions = s.at("lu_decompositions").get<long>();
  if (!j.at("metrics").is_null()) r->metrics = RunMetricsFromJournal(j.at("metrics"));
  r->rejection = j.at("rejection").get<std::string>();
  r->sample_rejected = j.at("sample_rejected").get<bool>();
  r->cancelled = j.at("cancelled").get<bool>();
}

void SendText(const std::string& text, int dest, int tag, long* bytes) {
  MPI_Send(text.data(), static_cast<int>(text.size()), MPI_CHAR, dest, tag, MPI_COMM_WORLD);
  if (bytes) *bytes += static_cast<long>(text.size());
}

std::string ReceiveText(const MPI_Status& probed, long* bytes) {
  int count = 0;
  MPI_Get_count(&probed, MPI_CHAR, &count);
  std::string text(static_cast<std::size_t>(count), '\0');
  MPI_Recv(text.data(), count, MPI_CHAR, probed.MPI_SOURCE, probed.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  if (bytes) *bytes += count;
  return text;
}

bool ProcessGone(int pid) {
  if (::kill(pid, 0) != 0) return errno == ESRCH;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return true;
  const std::size_t paren = line.rfind(')');
  return paren != std::string::npos && paren + 2 < line.size() && (line[paren + 2] == 'Z' || line[paren + 2] == 'X');
}

}  // namespace

struct Cluster::Impl {
  std::vector<int> pids;
  std::vector<std::string> hosts;
  ClusterStats stats;
  std::uint64_t sent_task = 0;  // RunTask::id() the workers hold
  bool serving = false;  // the workers are in Serve
  bool stopped = false;  // a stop ended a batch: the job is ending, the workers with it
};

class ClusterExecutor : public RunExecutor {
 public:
  ClusterExecutor(Cluster* cluster, Cluster::Impl* impl, int threads, const std::atomic<bool>* stop)
      : cluster_(cluster), impl_(impl), local_(threads), stop_(stop) {}
  std::string Name() const override { return "mpi"; }
  int Workers() const override { return cluster_->size() * local_.Workers(); }  // the same threads on every rank
  void Execute(const RunTask& task, const std::vector<std::vector<double>>& candidates,
               const std::vector<RunRequest>& requests, std::vector<RunRecord>* records) const override;

 private:
  bool Stopped() const { return stop_ && stop_->load(); }
  Cluster* cluster_;
  Cluster::Impl* impl_;
  ThreadExecutor local_;
  const std::atomic<bool>* stop_;
};

void ClusterExecutor::Execute(const RunTask& task, const std::vector<std::vector<double>>& candidates,
                              const std::vector<RunRequest>& requests, std::vector<RunRecord>* records) const {
  const auto start = std::chrono::steady_clock::now();
  ClusterStats& stats = impl_->stats;
  records->assign(requests.size(), RunRecord());
  ++stats.batches;
  stats.requests += static_cast<long>(requests.size());
  const std::size_t n = requests.size();
  const int ranks = cluster_->size();
  const auto cancel_from = [&](std::size_t i) {
    for (; i < n; ++i) (*records)[i] = CancelledRecord(requests[i]);
  };
  if (Stopped()) {
    impl_->stopped = true;
    return cancel_from(0);
  }
  if (ranks == 1 || n == 0) return local_.Execute(task, candidates, requests, records);

  if (impl_->sent_task != task.id()) {
    const std::string text = json{{"id", task.id()}, {"task", task.Describe()}}.dump();
    MpiTimer timer(&stats.mpi_time_s);
    for (int w = 1; w < ranks; ++w) SendText(text, w, kTask, &stats.bytes_sent);
    impl_->sent_task = task.id();
  }
  // Chunks small enough to balance 100x cost differences, large enough that a
  // message (~50 us) stays small beside a chunk's simulations (~1 ms each).
  const std::size_t chunk = std::clamp<std::size_t>(n / (4 * static_cast<std::size_t>(ranks)), 1, 8);
  std::size_t next = 0;
  std::vector<bool> done(n, false);
  int busy = 0;
  const auto send = [&](int w) {
    const std::size_t end = std::min(n, next + chunk);
    json work = {{"first", next}, {"requests", json::array()}};
    for (std::size_t i = next; i < end; ++i) {
      const RunRequest& r = requests[i];
      work["requests"].push_back({{"values", candidates[r.candidate]},
                                  {"scenario", r.scenario},
                                  {"controller", r.controller},
                                  {"sample", r.sample}});
    }
    MpiTimer timer(&stats.mpi_time_s);
    SendText(work.dump(), w, kWork, &stats.bytes_sent);
    ++stats.chunks_sent;
    next = end;
    ++busy;
  };
  for (int w = 1; w < ranks && next < n; ++w) send(w);
  while (busy > 0 || next < n) {
    if (Stopped()) break;
    int flag = 0;
    MPI_Status status;
    {
      MpiTimer timer(&stats.mpi_time_s);
      MPI_Iprobe(MPI_ANY_SOURCE, kDone, MPI_COMM_WORLD, &flag, &status);
    }
    if (flag) {
      std::string text;
      {
        MpiTimer timer(&stats.mpi_time_s);
        text = ReceiveText(status, &stats.bytes_received);
      }
      const json reply = json::parse(text);
      const std::size_t first = reply.at("first").get<std::size_t>();
      const json& recs = reply.at("records");
      for (std::size_t k = 0; k < recs.size(); ++k) {
        RunRecord& r = (*records)[first + k];
        StampRequest(requests[first + k], &r);
        RecordFrom(recs[k], &r);
        done[first + k] = true;
      }
      --busy;
      if (next < n) send(status.MPI_SOURCE);
      continue;
    }
    if (next < n) {  // one run at a time, so that rank 0 answers the workers between runs
      const std::size_t end = next + 1;
      const std::vector<RunRequest> mine(requests.begin() + static_cast<long>(next),
                                         requests.begin() + static_cast<long>(end));
      std::vector<RunRecord> out;
      local_.Execute(task, candidates, mine, &out);
      for (std::size_t k = 0; k < out.size(); ++k) {
        (*records)[next + k] = std::move(out[k]);
        done[next + k] = true;
      }
      next = end;
      continue;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  if (busy > 0 || next < n) {  // stopped: what is not back is not run
    impl_->stopped = true;
    for (std::size_t i = 0; i < n; ++i) {
      if (!done[i]) (*records)[i] = CancelledRecord(requests[i]);
    }
  }
  stats.wall_time_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

Cluster::Cluster(int rank, int size) : impl_(std::make_unique<Impl>()), rank_(rank), size_(size) {}

std::unique_ptr<Cluster> Cluster::Join(int* argc, char*** argv) {
  if (!LaunchedByMpiLauncher()) return nullptr;
  int provided = 0;
  MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  return std::make_unique<Cluster>(rank, size);
}

bool HaveMpi() { return true; }

Cluster::~Cluster() {
  if (coordinator() && impl_->serving && !impl_->stopped) {
    for (int w = 1; w < size_; ++w) MPI_Send(nullptr, 0, MPI_CHAR, w, kStop, MPI_COMM_WORLD);
  }
  MPI_Finalize();
}

std::string Cluster::Agree(const std::string& fingerprint) {
  // Fingerprint, pid and host of every rank, gathered on the coordinator.
  std::string print = fingerprint.substr(0, kFingerprintBytes / 2);
  std::replace(print.begin(), print.end(), '\n', ' ');
  std::string mine = print + "\n" + std::to_string(::getpid()) + "\n" + HostName();
  mine.resize(kFingerprintBytes, '\0');
  std::vector<char> all(coordinator() ? kFingerprintBytes * static_cast<std::size_t>(size_) : 0);
  MPI_Gather(mine.data(), static_cast<int>(kFingerprintBytes), MPI_CHAR, all.data(), static_cast<int>(kFingerprintBytes),
             MPI_CHAR, 0, MPI_COMM_WORLD);
  std::string verdict;
  if (coordinator()) {
    std::vector<std::string> prints;
    for (int r = 0; r < size_; ++r) {
      std::istringstream in(std::string(all.data() + kFingerprintBytes * static_cast<std::size_t>(r), kFingerprintBytes)
                                .c_str());
      std::string print, pid, host;
      std::getline(in, print);
      std::getline(in, pid);
      std::getline(in, host);
      prints.push_back(print);
      impl_->pids.push_back(std::atoi(pid.c_str()));
      impl_->hosts.push_back(host);
    }
    for (int r = 1; r < size_ && verdict.empty(); ++r) {
      if (prints[r] == prints[0]) continue;
      verdict = prints[r].rfind("error: ", 0) == 0
                    ? "rank " + std::to_string(r) + " (on " + impl_->hosts[r] + ") could not read the study: " +
                          prints[r].substr(7)
                    : "rank " + std::to_string(r) + " (on " + impl_->hosts[r] + ") read a different study (fingerprint " +
                          prints[r] + ", rank 0 has " + prints[0] + "): every rank must see the same study file";
    }
  }
  int ok = verdict.empty() ? 1 : 0;
  MPI_Bcast(&ok, 1, MPI_INT, 0, MPI_COMM_WORLD);
  if (!ok && !coordinator()) return "disagreement";
  return verdict;
}

std::optional<int> Cluster::Serve(int threads) {
  if (coordinator()) {
    impl_->serving = true;
    return std::nullopt;
  }
  const ThreadExecutor executor(threads);
  std::unique_ptr<RunTask> task;
  while (true) {
    MPI_Status status;
    MPI_Probe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &status);
    const std::string text = ReceiveText(status, nullptr);
    if (status.MPI_TAG == kStop) return 0;
    const json message = json::parse(text);
    if (status.MPI_TAG == kTask) {
      task = RebuildRunTask(message.at("task"));
      continue;
    }
    std::vector<std::vector<double>> candidates;
    std::vector<RunRequest> requests;
    for (const json& r : message.at("requests")) {
      candidates.push_back(r.at("values").get<std::vector<double>>());
      requests.push_back({candidates.size() - 1, r.at("scenario").get<std::size_t>(),
                          r.at("controller").get<std::size_t>(), r.at("sample").get<long>()});
    }
    std::vector<RunRecord> records;
    executor.Execute(*task, candidates, requests, &records);
    json reply = {{"first", message.at("first")}, {"records", json::array()}};
    for (const RunRecord& r : records) reply["records"].push_back(RecordJson(r));
    SendText(reply.dump(), 0, kDone, nullptr);
  }
}

std::shared_ptr<RunExecutor> Cluster::Executor(int threads, const std::atomic<bool>* stop) {
  return std::make_shared<ClusterExecutor>(this, impl_.get(), threads, stop);
}

std::vector<std::string> Cluster::LostWorkers() const {
  std::vector<std::string> lost;
  const std::string here = HostName();
  for (int r = 1; r < size_ && r < static_cast<int>(impl_->pids.size()); ++r) {
    if (impl_->hosts[r] == here && ProcessGone(impl_->pids[r])) {
      lost.push_back("rank " + std::to_string(r) + " (pid " + std::to_string(impl_->pids[r]) + " on " + here + ")");
    }
  }
  return lost;
}

const ClusterStats& Cluster::stats() const { return impl_->stats; }

}  // namespace scaratune
