// Per-cycle timing statistics of a periodic loop, kept in storage allocated at construction:
// the cycle start's lateness (jitter) and the compute time as histograms, the deadlines missed
// and the longest run of consecutive misses. Percentiles come from the histograms.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

namespace parasafe {

// Durations in ns, binned at 100 ns up to 1 ms and at 10 us up to 100 ms (beyond: one overflow
// bin); the maximum is kept exactly. A percentile is the upper edge of its bin: it never
// under-reports, and over-reports by at most the bin width.
class Histogram {
 public:
  Histogram();
  void add(std::int64_t ns);
  void clear();
  std::uint64_t count() const { return count_; }
  std::int64_t max_ns() const { return max_ns_; }
  // the smallest bin edge (ns) at or below which a fraction ``q`` in [0, 1] of the samples lie;
  // the maximum for q = 1 and 0 without samples
  std::int64_t quantile_ns(double q) const;

  static constexpr std::int64_t kFineNs = 100, kFineEndNs = 1000000;     // 100 ns bins to 1 ms
  static constexpr std::int64_t kCoarseNs = 10000, kEndNs = 100000000;   // 10 us bins to 100 ms
  static constexpr std::size_t kBins =
      static_cast<std::size_t>(kFineEndNs / kFineNs + (kEndNs - kFineEndNs) / kCoarseNs + 1);

 private:
  static std::size_t bin(std::int64_t ns);
  static std::int64_t upper_edge(std::size_t bin);
  std::unique_ptr<std::uint64_t[]> bins_;
  std::uint64_t count_ = 0;
  std::int64_t max_ns_ = 0;
};

struct CycleTiming {
  std::int64_t jitter_ns = 0;   // cycle start minus its expected start
  std::int64_t compute_ns = 0;  // cycle start to command sent
  bool missed = false;          // the command went out after the cycle's deadline
};

class DeadlineStats {
 public:
  // ``deadline_ns``: how long after its expected start a cycle must have finished
  explicit DeadlineStats(std::int64_t deadline_ns) : deadline_ns_(deadline_ns) {}
  // one cycle: started at ``start_ns``, expected at ``expected_ns``, finished at ``end_ns``
  CycleTiming add(std::int64_t expected_ns, std::int64_t start_ns, std::int64_t end_ns);
  void clear();

  std::int64_t deadline_ns() const { return deadline_ns_; }
  std::uint64_t cycles() const { return cycles_; }
  std::uint64_t missed() const { return missed_; }
  std::uint64_t max_consecutive_missed() const { return max_run_; }
  const Histogram& jitter() const { return jitter_; }
  const Histogram& compute() const { return compute_; }

 private:
  std::int64_t deadline_ns_;
  std::uint64_t cycles_ = 0, missed_ = 0, run_ = 0, max_run_ = 0;
  Histogram jitter_, compute_;
};

}  // namespace parasafe
