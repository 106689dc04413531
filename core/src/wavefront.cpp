#include "forceguide/wavefront.hpp"

#include <algorithm>

namespace forceguide {

void Wavefront::allocate(std::size_t cells, std::int32_t side, std::size_t buckets) {
  side_ = side;
  cost_.assign(cells, kNoCost);
  // Each queued cell is an entry; a cell is queued at most once per neighbour that lowers its
  // cost, plus once as a seed; and one more is written, not kept (settle_next_bucket).
  entry_cell_.assign(9 * cells + 1, 0);
  entry_next_.assign(9 * cells + 1, -1);
  bucket_head_.assign(buckets, -1);
}

void Wavefront::restart(float metres_per_unit) {
  std::fill(cost_.begin(), cost_.end(), kNoCost);
  // The border: a cost below any step's, which no step lowers.
  const auto m = static_cast<std::size_t>(side_), rows = cost_.size() / m;
  std::fill(cost_.begin(), cost_.begin() + static_cast<std::ptrdiff_t>(m), -1);
  std::fill(cost_.end() - static_cast<std::ptrdiff_t>(m), cost_.end(), -1);
  for (std::size_t r = 1; r + 1 < rows; ++r) cost_[r * m] = cost_[r * m + m - 1] = -1;
  std::fill(bucket_head_.begin(), bucket_head_.end(), -1);
  entries_ = queued_ = 0;
  next_cost_ = kNoCost;
  next_bucket_ = 0;
  metres_per_unit_ = metres_per_unit;
}

void Wavefront::seed(std::int32_t k, std::int32_t cost) {
  const auto buckets = static_cast<std::int32_t>(bucket_head_.size());
  const std::int32_t bucket = cost < buckets ? cost : cost % buckets;  // a seed's cost is below buckets
  if (cost < next_cost_) {  // the settling starts at the lowest seed
    next_cost_ = cost;
    next_bucket_ = bucket;
  }
  push(k, cost, bucket);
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

float Wavefront::way_cost(std::int32_t k, const std::vector<std::uint8_t>& weights, std::uint8_t counted) const {
  // Every cell on the way back from a settled cell holds its final cost: its predecessor's is
  // lower by at least one step into it, so at most the cost the settling has reached, and a
  // cell of such a cost was given it when its own predecessor was settled. A neighbour whose
  // cost matches is therefore a predecessor on a shortest way (a cost not yet final is higher
  // than the final one, and would make k's lower than its own).
  std::int32_t cost = cost_[static_cast<std::size_t>(k)];
  if (cost == kNoCost || cost < 0) return kUnreached;
  const std::int32_t m = side_;
  const std::int32_t offset[8] = {-m - 1, -m, -m + 1, -1, 1, m - 1, m, m + 1};
  const std::int32_t length[8] = {14, 10, 14, 10, 10, 14, 10, 14};
  std::int64_t total = 0;
  for (std::size_t guard = cost_.size(); guard > 0; --guard) {
    const std::uint8_t w = weights[static_cast<std::size_t>(k)];
    const std::int32_t counted_as = w >= counted ? w : 1;
    std::int32_t from = -1;
    for (int d = 0; d < 8 && from < 0; ++d) {
      const std::int32_t n = k + offset[d], c = cost_[static_cast<std::size_t>(n)];
      if (c >= 0 && c != kNoCost && c + length[d] * w == cost) {
        from = n;
        total += static_cast<std::int64_t>(length[d]) * counted_as;
      }
    }
    if (from < 0) break;  // a seed: what is left is its own cost
    k = from;
    cost = cost_[static_cast<std::size_t>(k)];
  }
  return static_cast<float>(total + cost) * metres_per_unit_;
}

void Wavefront::settle_next_bucket(const std::vector<std::uint8_t>& weights) {
  // Every entry of this bucket holds next_cost_ (the queued costs lie within one bucket ring of
  // it); an entry whose cell has a lower cost since is left behind.
  const auto buckets = static_cast<std::int32_t>(bucket_head_.size());
  const std::int32_t m = side_;
  const std::int32_t cost = next_cost_, bucket = next_bucket_;
  std::int32_t* const cost_of = cost_.data();
  std::int32_t* const cell = entry_cell_.data();
  std::int32_t* const next = entry_next_.data();
  std::int32_t* const heads = bucket_head_.data();
  const std::uint8_t* const weight_of = weights.data();
  std::int32_t entries = entries_, queued = queued_;
  // A step to cell `to` of length 10 or 14 (a diagonal) times the weight of the cell it enters.
  // Without a branch on whether it lowers the neighbour's cost (about one time in five,
  // unpredictably): the entry is always written, and kept only if it does. The border's weight
  // 0 never lowers a cost: its cells hold cost -1 (restart).
  auto relax = [&](std::int32_t to, std::int32_t length) {
    const std::int32_t delta = length * weight_of[to];  // < buckets: lands ahead, never wraps twice
    const std::int32_t value = cost + delta;
    const std::int32_t b = bucket + delta >= buckets ? bucket + delta - buckets : bucket + delta;
    const bool lower = value < cost_of[to];
    cost_of[to] = lower ? value : cost_of[to];
    cell[entries] = to;
    next[entries] = heads[b];
    heads[b] = lower ? entries : heads[b];
    entries += lower;
    queued += lower;
  };
  while (heads[bucket] >= 0) {
    const std::int32_t e = heads[bucket];
    heads[bucket] = next[e];
    --queued;
    const std::int32_t k = cell[e];
    if (cost_of[k] != cost) continue;  // queued again at a lower cost, settled then
    relax(k - m - 1, 14);
    relax(k - m, 10);
    relax(k - m + 1, 14);
    relax(k - 1, 10);
    relax(k + 1, 10);
    relax(k + m - 1, 14);
    relax(k + m, 10);
    relax(k + m + 1, 14);
  }
  entries_ = entries;
  queued_ = queued;
  ++next_cost_;
  next_bucket_ = bucket + 1 == buckets ? 0 : bucket + 1;
}

}  // namespace forceguide
