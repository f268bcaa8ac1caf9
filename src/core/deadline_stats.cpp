#include "parasafe/deadline_stats.hpp"

#include <algorithm>
#include <cmath>

namespace parasafe {

Histogram::Histogram() : bins_(new std::uint64_t[kBins]()) {}

std::size_t Histogram::bin(std::int64_t ns) {
  if (ns < 0) ns = 0;  // an early start is on time
  if (ns < kFineEndNs) return static_cast<std::size_t>(ns / kFineNs);
  if (ns < kEndNs) return static_cast<std::size_t>(kFineEndNs / kFineNs + (ns - kFineEndNs) / kCoarseNs);
  return kBins - 1;
}

std::int64_t Histogram::upper_edge(std::size_t b) {
  const auto fine = static_cast<std::size_t>(kFineEndNs / kFineNs);
  if (b < fine) return static_cast<std::int64_t>(b + 1) * kFineNs;
  return kFineEndNs + static_cast<std::int64_t>(b - fine + 1) * kCoarseNs;
}

void Histogram::add(std::int64_t ns) {
  ++bins_[bin(ns)];
  ++count_;
  max_ns_ = std::max(max_ns_, ns);
}

void Histogram::clear() {
  std::fill(bins_.get(), bins_.get() + kBins, 0);
  count_ = 0;
  max_ns_ = 0;
}

std::int64_t Histogram::quantile_ns(double q) const {
  if (count_ == 0) return 0;
  if (q >= 1.0) return max_ns_;
  const auto need = static_cast<std::uint64_t>(std::ceil(std::max(q, 0.0) * static_cast<double>(count_)));
  std::uint64_t seen = 0;
  for (std::size_t b = 0; b < kBins; ++b) {
    seen += bins_[b];
    if (seen >= need && seen > 0) return std::min(upper_edge(b), max_ns_);
  }
  return max_ns_;
}

CycleTiming DeadlineStats::add(std::int64_t expected_ns, std::int64_t start_ns, std::int64_t end_ns) {
  CycleTiming c;
  c.jitter_ns = start_ns - expected_ns;
  c.compute_ns = end_ns - start_ns;
  c.missed = end_ns - expected_ns > deadline_ns_;
  jitter_.add(c.jitter_ns);
  compute_.add(c.compute_ns);
  ++cycles_;
  if (c.missed) {
    ++missed_;
    max_run_ = std::max(max_run_, ++run_);
  } else {
    run_ = 0;
  }
  return c;
}

void DeadlineStats::clear() {
  cycles_ = missed_ = run_ = max_run_ = 0;
  jitter_.clear();
  compute_.clear();
}

}  // namespace parasafe
