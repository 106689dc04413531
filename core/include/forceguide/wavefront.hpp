// Wavefront (the distances through free cells of the LocalPlanner's eq. 4.22, computed as ROS
// base_local_planner's map_grid does): Dijkstra over the planner's grid, 8-connected, from seed
// cells, each step weighted by the cell it enters. Steps cost 10 and 14 (sqrt 2, to 1 %): integer
// costs let a bucket queue (Dial's algorithm) replace the heap. Its buckets are circular, as wide
// as the largest step, so every cost is exact however large; a cell queued again at a lower
// cost leaves its old entry behind, skipped when its bucket comes.
//
// Settled on demand: distance() settles buckets, in order of cost, only until the cell asked
// for is final. A plan reads the cells about its shapes, not the whole grid; what it reads is
// the exact shortest way all the same: Dijkstra settles in order of cost, so every cell not yet
// settled costs at least the next bucket's cost, and a cell whose cost (through the settled
// cells) is no more than that plus the least step into it can be lowered by none of them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace forceguide {

class Wavefront {
 public:
  static constexpr float kUnreached = 1e3f;  ///< [m] the distance where no way leads
  static constexpr std::int32_t kNoCost = std::numeric_limits<std::int32_t>::max();

  /// Buffers for a grid of `cells` cells (padded: a border of weight 0 that no step enters, so
  /// that a cell's eight neighbours are fixed offsets, `side` its width) and `buckets` buckets,
  /// which must exceed the largest step (14 x the heaviest weight) and the seeds' spread.
  void allocate(std::size_t cells, std::int32_t side, std::size_t buckets);
  /// Forgets the wavefront: nothing reached, nothing queued. `metres_per_unit`: a cost unit.
  void restart(float metres_per_unit);
  /// Queues cell k at `cost` (its own cost if lower).
  void seed(std::int32_t k, std::int32_t cost);
  bool seeded() const { return queued_ > 0; }
  /// The cost [m] of the way distance() found from cell k (settled: distance(k) called) to the
  /// seeds, with each step into a cell lighter than `counted` counted at weight 1 and each into
  /// one of `counted` or more at its weight; plus the seed's own cost (a distance). kUnreached
  /// where no way leads. The way is followed back from k along the cells whose cost plus the
  /// step into the next equals the next's (the first such neighbour, in a fixed order).
  float way_cost(std::int32_t k, const std::vector<std::uint8_t>& weights, std::uint8_t counted) const;
  /// The distance [m] to cell k (padded index), kUnreached where no way leads; settles what the
  /// exact value takes. `weights`: the step weight of each cell (0: never entered).
  float distance(std::int32_t k, const std::vector<std::uint8_t>& weights) {
    // Final once no cell still to settle can lower it: those cost next_cost_ or more, and a step
    // from one into k at least 10 times k's weight (so a cell of an obstacle's band, weight 50,
    // is final long before its own bucket comes).
    const std::int32_t entering = 10 * weights[static_cast<std::size_t>(k)];
    while (queued_ > 0 && cost_[static_cast<std::size_t>(k)] - entering > next_cost_) {
      if (bucket_head_[static_cast<std::size_t>(next_bucket_)] >= 0) {
        settle_next_bucket(weights);
      } else {  // an empty bucket (most are: costs step by 10 and 14)
        ++next_cost_;
        next_bucket_ = next_bucket_ + 1 == static_cast<std::int32_t>(bucket_head_.size()) ? 0 : next_bucket_ + 1;
      }
    }
    const std::int32_t c = cost_[static_cast<std::size_t>(k)];
    return c == kNoCost ? kUnreached : static_cast<float>(c) * metres_per_unit_;
  }

 private:
  void push(std::int32_t k, std::int32_t cost, std::int32_t bucket);
  void settle_next_bucket(const std::vector<std::uint8_t>& weights);

  std::int32_t side_ = 0;
  std::vector<std::int32_t> cost_;         ///< per cell, 10 per cell step, through the settled cells
  std::vector<std::int32_t> entry_cell_, entry_next_;  ///< the queue's entries: a cell, the next in its bucket
  std::vector<std::int32_t> bucket_head_;  ///< the first entry of each circular bucket of cost
  std::int32_t entries_ = 0, queued_ = 0;  ///< entries made, entries not yet taken
  std::int32_t next_cost_ = 0, next_bucket_ = 0;  ///< the bucket to settle next, and its cost
  float metres_per_unit_ = 0.0f;
};

}  // namespace forceguide
