// The closed range of an integer option. The option's IsValid checks it, and
// the study reader reads the field with it (an integer's type check names the
// range: "expected an integer in [1, 1000], got 10.5"), so the range is
// written once, beside the option.
#pragma once

namespace scaratune {

struct IntegerRange {
  long lo;
  long hi;
  constexpr bool Contains(long long v) const { return v >= lo && v <= hi; }
};

// Every seed of a study (the optimizers', the sample set's, a sensor's noise):
// 32 bits, pagmo's seed type.
inline constexpr IntegerRange kSeedRange{0, 4294967295L};

}  // namespace scaratune
