#include "scaratune/evaluation/record_codec.h"

#include "scaratune/core/fields.h"

namespace scaratune::internal {
namespace {

// What a record holds: the metric table's names and kinds, the solver's counters.
constexpr std::uint64_t WireFieldsFingerprint() {
  std::uint64_t h = MetricTableFingerprint();
  for (const SolverStatsField& f : kSolverStatsFields) h = FnvText(f.name, h);
  return h;
}

// The wire formats, oldest first: a format's version (at the start of each
// record) and the fingerprint of the fields it carries. A changed metric table
// or SolverStats fails the static_assert below until a format is appended
// here with the fingerprint the compiler's message shows.
struct WireFormat {
  std::uint32_t version;
  std::uint64_t fields;
  const char* change;
};
constexpr WireFormat kWireFormats[] = {
    {1, 15040455477767502967u, "the first versioned format: the fields of journal format 2"},
    {2, 10094891901843583513u, "torque_reversals counts crossings of its band: the fields of journal format 3"},
};
constexpr WireFormat kWireFormat = kWireFormats[std::size(kWireFormats) - 1];
static_assert(FingerprintIs<WireFieldsFingerprint(), kWireFormat.fields>::value);

constexpr std::uint32_t kAllMetrics =
    kMetricCount == 32 ? ~std::uint32_t{0} : (std::uint32_t{1} << kMetricCount) - 1;

void PutJoint(const JointMetrics& m, ByteWriter* w) {
  for (const MetricField<double>& f : kMetricTable<double>) {
    if (!f.per_joint()) continue;
    if (f.is_nullable()) {
      w->Put(f.Of(m));
    } else {
      w->Put(*f.Of(m));
    }
  }
}

JointMetrics GetJoint(ByteReader* r) {
  JointMetrics m;
  for (const MetricField<double>& f : kMetricTable<double>) {
    if (f.per_joint()) f.Set(&m, f.is_nullable() ? r->GetOptional() : std::optional<double>(r->Get<double>()));
  }
  return m;
}

}  // namespace

std::uint32_t RecordWireVersion() { return kWireFormat.version; }

void PutRecord(const RunRecord& r, ByteWriter* w) {
  w->Put(kWireFormat.version);
  w->Put(static_cast<std::int32_t>(r.result.status));
  w->Put(r.result.t_stop);
  w->Put(r.result.message);
  for (const SolverStatsField& f : kSolverStatsFields) w->Put<std::int64_t>(r.result.stats.*f.member);
  w->Put<std::uint8_t>(r.metrics ? 1 : 0);
  if (r.metrics) {
    PutJoint(r.metrics->joints[0], w);
    PutJoint(r.metrics->joints[1], w);
    for (const MetricField<double>& f : kMetricTable<double>) {
      if (!f.per_joint()) w->Put(*f.Of(*r.metrics, 0));
    }
    w->Put<std::uint8_t>(r.metrics->has_disturbance ? 1 : 0);
    std::uint32_t computed = 0;
    for (std::size_t i = 0; i < kMetricCount; ++i) {
      if (r.metrics->computed.HasIndex(i)) computed |= std::uint32_t{1} << i;
    }
    w->Put(computed);
  }
  w->Put(r.rejection);
  w->Put<std::uint8_t>(r.sample_rejected ? 1 : 0);
  w->Put<std::uint8_t>(r.cancelled ? 1 : 0);
}

void GetRecord(ByteReader* in, RunRecord* r) {
  const auto version = in->Get<std::uint32_t>();
  if (version != kWireFormat.version) {
    throw std::runtime_error("a worker's run record is of wire format " + std::to_string(version) +
                             ", this scaratune reads format " + std::to_string(kWireFormat.version) +
                             " (another metric table or solver counters): every rank must run the same scaratune");
  }
  r->result.status = static_cast<SolverStatus>(in->Get<std::int32_t>());
  r->result.t_stop = in->Get<double>();
  r->result.message = in->GetString();
  for (const SolverStatsField& f : kSolverStatsFields) r->result.stats.*f.member = static_cast<long>(in->Get<std::int64_t>());
  if (in->Get<std::uint8_t>()) {
    RunMetrics m;
    m.joints[0] = GetJoint(in);
    m.joints[1] = GetJoint(in);
    for (const MetricField<double>& f : kMetricTable<double>) {
      if (!f.per_joint()) f.Set(&m, 0, in->Get<double>());
    }
    m.has_disturbance = in->Get<std::uint8_t>() != 0;
    const std::uint32_t computed = in->Get<std::uint32_t>();
    if (computed != kAllMetrics) {
      m.computed = MetricSet();
      for (std::size_t i = 0; i < kMetricCount; ++i) {
        if (computed & (std::uint32_t{1} << i)) m.computed.AddIndex(i);
      }
    }
    r->metrics = m;
  }
  r->rejection = in->GetString();
  r->sample_rejected = in->Get<std::uint8_t>() != 0;
  r->cancelled = in->Get<std::uint8_t>() != 0;
}

}  // namespace scaratune::internal
