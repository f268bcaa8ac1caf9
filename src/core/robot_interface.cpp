#include "parasafe/robot_interface.hpp"

namespace parasafe {

LinkStats LinkCounters::snapshot() const {
  auto v = [](const std::atomic<std::uint64_t>& c) { return c.load(std::memory_order_relaxed); };
  LinkStats s;
  s.received = v(received);
  s.accepted = v(accepted);
  s.corrupt = v(corrupt);
  s.duplicated = v(duplicated);
  s.reordered = v(reordered);
  s.lost = v(lost);
  s.superseded = v(superseded);
  s.timeouts = v(timeouts);
  s.send_errors = v(send_errors);
  return s;
}

SequenceTracker::Verdict SequenceTracker::classify(std::uint64_t seq, std::int64_t& lost_delta) {
  lost_delta = 0;
  if (newest_ == 0) first_ = seq;
  if (newest_ == 0 || seq > newest_) {
    const std::uint64_t gap = newest_ == 0 ? 0 : seq - newest_ - 1;
    // shift the window by seq - newest: the old newest arrived, the gap's numbers did not
    if (newest_ != 0) {
      const std::uint64_t shift = seq - newest_;
      window_ = shift >= 64 ? 0 : ((window_ << shift) | (std::uint64_t{1} << (shift - 1)));
    }
    newest_ = seq;
    lost_delta = static_cast<std::int64_t>(gap);
    return Verdict::kNew;
  }
  if (seq == newest_) return Verdict::kDuplicate;
  const std::uint64_t back = newest_ - seq - 1;  // bit index
  if (back < 64) {
    const std::uint64_t bit = std::uint64_t{1} << back;
    if (window_ & bit) return Verdict::kDuplicate;
    window_ |= bit;
    if (seq > first_) lost_delta = -1;  // counted lost when a newer one arrived; it came after all
  }
  return Verdict::kReordered;
}

}  // namespace parasafe
