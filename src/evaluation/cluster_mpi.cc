#include "scaratune/evaluation/cluster.h"

#include "scaratune/core/host.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <exception>
#include <fstream>
#include <functional>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <type_traits>

#include <mpi.h>

#include "scaratune/evaluation/candidate.h"
#include "scaratune/evaluation/record_codec.h"
#include "scaratune/study/spec.h"

namespace scaratune {

using nlohmann::json;

namespace {

enum Tag : int { kTask = 1, kWork = 2, kDone = 3, kStop = 4 };

constexpr std::size_t kFingerprintBytes = 512;

// Seconds spent in MPI calls (or on messages), for ClusterStats.
class MpiTimer {
 public:
  explicit MpiTimer(double* total) : total_(total), start_(MPI_Wtime()) {}
  ~MpiTimer() { *total_ += MPI_Wtime() - start_; }

 private:
  double* total_;
  double start_;
};

// A worker's records travel as flat bytes (record_codec.h).
using internal::ByteReader;
using internal::ByteWriter;
using internal::GetRecord;
using internal::PutRecord;

// Messages travel as CBOR (nlohmann's binary JSON): a double in 9 bytes
// instead of up to 24 characters, and no number parsing on rank 0.
std::string Encode(const json& message) {
  const std::vector<std::uint8_t> bytes = json::to_cbor(message);
  return std::string(bytes.begin(), bytes.end());
}

json Decode(const std::string& text) { return json::from_cbor(text); }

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

namespace cluster_mpi {

// Sends in flight: MPI_Isend'ed texts kept until MPI reports them done, so
// that neither side blocks in a send while the other is busy simulating (a
// text above the eager limit waits for its receive).
class PendingSends {
 public:
  void Send(std::string text, int dest, int tag, long* bytes) {
    Reap();
    sends_.push_back({std::move(text), MPI_REQUEST_NULL});
    Entry& e = sends_.back();
    MPI_Isend(e.text.data(), static_cast<int>(e.text.size()), MPI_CHAR, dest, tag, MPI_COMM_WORLD, &e.request);
    if (bytes) *bytes += static_cast<long>(e.text.size());
  }
  // Forgets the sends that are done, oldest first.
  void Reap() {
    while (!sends_.empty()) {
      int done = 0;
      MPI_Test(&sends_.front().request, &done, MPI_STATUS_IGNORE);
      if (!done) break;
      sends_.pop_front();
    }
  }
  void WaitAll() {
    for (Entry& e : sends_) MPI_Wait(&e.request, MPI_STATUS_IGNORE);
    sends_.clear();
  }
  // At a stop the receivers may never take them: let MPI drop the requests
  // (the texts stay alive until MPI_Finalize, as this object does).
  void Abandon() {
    for (Entry& e : sends_) {
      if (e.request != MPI_REQUEST_NULL) MPI_Request_free(&e.request);
    }
  }

 private:
  struct Entry {
    std::string text;
    MPI_Request request;
  };
  std::deque<Entry> sends_;  // a deque: an entry's text never moves while MPI reads it
};

}  // namespace cluster_mpi

struct Cluster::Impl {
  cluster_mpi::PendingSends sends;  // the coordinator's tasks and chunks, a worker's replies
  std::vector<int> pids;
  std::vector<std::string> hosts;
  ClusterStats stats;
  std::vector<std::uint64_t> worker_task;  // RunTask::id() each worker holds
  bool serving = false;  // the workers are in Serve
  bool stopped = false;  // a stop ended a batch: the job is ending, the workers with it
};

namespace cluster_mpi {

// One batch being spread: an Execute call's, or one job's (RunJobs).
struct Batch {
  const RunTask* task = nullptr;
  const std::vector<std::vector<double>>* candidates = nullptr;
  const std::vector<RunRequest>* requests = nullptr;
  std::vector<RunRecord>* records = nullptr;
  std::uint64_t id = 0;
  std::size_t next = 0;   // first request not handed out
  std::size_t left = 0;   // requests not back
  std::size_t chunk = 1;  // most requests per message
  std::vector<bool> done;
  bool finished = false;  // every record is in (guarded by JobQueue::mutex once queued)
};

// Batches that job threads hand to the coordinator's thread, the only one
// that calls MPI (MPI_THREAD_FUNNELED).
struct JobQueue {
  std::mutex mutex;
  std::condition_variable changed;  // a batch queued or finished, a job thread ended
  std::deque<Batch*> waiting;
  int running = 0;  // job threads not yet ended
};

// The executor a job sees: its batches go through the queue to the pump.
class FunnelExecutor : public RunExecutor {
 public:
  explicit FunnelExecutor(JobQueue* queue) : queue_(queue) {}
  std::string Name() const override { return "mpi"; }
  int Workers() const override { return 1; }  // a job's own jobs run in turn on its thread
  void Execute(const RunTask& task, const std::vector<std::vector<double>>& candidates,
               const std::vector<RunRequest>& requests, std::vector<RunRecord>* records) const override {
    Batch b;
    b.task = &task;
    b.candidates = &candidates;
    b.requests = &requests;
    b.records = records;
    std::unique_lock<std::mutex> lock(queue_->mutex);
    queue_->waiting.push_back(&b);
    queue_->changed.notify_all();
    queue_->changed.wait(lock, [&b] { return b.finished; });
  }

 private:
  JobQueue* queue_;
};

class ClusterExecutor : public RunExecutor {
 public:
  ClusterExecutor(Cluster* cluster, Cluster::Impl* impl, int threads, const std::atomic<bool>* stop)
      : cluster_(cluster), impl_(impl), local_(threads), stop_(stop) {}
  std::string Name() const override { return "mpi"; }
  int Workers() const override { return cluster_->size() * local_.Workers(); }  // the same threads on every rank
  void Execute(const RunTask& task, const std::vector<std::vector<double>>& candidates,
               const std::vector<RunRequest>& requests, std::vector<RunRecord>* records) const override;
  void RunJobs(int jobs, const std::function<void(int, const RunExecutor&)>& body) const override;

 private:
  bool Stopped() const { return stop_ && stop_->load(); }
  // Hands out the requests of `batches` and of every batch the job threads
  // queue (if `queue`), until all are back and no job thread runs (Scheduler).
  void Spread(std::vector<Batch*> batches, JobQueue* queue) const;
  class Scheduler;
  Cluster* cluster_;
  Cluster::Impl* impl_;
  ThreadExecutor local_;
  const std::atomic<bool>* stop_;
};

void ClusterExecutor::Execute(const RunTask& task, const std::vector<std::vector<double>>& candidates,
                              const std::vector<RunRequest>& requests, std::vector<RunRecord>* records) const {
  if ((cluster_->size() == 1 || requests.empty()) && !Stopped()) {
    ++impl_->stats.batches;
    impl_->stats.requests += static_cast<long>(requests.size());
    impl_->stats.coordinator_runs += static_cast<long>(requests.size());
    return local_.Execute(task, candidates, requests, records);
  }
  Batch b;
  b.task = &task;
  b.candidates = &candidates;
  b.requests = &requests;
  b.records = records;
  Spread({&b}, nullptr);
}

void ClusterExecutor::RunJobs(int jobs, const std::function<void(int, const RunExecutor&)>& body) const {
  if (cluster_->size() == 1 || jobs <= 1) return RunExecutor::RunJobs(jobs, body);
  JobQueue queue;
  const FunnelExecutor funnel(&queue);
  const int threads = std::min(jobs, Workers());
  std::atomic<int> next_job{0};
  std::exception_ptr error;
  queue.running = threads;
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&] {
      for (int j = next_job++; j < jobs; j = next_job++) {
        try {
          body(j, funnel);
        } catch (...) {
          std::lock_guard<std::mutex> lock(queue.mutex);
          if (!error) error = std::current_exception();
        }
      }
      std::lock_guard<std::mutex> lock(queue.mutex);
      --queue.running;
      queue.changed.notify_all();
    });
  }
  Spread({}, &queue);
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

// Spread's scheduler: it hands the requests of its batches out to the worker
// ranks in chunks, runs requests one at a time on rank 0 between the workers'
// replies, and hands each batch back (Batch::finished) once all its records
// are in. Each turn of Run() takes the first of these states that applies:
//   taking     batches that job threads queued (RunJobs) become active; with
//              none active and no job thread running, the scheduler ends;
//   stopping   after a stop, what is not back is recorded as cancelled;
//   sending    every worker is topped up to kChunksInFlight chunks (then goes on);
//   receiving  a worker's reply is decoded into its batch's records;
//   running    one request not handed out runs here, on rank 0;
//   waiting    nothing is out and job threads run: wait for their next batch;
//   idle       nothing to hand out or run, a worker's reply is due: poll.
class ClusterExecutor::Scheduler {
 public:
  Scheduler(const ClusterExecutor& executor, JobQueue* queue)
      : executor_(executor),
        impl_(executor.impl_),
        stats_(executor.impl_->stats),
        ranks_(executor.cluster_->size()),
        queue_(queue),
        at_worker_(static_cast<std::size_t>(ranks_)) {
    impl_->worker_task.resize(static_cast<std::size_t>(ranks_), 0);
  }

  void Take(Batch* b);
  void Run();

 private:
  // Each worker holds up to two chunks, the one it runs and the next, so that
  // it never waits for rank 0 to finish a run of its own before it has work.
  static constexpr std::size_t kChunksInFlight = 2;

  bool TakeQueued();
  void Cancel();
  void SendChunks();
  void Send(int w, Batch* b);
  bool Receive();
  bool RunOneHere();
  void WaitForBatch();
  void Idle();
  void Record(Batch* b, std::size_t i, RunRecord&& r);
  void FinishDone();
  Batch* NextOpen() const;

  const ClusterExecutor& executor_;
  Cluster::Impl* impl_;
  ClusterStats& stats_;
  const int ranks_;
  JobQueue* queue_;  // null: only the batches taken before Run()
  std::uint64_t next_id_ = 1;
  std::vector<Batch*> active_;                   // taken, not finished
  std::vector<std::deque<Batch*>> at_worker_;    // each worker's chunks, in the order sent
  int busy_ = 0;                                 // chunks out
  bool stopped_ = false;
  double idle_since_ = -1.0;  // MPI_Wtime since which nothing came back or ran; < 0: something did
};

void ClusterExecutor::Scheduler::Run() {
  while (true) {
    if (!TakeQueued()) break;
    FinishDone();  // empty batches
    stats_.most_batches_at_once = std::max<long>(stats_.most_batches_at_once, static_cast<long>(active_.size()));
    if (!stopped_ && executor_.Stopped()) stopped_ = impl_->stopped = true;
    if (stopped_) {
      Cancel();
      continue;
    }
    SendChunks();
    if (Receive() || RunOneHere()) continue;
    if (queue_ && busy_ == 0) {
      WaitForBatch();
      continue;
    }
    Idle();
  }
}

// Taking: a batch becomes active, its records cleared and its chunk size set.
void ClusterExecutor::Scheduler::Take(Batch* b) {
  const std::size_t n = b->requests->size();
  b->records->assign(n, RunRecord());
  b->id = next_id_++;
  b->left = n;
  b->done.assign(n, false);
  // Chunks small enough to balance 100x cost differences, large enough that a
  // message (~50 us) stays small beside a chunk's simulations (~1 ms each);
  // Send() shrinks them as the batch drains.
  b->chunk = std::clamp<std::size_t>(n / (4 * static_cast<std::size_t>(ranks_)), 1, 8);
  ++stats_.batches;
  stats_.requests += static_cast<long>(n);
  active_.push_back(b);
}

// Taking: the queued batches; false when the scheduler's work is done.
bool ClusterExecutor::Scheduler::TakeQueued() {
  if (!queue_) return !active_.empty();
  std::lock_guard<std::mutex> lock(queue_->mutex);
  while (!queue_->waiting.empty()) {
    Take(queue_->waiting.front());
    queue_->waiting.pop_front();
  }
  return !(active_.empty() && queue_->running == 0);
}

// Stopping: what is not back is not run.
void ClusterExecutor::Scheduler::Cancel() {
  for (Batch* b : active_) {
    for (std::size_t i = 0; i < b->requests->size(); ++i) {
      if (!b->done[i]) Record(b, i, CancelledRecord((*b->requests)[i]));
    }
  }
  FinishDone();
  if (queue_) {
    std::unique_lock<std::mutex> lock(queue_->mutex);
    queue_->changed.wait_for(lock, std::chrono::milliseconds(1));
  }
}

// Sending: every worker's first chunk, then second ones.
void ClusterExecutor::Scheduler::SendChunks() {
  for (std::size_t held = 0; held < kChunksInFlight; ++held) {
    for (int w = 1; w < ranks_; ++w) {
      if (at_worker_[w].size() > held) continue;
      Batch* b = NextOpen();
      if (!b) break;
      // A second chunk only while 4 runs per rank are left: at a batch's end a
      // queued chunk would leave rank 0 idle instead.
      if (held > 0 && b->requests->size() - b->next < 4 * static_cast<std::size_t>(ranks_)) break;
      Send(w, b);
    }
  }
}

// Sending one chunk of b to worker w (its task first, if w holds another).
void ClusterExecutor::Scheduler::Send(int w, Batch* b) {
  const std::vector<RunRequest>& requests = *b->requests;
  if (impl_->worker_task[w] != b->task->id()) {
    std::string text = Encode(json{{"id", b->task->id()}, {"task", b->task->Describe()}});
    MpiTimer timer(&stats_.mpi_time_s);
    impl_->sends.Send(std::move(text), w, kTask, &stats_.bytes_sent);
    impl_->worker_task[w] = b->task->id();
  }
  // Guided: a share of what is left, so that the last chunks are single runs
  // and no rank is left with a long one while the others are idle.
  const std::size_t share = static_cast<std::size_t>(2 * ranks_);
  const std::size_t guided = (requests.size() - b->next + share - 1) / share;
  const std::size_t end = std::min(requests.size(), b->next + std::clamp<std::size_t>(guided, 1, b->chunk));
  // Each candidate once per chunk: its scenarios and samples name it by index.
  MpiTimer message_timer(&stats_.message_time_s);  // encoding the chunk (and its send, also in mpi_time_s)
  json work = {{"batch", b->id}, {"first", b->next}, {"candidates", json::array()}, {"requests", json::array()}};
  std::vector<std::pair<std::size_t, std::size_t>> sent;  // (candidate in the batch, index in the chunk)
  for (std::size_t i = b->next; i < end; ++i) {
    const RunRequest& r = requests[i];
    auto it = std::find_if(sent.begin(), sent.end(), [&r](const auto& p) { return p.first == r.candidate; });
    if (it == sent.end()) {
      work["candidates"].push_back((*b->candidates)[r.candidate]);
      it = sent.insert(sent.end(), {r.candidate, sent.size()});
    }
    work["requests"].push_back(
        {{"candidate", it->second}, {"scenario", r.scenario}, {"controller", r.controller}, {"sample", r.sample}});
  }
  {
    MpiTimer timer(&stats_.mpi_time_s);
    impl_->sends.Send(Encode(work), w, kWork, &stats_.bytes_sent);
  }
  ++stats_.chunks_sent;
  b->next = end;
  at_worker_[w].push_back(b);
  ++busy_;
}

// Receiving: a worker's reply, if one is in; true if one was taken.
bool ClusterExecutor::Scheduler::Receive() {
  int flag = 0;
  MPI_Status status;
  if (busy_ > 0) {
    MpiTimer timer(&stats_.mpi_time_s);
    impl_->sends.Reap();
    MPI_Iprobe(MPI_ANY_SOURCE, kDone, MPI_COMM_WORLD, &flag, &status);
  }
  if (!flag) return false;
  std::string text;
  {
    MpiTimer timer(&stats_.mpi_time_s);
    text = ReceiveText(status, &stats_.bytes_received);
  }
  MpiTimer message_timer(&stats_.message_time_s);  // decoding the records, to the end
  std::deque<Batch*>& held = at_worker_[status.MPI_SOURCE];
  if (held.empty()) return true;  // a chunk of a batch cut short by a stop
  Batch* b = held.front();  // a worker answers its chunks in the order sent
  ByteReader reply(text);
  const std::size_t first = static_cast<std::size_t>(reply.Get<std::uint64_t>());
  const std::size_t count = static_cast<std::size_t>(reply.Get<std::uint64_t>());
  for (std::size_t k = 0; k < count; ++k) {
    RunRecord r;
    StampRequest((*b->requests)[first + k], &r);
    GetRecord(&reply, &r);
    Record(b, first + k, std::move(r));
  }
  held.pop_front();
  --busy_;
  idle_since_ = -1.0;
  FinishDone();
  return true;
}

// Running: one request at a time, so that rank 0 answers the workers between runs.
bool ClusterExecutor::Scheduler::RunOneHere() {
  Batch* b = NextOpen();
  if (!b) return false;
  const std::size_t i = b->next++;
  const std::vector<RunRequest> mine{(*b->requests)[i]};
  std::vector<RunRecord> out;
  executor_.local_.Execute(*b->task, *b->candidates, mine, &out);
  ++stats_.coordinator_runs;
  idle_since_ = -1.0;
  Record(b, i, std::move(out.front()));
  FinishDone();
  return true;
}

// Waiting: nothing is out; a job's next batch (or its end) is.
void ClusterExecutor::Scheduler::WaitForBatch() {
  std::unique_lock<std::mutex> lock(queue_->mutex);
  queue_->changed.wait_for(lock, std::chrono::milliseconds(1),
                           [&] { return !queue_->waiting.empty() || queue_->running == 0; });
}

// Idle: nothing to hand out or run here, a worker's reply is due. Poll at once
// for a while (the last replies of a batch), then between short sleeps.
void ClusterExecutor::Scheduler::Idle() {
  const double now = MPI_Wtime();
  if (idle_since_ < 0.0) idle_since_ = now;
  if (now - idle_since_ < 1e-3) {
    std::this_thread::yield();
  } else {
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  stats_.coordinator_idle_s += MPI_Wtime() - now;
}

void ClusterExecutor::Scheduler::Record(Batch* b, std::size_t i, RunRecord&& r) {
  (*b->records)[i] = std::move(r);
  b->done[i] = true;
  --b->left;
}

// Hands back every batch whose records are all in.
void ClusterExecutor::Scheduler::FinishDone() {
  std::vector<Batch*> still;
  bool any = false;
  for (Batch* b : active_) {
    if (b->left > 0) {
      still.push_back(b);
      continue;
    }
    any = true;
    if (queue_) {
      std::lock_guard<std::mutex> lock(queue_->mutex);
      b->finished = true;
    } else {
      b->finished = true;
    }
  }
  active_.swap(still);
  if (any && queue_) queue_->changed.notify_all();
}

// The oldest batch with requests not handed out.
Batch* ClusterExecutor::Scheduler::NextOpen() const {
  for (Batch* b : active_) {
    if (b->next < b->requests->size()) return b;
  }
  return nullptr;
}

void ClusterExecutor::Spread(std::vector<Batch*> batches, JobQueue* queue) const {
  const auto start = std::chrono::steady_clock::now();
  Scheduler scheduler(*this, queue);
  for (Batch* b : batches) scheduler.Take(b);
  scheduler.Run();
  impl_->stats.wall_time_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace cluster_mpi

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
  if (impl_->stopped) {
    impl_->sends.Abandon();
  } else {
    impl_->sends.WaitAll();
  }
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
    if (status.MPI_TAG == kStop) {
      impl_->sends.WaitAll();  // rank 0 has every reply: it stops only then
      return 0;
    }
    const json message = Decode(text);
    if (status.MPI_TAG == kTask) {
      task = RebuildRunTask(message.at("task"));
      continue;
    }
    std::vector<std::vector<double>> candidates;
    for (const json& c : message.at("candidates")) candidates.push_back(c.get<std::vector<double>>());
    std::vector<RunRequest> requests;
    for (const json& r : message.at("requests")) {
      requests.push_back({r.at("candidate").get<std::size_t>(), r.at("scenario").get<std::size_t>(),
                          r.at("controller").get<std::size_t>(), r.at("sample").get<long>()});
    }
    std::vector<RunRecord> records;
    executor.Execute(*task, candidates, requests, &records);
    std::string reply;
    ByteWriter out(&reply);
    out.Put<std::uint64_t>(message.at("first").get<std::uint64_t>());
    out.Put<std::uint64_t>(records.size());
    for (const RunRecord& r : records) PutRecord(r, &out);
    impl_->sends.Send(std::move(reply), 0, kDone, nullptr);  // and on to the next chunk, which rank 0 has sent
  }
}

std::shared_ptr<RunExecutor> Cluster::Executor(int threads, const std::atomic<bool>* stop) {
  return std::make_shared<cluster_mpi::ClusterExecutor>(this, impl_.get(), threads, stop);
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
