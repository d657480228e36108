/// \file
/// SampleReservoir: a fixed-capacity uniform sample of a stream (Vitter's algorithm R), for the
/// median and p99 of per-update telemetry without growing memory or allocating on the hot path.
#ifndef ASAPP_AGENT_SAMPLE_RESERVOIR_H_
#define ASAPP_AGENT_SAMPLE_RESERVOIR_H_

#include <cstdint>
#include <random>
#include <vector>

namespace asapp {

/// Uniform sample of at most `capacity` values of a stream; deterministic for a seed.
class SampleReservoir {
 public:
  explicit SampleReservoir(std::size_t capacity = 1 << 15, std::uint64_t seed = 1) : capacity_(capacity), rng_(seed) {
    samples_.reserve(capacity);
  }
  /// Offers one value.
  void Add(double value) {
    ++seen_;
    if (samples_.size() < capacity_) {
      samples_.push_back(value);
      return;
    }
    std::uniform_int_distribution<std::uint64_t> pick(0, seen_ - 1);
    const std::uint64_t k = pick(rng_);
    if (k < capacity_) samples_[k] = value;
  }
  /// The q-quantile (0 <= q <= 1) of the sample; 0 when empty.
  double Quantile(double q) const;
  std::uint64_t count() const { return seen_; }

 private:
  std::size_t capacity_;
  std::uint64_t seen_ = 0;
  std::mt19937_64 rng_;
  std::vector<double> samples_;
};

}  // namespace asapp

#endif  // ASAPP_AGENT_SAMPLE_RESERVOIR_H_
