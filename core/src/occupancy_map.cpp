#include "forceguide/occupancy_map.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "validation.hpp"

namespace forceguide {

namespace {
constexpr double kPi = 3.14159265358979323846;


// Median of five values by a sorting network, without branches to mispredict: each step
// swaps w[a] and w[b] if w[b] < w[a].
inline double median_of_five(double* w) {
  auto order = [w](int a, int b) {
    const double lo = w[a], hi = w[b];
    const bool swap = hi < lo;
    w[a] = swap ? hi : lo;
    w[b] = swap ? lo : hi;
  };
  order(0, 1); order(3, 4); order(0, 3); order(1, 4); order(1, 2); order(2, 3); order(1, 2);
  return w[2];
}

// Median of m values (m <= 31): the sorting network for the usual 5, nth_element otherwise.
double median(double* w, int m) {
  if (m == 5) return median_of_five(w);
  std::nth_element(w, w + m / 2, w + m);
  return w[m / 2];
}

constexpr double kMaxOdometry = 1e6;  // [m] far below int32 cells at any resolution >= 1 mm
constexpr double kRangeEdge = 0.5;  // [m] returns within this of max_range may come and go
// [cells] The shadow this deep behind a return is bounded by the return itself and by rays from
// the obstacle's silhouette; deeper, an unknown cell blocks as a whole cell.
constexpr double kShadowCells = 3.0;
// [cells] A neighbouring beam this much farther makes a return a silhouette (a surface seen at
// grazing incidence steps by less, but for its farthest beams).
constexpr double kEdgeCells = 3.0;

bool is_no_return(double range, double max_range) { return range >= max_range; }  // clean_ ranges: NaN is not

constexpr std::size_t kLanes = 16;    // cells per block of a loop over a row (bytes: one vector)
constexpr std::size_t kBoxLanes = 4;  // cells per block of a box's disc row (floats: one vector)

// best[i] = min(best[i], dx2 + min(left[i], right[i])) for i < stride, a multiple of kLanes: a
// row of the distance field against its cells dx away on either side.
template <typename T>
void lower_by_neighbours(T* __restrict best, const T* __restrict left, const T* __restrict right, T dx2, std::size_t stride) {
  for (std::size_t ix = 0; ix < stride; ix += kLanes)
    for (std::size_t l = 0; l < kLanes; ++l) {
      const std::size_t i = ix + l;
      const auto via = static_cast<T>(dx2 + (left[i] < right[i] ? left[i] : right[i]));
      best[i] = via < best[i] ? via : best[i];
    }
}

inline float distance_outside(float v, float lo, float hi) {  // how far v lies outside [lo, hi]
  const float below = lo - v, above = v - hi;
  const float out = below > above ? below : above;
  return out > 0.0f ? out : 0.0f;
}

// dx2[j] = the squared distance from centre[j] to [lo, hi] for j < lanes, a multiple of
// kBoxLanes: one for each column of a box's disc. The centres beyond the grid are infinite
// (-inf to the left, +inf to the right), and so is their distance.
void box_dx2(const float* __restrict centre, float lo, float hi, float* __restrict dx2, std::size_t lanes) {
  for (std::size_t j0 = 0; j0 < lanes; j0 += kBoxLanes)
    for (std::size_t l = 0; l < kBoxLanes; ++l) {
      const float ex = distance_outside(centre[j0 + l], lo, hi);
      dx2[j0 + l] = ex * ex;
    }
}

// One row of box b's disc, `lanes` cells from row[0] (rounded up to whole blocks): where the
// box is nearer (strictly) than the nearest so far, it becomes the nearest. The squared distance
// is dx^2 (span) + dy^2, plus the mask: 0 within the disc (x + 0 is x), inf beyond it.
void stamp_box_row(float* __restrict row, std::int32_t* __restrict owner, const float* __restrict span,
                   const float* __restrict mask, float ey2, std::int32_t b, std::size_t lanes) {
  for (std::size_t j0 = 0; j0 < lanes; j0 += kBoxLanes)
    for (std::size_t l = 0; l < kBoxLanes; ++l) {
      const std::size_t j = j0 + l;
      const float e2 = (span[j] + ey2) + mask[j];
      const std::int32_t nearer = -static_cast<std::int32_t>(e2 < row[j]);  // all ones where nearer
      row[j] = e2 < row[j] ? e2 : row[j];
      owner[j] = (b & nearer) | (owner[j] & ~nearer);
    }
}

// out[i] = sqrt(in[i]) for i < n, in blocks of kLanes (vectorised: this file is compiled
// without errno for the square roots, see core/CMakeLists.txt).
void square_roots(const float* __restrict in, float* __restrict out, std::size_t n) {
  std::size_t i = 0;
  for (; i + kLanes <= n; i += kLanes)
    for (std::size_t l = 0; l < kLanes; ++l) out[i + l] = std::sqrt(in[i + l]);
  for (; i < n; ++i) out[i] = std::sqrt(in[i]);
}

inline std::int32_t floor_to_int(double v) {  // |v| well inside int32 (odometry in cells)
  const auto i = static_cast<std::int32_t>(v);
  return i - (v < static_cast<double>(i) ? 1 : 0);
}
}  // namespace

void OccupancyMapParams::validate() const {
  detail::require_positive(resolution, "OccupancyMapParams.resolution");
  if (resolution < 1e-3) detail::fail("OccupancyMapParams.resolution", "at least 1 mm", resolution);
  detail::require_positive(size, "OccupancyMapParams.size");
  if (size / resolution > 1000.0) detail::fail("OccupancyMapParams.size", "at most 1000 cells per side", size);
  if (median_window < 1 || median_window % 2 == 0 || median_window > 31)
    detail::fail("OccupancyMapParams.median_window", "an odd number of beams in [1, 31]", median_window);
  detail::require_positive(max_range, "OccupancyMapParams.max_range");
  detail::require_non_negative(min_range, "OccupancyMapParams.min_range");
  if (!(min_range < max_range)) detail::fail("OccupancyMapParams.min_range", "below max_range", min_range);
  detail::require_non_negative(memory_time, "OccupancyMapParams.memory_time");
  detail::require_non_negative(free_memory_time, "OccupancyMapParams.free_memory_time");
  detail::require_non_negative(shadow_memory_time, "OccupancyMapParams.shadow_memory_time");
  detail::require_non_negative(suspect_time, "OccupancyMapParams.suspect_time");
  if (suspect_time > memory_time) detail::fail("OccupancyMapParams.suspect_time", "at most memory_time", suspect_time);
  if (suspect_cells < 1 || suspect_cells > 1000)
    detail::fail("OccupancyMapParams.suspect_cells", "in [1, 1000]", suspect_cells);
  detail::require_non_negative(initial_free_radius, "OccupancyMapParams.initial_free_radius");
  if (initial_free_radius > 0.5 * size)
    detail::fail("OccupancyMapParams.initial_free_radius", "at most size / 2", initial_free_radius);
  detail::require_positive(clearance_cap, "OccupancyMapParams.clearance_cap");
  if (clearance_cap > 0.5 * size) detail::fail("OccupancyMapParams.clearance_cap", "at most size / 2", clearance_cap);
  detail::require_finite(laser_position.x, "OccupancyMapParams.laser_position.x");
  detail::require_finite(laser_position.y, "OccupancyMapParams.laser_position.y");
  detail::require_finite(laser_yaw, "OccupancyMapParams.laser_yaw");
  detail::require_positive(footprint_half_x, "OccupancyMapParams.footprint_half_x");
  detail::require_positive(footprint_half_y, "OccupancyMapParams.footprint_half_y");
  if (max_beams < 1 || max_beams > 100000)
    detail::fail("OccupancyMapParams.max_beams", "in [1, 100000]", static_cast<double>(max_beams));
}

void OccupancyMap::allocate_distance_scratch() {
  const auto n = static_cast<std::size_t>(n_), cap = static_cast<std::size_t>(cap_cells_);
  stride_ = (n + kLanes - 1) / kLanes * kLanes;
  distances_fit_bytes_ = (cap + 1) * (cap + 1) + cap * cap <= 255;  // dx^2 + column^2 at most
  const std::size_t scratch = column_cells() + stride_ + (stride_ + 2 * cap) + stride_;  // column, gap, padded, best
  if (distances_fit_bytes_) byte_scratch_.assign(scratch, 0);
  else float_scratch_.assign(scratch, 0.0f);
  for (std::size_t i = 0; i <= (cap + 1) * (cap + 1); ++i) sqrt_of_.push_back(std::sqrt(static_cast<float>(i)));
  // The boxes' scratch: the cap and a block of kBoxLanes each side of a row, "no box" throughout.
  box_stride_ = n + 2 * cap + kBoxLanes;
  box_far_ = static_cast<float>((cap_cells_ * params_.resolution) * (cap_cells_ * params_.resolution));
  box_d2_.assign(n * box_stride_, box_far_);
  box_owner_.assign(n * box_stride_, -1);
  span_buffer_.assign((2 * cap + 1 + kBoxLanes + kBoxLanes - 1) / kBoxLanes * kBoxLanes, 0.0f);
  // Cell centres along an axis [m], from cap cells before the grid to a disc's row beyond it:
  // padded_centres_[cap + i] is the centre of column i; infinite beyond the grid.
  const float inf = std::numeric_limits<float>::infinity();
  padded_centres_.assign(n + span_buffer_.size(), inf);
  for (std::size_t i = 0; i < cap; ++i) padded_centres_[i] = -inf;
  for (std::size_t i = 0; i < n; ++i) padded_centres_[cap + i] = static_cast<float>(origin() + (static_cast<double>(i) + 0.5) * params_.resolution);
  disc_mask_.assign(2 * cap + 1 + kBoxLanes, std::numeric_limits<float>::infinity());
  std::fill(disc_mask_.begin(), disc_mask_.begin() + static_cast<std::ptrdiff_t>(2 * cap + 1), 0.0f);
}

OccupancyMap::OccupancyMap(const OccupancyMapParams& params) : params_(params) {
  params_.validate();
  n_ = static_cast<int>(std::ceil(params_.size / params_.resolution - 1e-9));
  origin_ = origin();
  inverse_resolution_ = 1.0 / params_.resolution;
  near_returns2_ = 0.49 * 0.49 * params_.resolution * params_.resolution;
  cap_cells_ = static_cast<int>(std::ceil(params_.clearance_cap / params_.resolution));
  allocate_distance_scratch();
  const auto cells = static_cast<std::size_t>(n_) * static_cast<std::size_t>(n_);
  in_view_.assign(cells, 0);
  cell_beam_.assign(cells, -1);
  cell_range_.assign(cells, 0.0f);
  filtered_.assign(params_.max_beams, 0.0);
  clean_.assign(params_.max_beams, 0.0);
  valid_run_.assign(params_.max_beams, 0);
  beam_first_.assign(params_.max_beams + 1, 0);
  beam_cells_.assign(cells, 0);
  beam_cell_ranges_.assign(cells, 0.0f);
  shadowed_.assign(cells, 0);
  grid_.assign(cells, CellState::kUnknown);
  returned_.assign(cells, 0);
  distance_.assign(cells, 0.0f);
  box_.assign(cells, Box{});
  centre_buffer_.resize(static_cast<std::size_t>(n_));
  for (int i = 0; i < n_; ++i) centre_buffer_[static_cast<std::size_t>(i)] = static_cast<float>(origin() + (i + 0.5) * params_.resolution);
  for (int dy = -cap_cells_; dy <= cap_cells_; ++dy)
    disc_half_.push_back(static_cast<int>(std::sqrt(static_cast<double>(cap_cells_ * cap_cells_ - dy * dy))));
  boxed_.assign(cells, 0);
  boxed_list_.reserve(cells);
  obstacle_distance_.assign(cells, 0.0f);
  nearest_box_.assign(cells, -1);
  world_cx_.assign(cells, 0);
  world_cy_.assign(cells, 0);
  world_slot_.assign(cells, 0);
  // The memories are rolling windows over world cells: a power of two per side (a mask, not a
  // modulo) wider than the grid's diagonal, so that the cells of one grid never share a slot.
  memory_n_ = 1;
  while (memory_n_ < static_cast<int>(std::ceil(1.5 * n_))) memory_n_ *= 2;
  const auto slots = static_cast<std::size_t>(memory_n_) * static_cast<std::size_t>(memory_n_);
  memory_.assign(slots, MemorySlot{});
  memory_list_.reserve(slots);
  free_memory_.assign(slots, FreeSlot{});
  beam_cos_.assign(params_.max_beams, 1.0);
  beam_sin_.assign(params_.max_beams, 0.0);
  const double res = params_.resolution, o = origin();
  for (int iy = 0; iy < n_; ++iy)
    for (int ix = 0; ix < n_; ++ix)
      if (in_footprint(o + (ix + 0.5) * res, o + (iy + 0.5) * res, 0.0)) footprint_cells_.push_back(index(ix, iy));
  reset();
}

void OccupancyMap::reset() {
  pose_x_ = pose_y_ = pose_yaw_ = 0.0;  // scan_count_ goes on: a planner's fields must not match
  reset_scan_frame();
  std::fill(grid_.begin(), grid_.end(), CellState::kUnknown);
  std::fill(returned_.begin(), returned_.end(), std::uint8_t{0});
  std::fill(boxed_.begin(), boxed_.end(), std::uint8_t{0});
  std::fill(shadowed_.begin(), shadowed_.end(), std::uint8_t{0});
  for (MemorySlot& m : memory_) {
    m.seen = -std::numeric_limits<double>::infinity();
    m.listed = 0;
  }
  memory_list_.clear();
  for (FreeSlot& f : free_memory_) f.seen = -std::numeric_limits<double>::infinity();
  table_geometry_ = {};
  initial_disc_pending_ = true;
  stats_ = {};
  mark_footprint_free();
  compute_distance_field();
}

void OccupancyMap::move(const Twist& twist, double dt) {
  // A motion that is not a number, or that would take the pose where cell indices overflow: the
  // map no longer knows where it is and forgets everything (every cell blocks until a scan).
  const bool finite = std::isfinite(twist.vx) && std::isfinite(twist.vy) && std::isfinite(twist.wz) && std::isfinite(dt);
  if (!finite || std::abs(twist.vx * dt) + std::abs(twist.vy * dt) + std::abs(pose_x_) + std::abs(pose_y_) > kMaxOdometry) {
    reset();
    initial_disc_pending_ = false;  // the robot has not just been placed: nothing is seen free
    return;
  }
  // Exact integration of a constant twist over dt (an arc), in the odometry frame.
  const Pose motion = twist_motion(twist, dt);
  const double dx = motion.x, dy = motion.y, dtheta = motion.yaw;
  const double c = std::cos(pose_yaw_), s = std::sin(pose_yaw_);
  pose_x_ += c * dx - s * dy;
  pose_y_ += s * dx + c * dy;
  pose_yaw_ = wrap_angle(pose_yaw_ + dtheta);
  // The grid stays in the robot frame of its scan: compose the motion into the transform that
  // takes a point of the current robot frame there.
  const double cd = std::cos(dtheta), sd = std::sin(dtheta);
  const double tx = to_scan_c_ * dx - to_scan_s_ * dy + to_scan_x_;
  const double ty = to_scan_s_ * dx + to_scan_c_ * dy + to_scan_y_;
  const double c2 = to_scan_c_ * cd - to_scan_s_ * sd, s2 = to_scan_s_ * cd + to_scan_c_ * sd;
  to_scan_x_ = tx;
  to_scan_y_ = ty;
  to_scan_c_ = c2;
  to_scan_s_ = s2;
}

void OccupancyMap::reset_scan_frame() {
  to_scan_x_ = to_scan_y_ = to_scan_s_ = 0.0;
  to_scan_c_ = 1.0;
}

void OccupancyMap::median_filter(const ScanView& scan) {
  // clean_: every valid beam clamped to max_range (no return = max_range), NaN if invalid.
  const int half = params_.median_window / 2;
  const int count = static_cast<int>(scan.count);
  double window[31];
  for (int b = 0; b < count; ++b) {
    if (std::isnan(clean_[static_cast<std::size_t>(b)])) {  // an invalid beam stays invalid
      filtered_[static_cast<std::size_t>(b)] = clean_[static_cast<std::size_t>(b)];
      continue;
    }
    if (half == 2 && b >= 2 && b + 2 < count && valid_run_[static_cast<std::size_t>(b + 2)] >= 5) {
      double five[5];  // the usual window: five valid beams, straight into the sorting network
      std::copy(clean_.data() + b - 2, clean_.data() + b + 3, five);
      filtered_[static_cast<std::size_t>(b)] = median_of_five(five);
      continue;
    }
    int m = 0;
    const int lo = std::max(0, b - half), hi = std::min(count - 1, b + half);
    for (int j = lo; j <= hi; ++j) window[m++] = clean_[static_cast<std::size_t>(j)];
    if (valid_run_[static_cast<std::size_t>(hi)] < hi - lo + 1) {  // an invalid beam in the window
      m = 0;
      for (int j = lo; j <= hi; ++j)
        if (!std::isnan(clean_[static_cast<std::size_t>(j)])) window[m++] = clean_[static_cast<std::size_t>(j)];
    }
    filtered_[static_cast<std::size_t>(b)] = median(window, m);
  }
}

void OccupancyMap::rebuild_polar_table(const ScanView& scan) {
  const double res = params_.resolution, o = origin();
  const double c = std::cos(-params_.laser_yaw), s = std::sin(-params_.laser_yaw);
  for (int iy = 0; iy < n_; ++iy) {
    for (int ix = 0; ix < n_; ++ix) {
      const double x = o + (ix + 0.5) * res - params_.laser_position.x;
      const double y = o + (iy + 0.5) * res - params_.laser_position.y;
      const double lx = c * x - s * y, ly = s * x + c * y;
      const double beam = std::round((std::atan2(ly, lx) - scan.angle_min) / scan.angle_increment);
      const std::size_t k = index(ix, iy);
      cell_beam_[k] = (beam >= 0.0 && beam < static_cast<double>(scan.count)) ? static_cast<int>(beam) : -1;
      in_view_[k] = cell_beam_[k] >= 0 ? 1 : 0;
      cell_range_[k] = static_cast<float>(std::hypot(lx, ly));
    }
  }
  sort_cells_by_beam(scan.count);
  for (std::size_t b = 0; b < scan.count; ++b) {  // beam directions in the robot frame
    const double bearing = params_.laser_yaw + scan.angle_min + static_cast<double>(b) * scan.angle_increment;
    beam_cos_[b] = std::cos(bearing);
    beam_sin_[b] = std::sin(bearing);
  }
  table_geometry_ = scan;
}

void OccupancyMap::sort_cells_by_beam(std::size_t beams) {
  // A counting sort of the cells in view by beam, then each beam's cells by range.
  std::fill(beam_first_.begin(), beam_first_.begin() + static_cast<std::ptrdiff_t>(beams + 1), 0);
  for (const int beam : cell_beam_)
    if (beam >= 0) ++beam_first_[static_cast<std::size_t>(beam) + 1];
  for (std::size_t b = 0; b < beams; ++b) beam_first_[b + 1] += beam_first_[b];
  for (std::size_t k = 0; k < cell_beam_.size(); ++k)  // beam_first_[b] moves on to where b + 1 starts
    if (cell_beam_[k] >= 0) beam_cells_[static_cast<std::size_t>(beam_first_[static_cast<std::size_t>(cell_beam_[k])]++)] = static_cast<std::int32_t>(k);
  for (std::size_t b = beams; b > 0; --b) beam_first_[b] = beam_first_[b - 1];
  beam_first_[0] = 0;
  for (std::size_t b = 0; b < beams; ++b) {
    std::int32_t* first = beam_cells_.data() + beam_first_[b];
    std::int32_t* last = beam_cells_.data() + beam_first_[b + 1];
    std::sort(first, last, [this](std::int32_t i, std::int32_t j) {
      return cell_range_[static_cast<std::size_t>(i)] < cell_range_[static_cast<std::size_t>(j)];
    });
    for (std::int32_t* c = first; c != last; ++c)
      beam_cell_ranges_[static_cast<std::size_t>(c - beam_cells_.data())] = cell_range_[static_cast<std::size_t>(*c)];
  }
}

const ScanStats& OccupancyMap::update(const ScanView& scan, double time) {
  stats_ = {};
  ++scan_count_;
  reset_scan_frame();  // the grid is rebuilt in the robot frame of now
  stats_.beams = scan.count;
  auto reject = [this](const char* why) -> const ScanStats& {
    stats_.accepted = false;
    stats_.rejected_because = why;
    std::fill(grid_.begin(), grid_.end(), CellState::kUnknown);
    std::fill(boxed_.begin(), boxed_.end(), std::uint8_t{0});
    std::fill(shadowed_.begin(), shadowed_.end(), std::uint8_t{0});
    mark_footprint_free();
    compute_distance_field();
    return stats_;
  };
  if (!std::isfinite(time)) return reject("the scan's time is not finite");
  if (scan.count == 0 || scan.ranges == nullptr) return reject("empty scan");
  if (scan.count > params_.max_beams) return reject("more beams than OccupancyMapParams.max_beams");
  if (!(std::isfinite(scan.angle_min) && std::isfinite(scan.angle_increment) && scan.angle_increment > 0.0))
    return reject("angle_min and angle_increment must be finite, the increment > 0");
  const double expected = (scan.angle_max - scan.angle_min) / scan.angle_increment + 1.0;
  if (!(std::abs(expected - static_cast<double>(scan.count)) < 1.0 + 1e-6))
    return reject("the beam count does not match angle_min, angle_max and angle_increment");

  for (std::size_t b = 0; b < scan.count; ++b) {
    const double r = scan.ranges[b];
    const bool no_return = r == std::numeric_limits<double>::infinity() ? params_.inf_is_no_return
                                                                         : std::isfinite(r) && r >= params_.max_range;
    const bool hit = std::isfinite(r) && r >= params_.min_range && r < params_.max_range;
    if (hit || no_return) {
      ++stats_.valid;
      if (hit) ++stats_.returns;
      clean_[b] = hit ? r : params_.max_range;
    } else {
      ++stats_.invalid;
      clean_[b] = std::numeric_limits<double>::quiet_NaN();
    }
  }
  if (stats_.valid == 0) return reject("no valid beam");
  for (std::size_t b = 0, run = 0; b < scan.count; ++b) {  // valid beams ending at b, in a row
    run = std::isnan(clean_[b]) ? 0 : run + 1;
    valid_run_[b] = static_cast<int>(run);
  }
  stats_.accepted = true;
  median_filter(scan);
  if (scan.count != table_geometry_.count || scan.angle_min != table_geometry_.angle_min ||
      scan.angle_increment != table_geometry_.angle_increment)
    rebuild_polar_table(scan);

  classify_cells(scan.count);
  if (initial_disc_pending_) remember_disc_free(params_.initial_free_radius, time);
  initial_disc_pending_ = false;
  std::fill(returned_.begin(), returned_.end(), std::uint8_t{0});
  std::fill(boxed_.begin(), boxed_.end(), std::uint8_t{0});
  remember(scan, time);
  remember_free(time);
  project_memory(time);
  stats_.contradicts_memory = stats_.contradicted >= static_cast<std::size_t>(params_.suspect_cells);
  project_free(time);
  mark_footprint_free();
  compute_distance_field();
  return stats_;
}

void OccupancyMap::classify_cells(std::size_t beams) {
  // Each cell against the beam that covers its bearing: nearer than the return -> free, at the
  // return -> occupied, beyond it -> unknown, and shadowed just behind a return. A beam's cells
  // are walked outwards (the polar table sorts them by range), so that the walk stops past the
  // shadow: the cells beyond, and those outside the field of view, keep the fill (unknown).
  std::fill(grid_.begin(), grid_.end(), CellState::kUnknown);
  std::fill(shadowed_.begin(), shadowed_.end(), std::uint8_t{0});
  const float half_cell = static_cast<float>(0.5 * params_.resolution);
  const std::int32_t* cell = beam_cells_.data();
  const float* range = beam_cell_ranges_.data();
  for (std::size_t b = 0; b < beams; ++b) {
    // The ranges that bound the beam's free, occupied and shadowed cells (-1: none).
    const double r = filtered_[b];
    const float free_below = std::isnan(r) ? -1.0f : static_cast<float>(r) - half_cell;
    const float occupied_below = (std::isnan(r) || is_no_return(r, params_.max_range)) ? -1.0f : static_cast<float>(r) + half_cell;
    const float shadow_below = occupied_below < 0.0f ? -1.0f : static_cast<float>(r + kShadowCells * params_.resolution);
    auto i = static_cast<std::size_t>(beam_first_[b]);
    const auto end = static_cast<std::size_t>(beam_first_[b + 1]);
    for (; i < end && range[i] < free_below; ++i) grid_[static_cast<std::size_t>(cell[i])] = CellState::kFree;
    for (; i < end && range[i] <= occupied_below; ++i) grid_[static_cast<std::size_t>(cell[i])] = CellState::kOccupied;
    for (; i < end && range[i] <= shadow_below; ++i) shadowed_[static_cast<std::size_t>(cell[i])] = 1;
  }
}

// The helpers of remember(), inline: they run for every return.
inline std::size_t OccupancyMap::slot_of(std::int32_t cx, std::int32_t cy) const {
  const auto mask = static_cast<std::uint32_t>(memory_n_ - 1);  // two's complement: a floor modulo
  return static_cast<std::size_t>(static_cast<std::uint32_t>(cy) & mask) * static_cast<std::size_t>(memory_n_) +
         static_cast<std::size_t>(static_cast<std::uint32_t>(cx) & mask);
}

inline int OccupancyMap::surface_pieces(Vec2 p, Vec2 q) const {
  // Neighbouring returns are usually much nearer than half a cell, so hypot (slow) only where
  // they may not be: below 0.49 of a cell the quotient's ceiling is at most 1, no piece between.
  const double dx = q.x - p.x, dy = q.y - p.y;
  if (dx * dx + dy * dy < near_returns2_) return 1;
  return static_cast<int>(std::ceil(std::hypot(dx, dy) / (0.5 * params_.resolution)));
}

inline int OccupancyMap::cell_at(Vec2 q) const {
  // floor(g) lies in [0, n) exactly where g does, and is then g truncated: no floor needed.
  const double gx = (q.x - origin_) * inverse_resolution_, gy = (q.y - origin_) * inverse_resolution_;
  if (!(gx >= 0.0 && gy >= 0.0 && gx < n_ && gy < n_)) return -1;  // also NaN
  return static_cast<int>(index(static_cast<int>(gx), static_cast<int>(gy)));
}

inline void OccupancyMap::mark_return(Vec2 q) { mark_return_in(cell_at(q)); }

inline void OccupancyMap::mark_return_in(int k) {
  if (k < 0) return;
  grid_[static_cast<std::size_t>(k)] = CellState::kOccupied;
  returned_[static_cast<std::size_t>(k)] = 1;
}

inline void OccupancyMap::add_box_point(Vec2 q) { add_box_point_in(cell_at(q), q); }

inline void OccupancyMap::add_box_point_in(int cell, Vec2 q) {
  if (cell < 0) return;
  const auto k = static_cast<std::size_t>(cell);
  if (!boxed_[k]) box_[k] = Box{};
  box_[k].add(static_cast<float>(q.x), static_cast<float>(q.y));
  boxed_[k] = 1;
}

inline void OccupancyMap::add_surface_point(double x, double y, double wx, double wy, double time) {
  add_surface_point_in(cell_at({x, y}), {x, y}, wx, wy, time);
}

inline void OccupancyMap::add_surface_point_in(int cell, Vec2 q, double wx, double wy, double time) {
  const double inv = inverse_resolution_;
  add_box_point_in(cell, q);  // geometry only: the cell's state is the filtered scan's
  const std::int32_t cx = floor_to_int(wx * inv), cy = floor_to_int(wy * inv);
  const std::size_t slot = slot_of(cx, cy);
  MemorySlot& m = memory_[slot];
  const bool same_scan = m.listed && m.cx == cx && m.cy == cy && m.seen == time;
  if (same_scan) {  // the box of this scan's returns in the world cell
    m.lo = {std::min(m.lo.x, wx), std::min(m.lo.y, wy)};
    m.hi = {std::max(m.hi.x, wx), std::max(m.hi.y, wy)};
    return;
  }
  m.cx = cx;
  m.cy = cy;
  m.lo = m.hi = {wx, wy};  // the returns themselves: quantised once, not twice
  m.seen = time;
  if (!m.listed) {
    m.listed = 1;
    memory_list_.push_back(slot);  // capacity reserved: the list never exceeds the slots
  }
}

void OccupancyMap::remember(const ScanView& scan, double time) {
  // The filtered returns are the classification's evidence (occupied cells). The obstacles'
  // geometry is what the laser measured, raw: each return is a point of a surface, remembered
  // in the odometry frame, and the surface runs on to the next beam's return unless the range
  // jumps there by kEdgeCells or more (a silhouette); from a silhouette, the side of the shadow
  // behind it is the ray beyond it. The shadow just behind the returns needs no other geometry:
  // whatever enters it crosses the surface or a ray. Raw, because the median filter erodes a
  // silhouette by half its window; a noise spike becomes an obstacle, which only costs a stop.
  const double res = params_.resolution, jump = kEdgeCells * res;
  const double cp = std::cos(pose_yaw_), sp = std::sin(pose_yaw_);
  const double lx = params_.laser_position.x, ly = params_.laser_position.y;
  auto hit = [&](double r) { return r < params_.max_range; };  // false for NaN (invalid)
  auto point = [&](std::size_t b, double r) { return Vec2{lx + r * beam_cos_[b], ly + r * beam_sin_[b]}; };
  auto surface = [&](Vec2 q) {  // robot frame
    add_surface_point(q.x, q.y, pose_x_ + cp * q.x - sp * q.y, pose_y_ + sp * q.x + cp * q.y, time);
  };
  const std::size_t count = scan.count;
  for (std::size_t b = 0; b < count; ++b) {
    // The filtered return's cell is occupied (grid_ and returned_ only: independent of the
    // geometry below). Usually the raw return is the same, and so is its cell.
    const double r = clean_[b], f = filtered_[b];
    if (!hit(r)) {
      if (hit(f)) mark_return(point(b, f));
      continue;
    }
    const Vec2 p = point(b, r);
    const int cell = cell_at(p);
    if (f == r) mark_return_in(cell);
    else if (hit(f)) mark_return(point(b, f));
    add_surface_point_in(cell, p, pose_x_ + cp * p.x - sp * p.y, pose_y_ + sp * p.x + cp * p.y, time);
    const bool next = b + 1 < count && hit(clean_[b + 1]);
    if (next && std::abs(clean_[b + 1] - r) < jump) {  // the surface between the two returns
      const Vec2 q = point(b + 1, clean_[b + 1]);
      const int pieces = surface_pieces(p, q);
      for (int j = 1; j < pieces; ++j) {
        const double w = static_cast<double>(j) / pieces;
        surface({p.x + w * (q.x - p.x), p.y + w * (q.y - p.y)});
      }
    }
    const bool silhouette = b == 0 || b + 1 == count || !hit(clean_[b - 1]) || !next ||
                            clean_[b - 1] >= r + jump || clean_[b + 1] >= r + jump;
    if (silhouette)  // geometry of this scan only: not remembered
      for (double t = 0.5 * res; t <= kShadowCells * res + 1e-9; t += 0.5 * res) add_box_point(point(b, r + t));
  }
}

void OccupancyMap::project_memory(double time) {
  // Remembered obstacles go where the scan says nothing (unknown cells): the scan's own evidence
  // wins, and a remembered obstacle the scan now sees through is forgotten (it has moved).
  const double res = params_.resolution, o = origin();
  const double cp = std::cos(pose_yaw_), sp = std::sin(pose_yaw_);
  for (std::size_t j = 0; j < memory_list_.size();) {
    const std::size_t slot = memory_list_[j];
    const MemorySlot& m = memory_[slot];
    bool keep = time - m.seen <= params_.memory_time;
    if (keep) {
      // The box's corners in the robot frame, and the box that bounds them there.
      Box box;
      for (int corner = 0; corner < 4; ++corner) {
        const double wx = ((corner & 1) ? m.hi.x : m.lo.x) - pose_x_;
        const double wy = ((corner & 2) ? m.hi.y : m.lo.y) - pose_y_;
        box.add(static_cast<float>(cp * wx + sp * wy), static_cast<float>(-sp * wx + cp * wy));
      }
      const double x = 0.5 * (box.x0 + box.x1), y = 0.5 * (box.y0 + box.y1);
      const int ix = static_cast<int>(std::floor((x - o) / res)), iy = static_cast<int>(std::floor((y - o) / res));
      if (ix >= 0 && iy >= 0 && ix < n_ && iy < n_) {
        const std::size_t k = index(ix, iy);
        CellState& cell = grid_[k];
        if (cell == CellState::kFree && time - m.seen <= params_.suspect_time && seen_by_no_return(k)) {
          ++stats_.contradicted;  // gone only if a return beyond it says so: kept
          cell = CellState::kOccupied;
        } else if (cell == CellState::kFree) {
          keep = false;
        } else {
          cell = CellState::kOccupied;
        }
        if (keep) {  // its geometry joins the cell's (this scan's returns in it, if any)
          if (!boxed_[k]) box_[k] = Box{};
          box_[k].add(box.x0, box.y0);
          box_[k].add(box.x1, box.y1);
          boxed_[k] = 1;
        }
      }
    }
    if (keep) {
      ++j;
    } else {
      memory_[slot].listed = 0;
      memory_[slot].seen = -std::numeric_limits<double>::infinity();
      memory_list_[j] = memory_list_.back();
      memory_list_.pop_back();
    }
  }
}

bool OccupancyMap::seen_by_no_return(std::size_t k) const {
  // A return flickers near the range limit (noise, grazing incidence) and an edge return's cell
  // may be classified by the neighbouring beam that passes it: only a cell well inside the
  // range, with no return of this scan next to it, contradicts what was seen there.
  const int beam = cell_beam_[k];
  if (beam < 0 || cell_range_[k] > params_.max_range - kRangeEdge ||
      !is_no_return(filtered_[static_cast<std::size_t>(beam)], params_.max_range))
    return false;
  const int ix = static_cast<int>(k % static_cast<std::size_t>(n_)), iy = static_cast<int>(k / static_cast<std::size_t>(n_));
  for (int y = std::max(0, iy - 1); y <= std::min(n_ - 1, iy + 1); ++y)
    for (int x = std::max(0, ix - 1); x <= std::min(n_ - 1, ix + 1); ++x)
      if (returned_[index(x, y)]) return false;
  return true;
}


// The odometry-frame cell of every grid cell, row by row (the grid is in the robot frame now):
// visit(k, cx, cy) for the cells where want(k) holds.

template <typename Want, typename Visit>
void for_cells_in_odometry(int n, double origin, double res, double pose_x, double pose_y, double yaw,
                           Want want, Visit visit) {
  // In cell units: the odometry-frame position of cell (ix, iy)'s centre is affine in ix.
  const double inv = 1.0 / res, cp = std::cos(yaw), sp = std::sin(yaw);
  const double x0 = origin * inv + 0.5;
  for (int iy = 0; iy < n; ++iy) {
    const double y = origin * inv + iy + 0.5;
    double wx = pose_x * inv + cp * x0 - sp * y, wy = pose_y * inv + sp * x0 + cp * y;
    const std::size_t row = static_cast<std::size_t>(iy) * static_cast<std::size_t>(n);
    for (int ix = 0; ix < n; ++ix, wx += cp, wy += sp) {
      const std::size_t k = row + static_cast<std::size_t>(ix);
      if (want(k)) visit(k, floor_to_int(wx), floor_to_int(wy));
    }
  }
}

void OccupancyMap::seen_free(std::int32_t cx, std::int32_t cy, double time) {
  const std::size_t slot = slot_of(cx, cy);
  free_memory_[slot] = {cx, cy, time};
}

void OccupancyMap::remember_free(double time) {
  // Before any memory is projected: what this scan itself saw free. On the way, the world cell
  // of every grid cell, for project_free(): the pose does not change in between.
  for_cells_in_odometry(
      n_, origin(), params_.resolution, pose_x_, pose_y_, pose_yaw_, [](std::size_t) { return true; },
      [this, time](std::size_t k, std::int32_t cx, std::int32_t cy) {
        const auto slot = static_cast<std::uint32_t>(slot_of(cx, cy));
        world_cx_[k] = cx;
        world_cy_[k] = cy;
        world_slot_[k] = slot;
        if (grid_[k] == CellState::kFree) free_memory_[slot] = {cx, cy, time};
      });
}

void OccupancyMap::project_free(double time) {
  // An unknown cell seen free recently is free (unless an obstacle was remembered there): out
  // of view for free_memory_time, in a shadow for shadow_memory_time.
  for (std::size_t k = 0; k < grid_.size(); ++k) {
    if (grid_[k] != CellState::kUnknown) continue;
    const double trusted = in_view_[k] ? params_.shadow_memory_time : params_.free_memory_time;
    const FreeSlot& f = free_memory_[world_slot_[k]];
    if (f.cx == world_cx_[k] && f.cy == world_cy_[k] && time - f.seen <= trusted) grid_[k] = CellState::kFree;
  }
}

void OccupancyMap::remember_disc_free(double radius, double time) {
  const double r2 = radius * radius;
  const double res = params_.resolution, o = origin();
  for_cells_in_odometry(
      n_, o, res, pose_x_, pose_y_, pose_yaw_,
      [&](std::size_t k) {
        const double x = o + (static_cast<double>(k % static_cast<std::size_t>(n_)) + 0.5) * res;
        const double y = o + (static_cast<double>(k / static_cast<std::size_t>(n_)) + 0.5) * res;
        return x * x + y * y <= r2;
      },
      [&](std::size_t, std::int32_t cx, std::int32_t cy) { seen_free(cx, cy, time); });
}

bool OccupancyMap::in_footprint(double x, double y, double margin) const {
  return std::abs(x) <= params_.footprint_half_x + margin && std::abs(y) <= params_.footprint_half_y + margin;
}

void OccupancyMap::mark_footprint_free() {
  for (std::size_t k : footprint_cells_) {
    grid_[k] = CellState::kFree;
    boxed_[k] = 0;
  }
}

void OccupancyMap::compute_distance_field() {
  // Distance in cells to the nearest blocking cell, exact up to the cap (a footprint check needs
  // no more). The squared distances are small integers, exact in bytes as in floats: bytes, 16
  // to a vector, when they fit (the default cap), floats otherwise; the square roots from a table.
  if (distances_fit_bytes_) {
    std::uint8_t* scratch = byte_scratch_.data();
    squared_distance_field(scratch, scratch + column_cells(), scratch + column_cells() + stride_);
  } else {
    float* scratch = float_scratch_.data();
    squared_distance_field(scratch, scratch + column_cells(), scratch + column_cells() + stride_);
  }
  compute_obstacle_distances();
}

template <typename T>
void OccupancyMap::squared_distance_field(T* __restrict column, T* __restrict gap, T* __restrict padded) {
  // Columns by two sweeps, then rows by the separable minimum over |dx| <= cap of dx^2 +
  // column^2. Outside the grid counts as blocking, by starting every sweep at 0 and by the cap
  // blocking cells each side of a row (`padded` around its copy, `best`). Each loop runs along a
  // row, in blocks of kLanes: a fixed trip count, which the compiler vectorises even at -O2. A
  // gap counts up to cap + 1 only (the original counted on, then capped: the same minimum).
  const auto n = static_cast<std::size_t>(n_), stride = stride_;
  const int cap = cap_cells_;
  const auto most = static_cast<T>(cap + 1);
  const std::size_t beyond = static_cast<std::size_t>((cap + 1) * (cap + 1));
  const CellState* __restrict grid = grid_.data();
  const std::uint8_t* __restrict shadowed = shadowed_.data();
  T* __restrict best = padded + stride + 2 * static_cast<std::size_t>(cap);
  std::fill(gap, gap + stride, T{0});
  for (std::size_t iy = 0; iy < n; ++iy) {
    const CellState* __restrict cells = grid + iy * n;
    const std::uint8_t* __restrict shadow = shadowed + iy * n;
    T* __restrict down = column + iy * stride;
    auto sweep = [&](std::size_t ix) {  // obstacles are their boxes; so is the shadow just behind a return
      const bool blocking = (cells[ix] == CellState::kUnknown) & (shadow[ix] == 0);
      const auto on = static_cast<T>(gap[ix] + 1);
      gap[ix] = blocking ? T{0} : (on < most ? on : most);
      down[ix] = gap[ix];
    };
    std::size_t ix = 0;
    for (; ix + kLanes <= n; ix += kLanes)
      for (std::size_t l = 0; l < kLanes; ++l) sweep(ix + l);
    for (; ix < n; ++ix) sweep(ix);
  }
  std::fill(gap, gap + stride, T{0});
  for (std::size_t iy = n; iy-- > 0;) {
    T* __restrict up = column + iy * stride;
    for (std::size_t ix = 0; ix < stride; ix += kLanes)
      for (std::size_t l = 0; l < kLanes; ++l) {
        const std::size_t i = ix + l;
        const auto on = static_cast<T>(gap[i] + 1);
        gap[i] = up[i] == T{0} ? T{0} : (on < most ? on : most);
        const T d = up[i] < gap[i] ? up[i] : gap[i];
        up[i] = static_cast<T>(d * d);
      }
  }
  const auto pad = static_cast<std::size_t>(cap);
  for (std::size_t iy = 0; iy < n; ++iy) {
    const T* __restrict row = column + iy * stride;
    std::copy(row, row + n, padded + pad);  // the pads stay 0: blocking
    std::copy(row, row + stride, best);
    for (int dx = 1; dx <= cap; ++dx)
      lower_by_neighbours(best, padded + pad - static_cast<std::size_t>(dx), padded + pad + static_cast<std::size_t>(dx),
                          static_cast<T>(dx * dx), stride);
    float* __restrict out = distance_.data() + iy * n;
    for (std::size_t ix = 0; ix < n; ++ix)
      out[ix] = sqrt_of_[std::min(static_cast<std::size_t>(best[ix]), beyond)];
  }
}

void OccupancyMap::list_boxed_cells() {
  // In the order of the cells (the first of equally near boxes wins), eight flags at a time:
  // boxes are few.
  boxed_list_.clear();
  const std::size_t cells = boxed_.size();
  std::size_t k = 0;
  for (; k + 8 <= cells; k += 8) {
    std::uint64_t eight = 0;
    std::memcpy(&eight, boxed_.data() + k, sizeof eight);
    if (eight == 0) continue;
    for (std::size_t i = k; i < k + 8; ++i)
      if (boxed_[i]) boxed_list_.push_back(static_cast<std::int32_t>(i));
  }
  for (; k < cells; ++k)
    if (boxed_[k]) boxed_list_.push_back(static_cast<std::int32_t>(k));
}

void OccupancyMap::compute_obstacle_distances() {
  // Each box stamps the cell centres within the cap (and a cell) with its distance: a few
  // hundred boxes, a disc of ~110 cells each at the defaults -- exact, and cheaper than a
  // transform of the whole grid, as boxes are few and sparse. Squared until the end, in a
  // scratch grid padded by the cap (and a block) each side of a row, so that every row of a disc
  // is whole blocks of kBoxLanes (vectorised): lanes outside the grid have an infinite dx^2,
  // lanes beyond the disc an infinite mask (x + 0 is x, x + inf is inf). The boxes go in order
  // of their cells and a nearer one wins (strictly): the nearest box, the first of equals.
  const int reach = cap_cells_;
  const auto pad = static_cast<std::size_t>(reach);
  const auto n = static_cast<std::size_t>(n_);
  const std::size_t stride = box_stride_;
  float* __restrict d2 = box_d2_.data();
  std::int32_t* __restrict owner = box_owner_.data();
  list_boxed_cells();
  const float* __restrict centre = centre_buffer_.data();  // cell centres along an axis [m]
  float* __restrict ex2 = span_buffer_.data();             // per column of a box's disc: dx^2
  for (const std::int32_t b : boxed_list_) {
    const Box box = box_[static_cast<std::size_t>(b)];
    const int bx = b % n_, by = b / n_;
    box_dx2(padded_centres_.data() + bx, box.x0, box.x1, ex2, span_buffer_.size());  // the box's distance is separable: dx^2 + dy^2
    for (int dy = std::max(-reach, -by); dy <= std::min(reach, n_ - 1 - by); ++dy) {  // the rows within the grid
      const int iy = by + dy;
      const int half = disc_half_[static_cast<std::size_t>(dy + reach)];
      const float ey = distance_outside(centre[iy], box.y0, box.y1);
      const float ey2 = ey * ey;
      const std::size_t first = static_cast<std::size_t>(iy) * stride + pad + static_cast<std::size_t>(bx - half);
      stamp_box_row(d2 + first, owner + first, ex2 + (reach - half), disc_mask_.data() + 2 * (reach - half), ey2, b,
                    static_cast<std::size_t>(2 * half + 1));
    }
  }
  // Out: distances and owners; the scratch back to "no box within the cap" for the next scan.
  const float far = box_far_;
  for (std::size_t iy = 0; iy < n; ++iy) {
    float* __restrict row = d2 + iy * stride + pad;
    std::int32_t* __restrict row_owner = owner + iy * stride + pad;
    square_roots(row, obstacle_distance_.data() + iy * n, n);
    std::int32_t* __restrict out_owner = nearest_box_.data() + iy * n;
    std::copy(row_owner, row_owner + n, out_owner);
    std::fill(row, row + n, far);
    std::fill(row_owner, row_owner + n, -1);
  }
}

double OccupancyMap::clearance(double x_now, double y_now) const {
  const double inv = 1.0 / params_.resolution, o = origin();
  const double x = to_scan_c_ * x_now - to_scan_s_ * y_now + to_scan_x_;
  const double y = to_scan_s_ * x_now + to_scan_c_ * y_now + to_scan_y_;
  // Bilinear between the four nearest cell centres: continuous, so that speeds derived from it
  // are smooth. Less half a cell's diagonal, the blocking cell's own extent; what interpolation
  // may add (at most about resolution/sqrt(2)) is for the planner's safety margin to cover.
  const double gx = (x - o) * inv - 0.5, gy = (y - o) * inv - 0.5;
  // Outside the grid (and NaN) is blocking; checked on the doubles, before any conversion to
  // int, which would be undefined behaviour for a value out of int's range.
  if (!(gx >= 0.0 && gy >= 0.0 && gx < n_ - 1.0 && gy < n_ - 1.0)) return 0.0;
  const double fx = std::floor(gx), fy = std::floor(gy);
  const int ix = static_cast<int>(fx), iy = static_cast<int>(fy);
  const double ux = gx - fx, uy = gy - fy;
  const std::size_t k = index(ix, iy), up = static_cast<std::size_t>(n_);
  const double d = (1.0 - uy) * ((1.0 - ux) * distance_[k] + ux * distance_[k + 1]) +
                   uy * ((1.0 - ux) * distance_[k + up] + ux * distance_[k + up + 1]);
  double best = (d - 0.7071067811865476) * params_.resolution;
  const std::size_t around[4] = {k, k + 1, k + up, k + up + 1};
  const float px = static_cast<float>(x), py = static_cast<float>(y);
  float nearest_sq = std::numeric_limits<float>::infinity();
  for (const std::size_t c : around) {  // the boxes nearest to the four centres, from the point
    const std::int32_t b = nearest_box_[c];
    if (b >= 0) nearest_sq = std::min(nearest_sq, box_[static_cast<std::size_t>(b)].squared_distance(px, py));
  }
  if (nearest_sq < std::numeric_limits<float>::infinity()) best = std::min(best, static_cast<double>(std::sqrt(nearest_sq)));
  return std::max(0.0, best);
}

void OccupancyMap::restore(const OccupancyMap& snapshot) {
  const OccupancyMapParams params = params_;
  *this = snapshot;  // the buffers keep their capacity: the next scan allocates nothing
  params_ = params;
}

}  // namespace forceguide
