// The wire format of run records between the ranks of an MPI job
// (cluster_mpi.cc): flat bytes, each double as its 8 bytes (as JSON objects,
// some 40 keys a record, they cost rank 0 about 20 us each to decode). The
// fields are the journal's, from the same lists: kMetricTable, then
// kSolverStatsFields. Each record starts with the format's version, which is
// tied to those lists (record_codec.cc), so a rank of another build is
// refused instead of misread. Here, not behind the MPI seam, so that tests
// reach it without MPI.
#pragma once

#include <cstdint>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "scaratune/evaluation/runs.h"

namespace scaratune::internal {

class ByteWriter {
 public:
  explicit ByteWriter(std::string* out) : out_(out) {}
  template <typename T>
  void Put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_->append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  void Put(const std::string& text) {
    Put<std::uint64_t>(text.size());
    out_->append(text);
  }
  void Put(const std::optional<double>& v) {
    Put<std::uint8_t>(v ? 1 : 0);
    if (v) Put(*v);
  }

 private:
  std::string* out_;
};

// Throws std::runtime_error on a truncated text.
class ByteReader {
 public:
  explicit ByteReader(const std::string& in) : in_(in) {}
  template <typename T>
  T Get() {
    static_assert(std::is_trivially_copyable_v<T>);
    T v;
    std::memcpy(&v, Take(sizeof(T)), sizeof(T));
    return v;
  }
  std::string GetString() {
    const std::size_t n = static_cast<std::size_t>(Get<std::uint64_t>());
    return std::string(Take(n), n);
  }
  std::optional<double> GetOptional() {
    if (Get<std::uint8_t>() == 0) return std::nullopt;
    return Get<double>();
  }

 private:
  const char* Take(std::size_t n) {
    if (n > in_.size() - pos_) throw std::runtime_error("a worker's reply is truncated");
    const char* p = in_.data() + pos_;
    pos_ += n;
    return p;
  }
  const std::string& in_;
  std::size_t pos_ = 0;
};

// The version every record starts with.
std::uint32_t RecordWireVersion();

// A record's result (status, t_stop, message, counters), metrics, rejection
// and flags; not its scenario, controller and sample, which the receiver
// knows from its request.
void PutRecord(const RunRecord& r, ByteWriter* w);
// Throws std::runtime_error on a truncated record or one of another wire version.
void GetRecord(ByteReader* in, RunRecord* r);

}  // namespace scaratune::internal
