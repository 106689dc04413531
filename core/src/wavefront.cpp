#include "forceguide/wavefront.hpp"

#include <algorithm>

namespace forceguide {

void Wavefront::allocate(std::size_t cells, std::int32_t side, std::size_t buckets) {
  side_ = side;
  cost_.assign(cells, kNoCost);
  // Each queued cell is an entry; a cell is queued at most once per neighbour that lowers its
  // cost, plus once as a seed.
  entry_cell_.assign(9 * cells, 0);
  entry_next_.assign(9 * cells, -1);
  bucket_head_.assign(buckets, -1);
}

void Wavefront::restart(float metres_per_unit) {
  std::fill(cost_.begin(), cost_.end(), kNoCost);
  std::fill(bucket_head_.begin(), bucket_head_.end(), -1);
  entries_ = queued_ = 0;
  next_cost_ = kNoCost;
  next_bucket_ = 0;
  metres_per_unit_ = metres_per_unit;
}

void Wavefront::seed(std::int32_t k, std::int32_t cost) {
  next_cost_ = std::min(next_cost_, cost);  // the settling starts at the lowest seed
  next_bucket_ = next_cost_ % static_cast<std::int32_t>(bucket_head_.size());
  push(k, cost, cost % static_cast<std::int32_t>(bucket_head_.size()));
}

void Wavefront::push(std::int32_t k, std::int32_t cost, std::int32_t bucket) {
  std::int32_t& known = cost_[static_cast<std::size_t>(k)];
  if (cost >= known) return;  // also every settled cell: its cost is below any cost queued now
  known = cost;
  const auto e = static_cast<std::size_t>(entries_++);
  std::int32_t& head = bucket_head_[static_cast<std::size_t>(bucket)];
  entry_cell_[e] = k;
  entry_next_[e] = head;
  head = static_cast<std::int32_t>(e);
  ++queued_;
}

void Wavefront::settle_next_bucket(const std::vector<std::uint8_t>& weights) {
  // Every entry of this bucket holds next_cost_ (the queued costs lie within one bucket ring of
  // it); an entry whose cell has a lower cost since is left behind.
  const auto buckets = static_cast<std::int32_t>(bucket_head_.size());
  const std::int32_t m = side_;
  const std::int32_t offset[8] = {-m - 1, -m, -m + 1, -1, 1, m - 1, m, m + 1};
  const std::int32_t step[8] = {14, 10, 14, 10, 10, 14, 10, 14};
  const std::int32_t cost = next_cost_, bucket = next_bucket_;
  std::int32_t& head = bucket_head_[static_cast<std::size_t>(bucket)];
  while (head >= 0) {
    const auto e = static_cast<std::size_t>(head);
    head = entry_next_[e];
    --queued_;
    const std::int32_t k = entry_cell_[e];
    if (cost_[static_cast<std::size_t>(k)] != cost) continue;  // queued again at a lower cost, settled then
    for (int d = 0; d < 8; ++d) {
      const std::int32_t to = k + offset[d];
      const std::uint8_t weight = weights[static_cast<std::size_t>(to)];
      if (weight == 0) continue;  // the border, off the grid
      const std::int32_t delta = step[d] * weight;  // < buckets: lands ahead, never wraps twice
      const std::int32_t to_bucket = bucket + delta;
      push(to, cost + delta, to_bucket >= buckets ? to_bucket - buckets : to_bucket);
    }
  }
  ++next_cost_;
  next_bucket_ = bucket + 1 == buckets ? 0 : bucket + 1;
}

}  // namespace forceguide
