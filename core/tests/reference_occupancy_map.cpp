// The reference OccupancyMap (see reference_occupancy_map.hpp): the library's occupancy_map.cpp
// before the speed-up of issue 14, verbatim but for its namespace and OccupancyMapParams::validate().
#include "reference_occupancy_map.hpp"

#include <algorithm>
#include <cmath>
#include <limits>


namespace forceguide::reference {

namespace {
constexpr double kPi = 3.14159265358979323846;


// Median of m values (m <= 31): a sorting network for the usual 5, nth_element otherwise.
double median(double* w, int m) {
  if (m == 5) {
    auto order = [w](int a, int b) {
      if (w[b] < w[a]) std::swap(w[a], w[b]);
    };
    order(0, 1); order(3, 4); order(0, 3); order(1, 4); order(1, 2); order(2, 3); order(1, 2);
    return w[2];
  }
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
}  // namespace

OccupancyMap::OccupancyMap(const OccupancyMapParams& params) : params_(params) {
  params_.validate();
  n_ = static_cast<int>(std::ceil(params_.size / params_.resolution - 1e-9));
  cap_cells_ = static_cast<int>(std::ceil(params_.clearance_cap / params_.resolution));
  row_buffer_.assign(static_cast<std::size_t>(n_ + 2 * cap_cells_), 0.0f);  // the pads stay 0: blocking
  best_buffer_.assign(static_cast<std::size_t>(n_), 0.0f);
  const auto cells = static_cast<std::size_t>(n_) * static_cast<std::size_t>(n_);
  in_view_.assign(cells, 0);
  cell_beam_.assign(cells, -1);
  cell_range_.assign(cells, 0.0f);
  filtered_.assign(params_.max_beams, 0.0);
  clean_.assign(params_.max_beams, 0.0);
  valid_run_.assign(params_.max_beams, 0);
  free_below_.assign(params_.max_beams, -1.0f);
  occupied_below_.assign(params_.max_beams, -1.0f);
  shadow_below_.assign(params_.max_beams, -1.0f);
  shadowed_.assign(cells, 0);
  grid_.assign(cells, CellState::kUnknown);
  returned_.assign(cells, 0);
  distance_.assign(cells, 0.0f);
  box_.assign(cells, Box{});
  centre_buffer_.resize(static_cast<std::size_t>(n_));
  for (int i = 0; i < n_; ++i) centre_buffer_[static_cast<std::size_t>(i)] = static_cast<float>(origin() + (i + 0.5) * params_.resolution);
  for (int dy = -cap_cells_; dy <= cap_cells_; ++dy)
    disc_half_.push_back(static_cast<int>(std::sqrt(static_cast<double>(cap_cells_ * cap_cells_ - dy * dy))));
  span_buffer_.resize(static_cast<std::size_t>(2 * cap_cells_ + 1));
  boxed_.assign(cells, 0);
  boxed_list_.reserve(cells);
  obstacle_distance_.assign(cells, 0.0f);
  nearest_box_.assign(cells, -1);
  // The memories are rolling windows over world cells: a power of two per side (a mask, not a
  // modulo) wider than the grid's diagonal, so that the cells of one grid never share a slot.
  memory_n_ = 1;
  while (memory_n_ < static_cast<int>(std::ceil(1.5 * n_))) memory_n_ *= 2;
  const auto slots = static_cast<std::size_t>(memory_n_) * static_cast<std::size_t>(memory_n_);
  memory_seen_.assign(slots, -std::numeric_limits<double>::infinity());
  memory_cx_.assign(slots, 0);
  memory_cy_.assign(slots, 0);
  memory_lo_.assign(slots, Vec2{});
  memory_hi_.assign(slots, Vec2{});
  memory_list_.reserve(slots);
  memory_listed_.assign(slots, 0);
  free_seen_.assign(slots, -std::numeric_limits<double>::infinity());
  free_cx_.assign(slots, 0);
  free_cy_.assign(slots, 0);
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
  std::fill(memory_seen_.begin(), memory_seen_.end(), -std::numeric_limits<double>::infinity());
  std::fill(memory_listed_.begin(), memory_listed_.end(), 0);
  memory_list_.clear();
  std::fill(free_seen_.begin(), free_seen_.end(), -std::numeric_limits<double>::infinity());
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
  for (std::size_t b = 0; b < scan.count; ++b) {  // beam directions in the robot frame
    const double bearing = params_.laser_yaw + scan.angle_min + static_cast<double>(b) * scan.angle_increment;
    beam_cos_[b] = std::cos(bearing);
    beam_sin_[b] = std::sin(bearing);
  }
  table_geometry_ = scan;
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

  // Per beam, the ranges that bound its free and occupied cells (NaN: nothing known).
  const float half_cell = static_cast<float>(0.5 * params_.resolution);
  for (std::size_t b = 0; b < scan.count; ++b) {
    const double r = filtered_[b];
    free_below_[b] = std::isnan(r) ? -1.0f : static_cast<float>(r) - half_cell;
    occupied_below_[b] = (std::isnan(r) || is_no_return(r, params_.max_range)) ? -1.0f : static_cast<float>(r) + half_cell;
    shadow_below_[b] = occupied_below_[b] < 0.0f ? -1.0f : static_cast<float>(r + kShadowCells * params_.resolution);
  }
  for (std::size_t k = 0; k < grid_.size(); ++k) {
    const int beam = cell_beam_[k];
    CellState state = CellState::kUnknown;
    if (beam >= 0) {
      const float range = cell_range_[k];
      const auto b = static_cast<std::size_t>(beam);
      state = range < free_below_[b] ? CellState::kFree
              : range <= occupied_below_[b] ? CellState::kOccupied : CellState::kUnknown;
      shadowed_[k] = state == CellState::kUnknown && range <= shadow_below_[b] ? 1 : 0;
    } else {
      shadowed_[k] = 0;
    }
    grid_[k] = state;
  }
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
  for (std::size_t b = 0; b < count; ++b)
    if (hit(filtered_[b])) mark_return(point(b, filtered_[b]));
  for (std::size_t b = 0; b < count; ++b) {
    const double r = clean_[b];
    if (!hit(r)) continue;
    const Vec2 p = point(b, r);
    surface(p);
    const bool next = b + 1 < count && hit(clean_[b + 1]);
    if (next && std::abs(clean_[b + 1] - r) < jump) {  // the surface between the two returns
      const Vec2 q = point(b + 1, clean_[b + 1]);
      const int pieces = static_cast<int>(std::ceil(std::hypot(q.x - p.x, q.y - p.y) / (0.5 * res)));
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

int OccupancyMap::cell_at(Vec2 q) const {
  const double inv = 1.0 / params_.resolution, o = origin();
  const double gx = std::floor((q.x - o) * inv), gy = std::floor((q.y - o) * inv);
  if (!(gx >= 0.0 && gy >= 0.0 && gx < n_ && gy < n_)) return -1;  // also NaN
  return static_cast<int>(index(static_cast<int>(gx), static_cast<int>(gy)));
}

void OccupancyMap::mark_return(Vec2 q) {
  const int k = cell_at(q);
  if (k < 0) return;
  grid_[static_cast<std::size_t>(k)] = CellState::kOccupied;
  returned_[static_cast<std::size_t>(k)] = 1;
}

void OccupancyMap::add_box_point(Vec2 q) {
  const int cell = cell_at(q);
  if (cell < 0) return;
  const auto k = static_cast<std::size_t>(cell);
  if (!boxed_[k]) box_[k] = Box{};
  box_[k].add(static_cast<float>(q.x), static_cast<float>(q.y));
  boxed_[k] = 1;
}

void OccupancyMap::add_surface_point(double x, double y, double wx, double wy, double time) {
  const double inv = 1.0 / params_.resolution;
  add_box_point({x, y});  // geometry only: the cell's state is the filtered scan's
  const auto cx = static_cast<std::int32_t>(std::floor(wx * inv));
  const auto cy = static_cast<std::int32_t>(std::floor(wy * inv));
  const std::size_t slot = slot_of(cx, cy);
  const bool same_scan = memory_listed_[slot] && memory_cx_[slot] == cx && memory_cy_[slot] == cy &&
                         memory_seen_[slot] == time;
  if (same_scan) {  // the box of this scan's returns in the world cell
    memory_lo_[slot] = {std::min(memory_lo_[slot].x, wx), std::min(memory_lo_[slot].y, wy)};
    memory_hi_[slot] = {std::max(memory_hi_[slot].x, wx), std::max(memory_hi_[slot].y, wy)};
    return;
  }
  memory_cx_[slot] = cx;
  memory_cy_[slot] = cy;
  memory_lo_[slot] = memory_hi_[slot] = {wx, wy};  // the returns themselves: quantised once, not twice
  memory_seen_[slot] = time;
  if (!memory_listed_[slot]) {
    memory_listed_[slot] = 1;
    memory_list_.push_back(slot);  // capacity reserved: the list never exceeds the slots
  }
}

void OccupancyMap::project_memory(double time) {
  // Remembered obstacles go where the scan says nothing (unknown cells): the scan's own evidence
  // wins, and a remembered obstacle the scan now sees through is forgotten (it has moved).
  const double res = params_.resolution, o = origin();
  const double cp = std::cos(pose_yaw_), sp = std::sin(pose_yaw_);
  for (std::size_t j = 0; j < memory_list_.size();) {
    const std::size_t slot = memory_list_[j];
    bool keep = time - memory_seen_[slot] <= params_.memory_time;
    if (keep) {
      // The box's corners in the robot frame, and the box that bounds them there.
      Box box;
      for (int corner = 0; corner < 4; ++corner) {
        const double wx = ((corner & 1) ? memory_hi_[slot].x : memory_lo_[slot].x) - pose_x_;
        const double wy = ((corner & 2) ? memory_hi_[slot].y : memory_lo_[slot].y) - pose_y_;
        box.add(static_cast<float>(cp * wx + sp * wy), static_cast<float>(-sp * wx + cp * wy));
      }
      const double x = 0.5 * (box.x0 + box.x1), y = 0.5 * (box.y0 + box.y1);
      const int ix = static_cast<int>(std::floor((x - o) / res)), iy = static_cast<int>(std::floor((y - o) / res));
      if (ix >= 0 && iy >= 0 && ix < n_ && iy < n_) {
        const std::size_t k = index(ix, iy);
        CellState& cell = grid_[k];
        if (cell == CellState::kFree && time - memory_seen_[slot] <= params_.suspect_time && seen_by_no_return(k)) {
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
      memory_listed_[slot] = 0;
      memory_seen_[slot] = -std::numeric_limits<double>::infinity();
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

std::size_t OccupancyMap::slot_of(std::int32_t cx, std::int32_t cy) const {
  const auto mask = static_cast<std::uint32_t>(memory_n_ - 1);  // two's complement: a floor modulo
  return static_cast<std::size_t>(static_cast<std::uint32_t>(cy) & mask) * static_cast<std::size_t>(memory_n_) +
         static_cast<std::size_t>(static_cast<std::uint32_t>(cx) & mask);
}

// The odometry-frame cell of every grid cell, row by row (the grid is in the robot frame now):
// visit(k, cx, cy) for the cells where want(k) holds.
inline std::int32_t floor_to_int(double v) {  // |v| well inside int32 (odometry in cells)
  const auto i = static_cast<std::int32_t>(v);
  return i - (v < static_cast<double>(i) ? 1 : 0);
}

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
  free_cx_[slot] = cx;
  free_cy_[slot] = cy;
  free_seen_[slot] = time;
}

void OccupancyMap::remember_free(double time) {
  // Before any memory is projected: what this scan itself saw free.
  for_cells_in_odometry(
      n_, origin(), params_.resolution, pose_x_, pose_y_, pose_yaw_,
      [this](std::size_t k) { return grid_[k] == CellState::kFree; },
      [&](std::size_t, std::int32_t cx, std::int32_t cy) { seen_free(cx, cy, time); });
}

void OccupancyMap::project_free(double time) {
  // An unknown cell seen free recently is free (unless an obstacle was remembered there): out
  // of view for free_memory_time, in a shadow for shadow_memory_time.
  for_cells_in_odometry(
      n_, origin(), params_.resolution, pose_x_, pose_y_, pose_yaw_,
      [this](std::size_t k) { return grid_[k] == CellState::kUnknown; },
      [&](std::size_t k, std::int32_t cx, std::int32_t cy) {
        const std::size_t slot = slot_of(cx, cy);
        const double trusted = in_view_[k] ? params_.shadow_memory_time : params_.free_memory_time;
        if (free_cx_[slot] == cx && free_cy_[slot] == cy && time - free_seen_[slot] <= trusted)
          grid_[k] = CellState::kFree;
      });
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
  // no more): columns by two sweeps, then rows by the separable minimum over |dx| <= cap of
  // dx^2 + column^2. Outside the grid counts as blocking, by starting every sweep at 0. Each
  // loop runs along a row so that the compiler vectorises it.
  const auto n = static_cast<std::size_t>(n_);
  const int cap = cap_cells_;
  const float beyond = static_cast<float>((cap + 1) * (cap + 1));
  float* __restrict gap = best_buffer_.data();
  float* __restrict dist = distance_.data();
  const CellState* __restrict grid = grid_.data();
  std::fill(gap, gap + n, 0.0f);
  for (std::size_t iy = 0; iy < n; ++iy) {
    for (std::size_t ix = 0; ix < n; ++ix) {
      const std::size_t k = iy * n + ix;
      // obstacles are their boxes; so is the shadow just behind a return, with its edge rays
      const bool blocking = grid[k] == CellState::kUnknown && !shadowed_[k];
      gap[ix] = blocking ? 0.0f : gap[ix] + 1.0f;
      dist[k] = gap[ix];
    }
  }
  std::fill(gap, gap + n, 0.0f);
  for (std::size_t iy = n; iy-- > 0;) {
    for (std::size_t ix = 0; ix < n; ++ix) {
      const std::size_t k = iy * n + ix;
      gap[ix] = dist[k] == 0.0f ? 0.0f : gap[ix] + 1.0f;
      const float d = std::min(std::min(dist[k], gap[ix]), static_cast<float>(cap + 1));
      dist[k] = d * d;
    }
  }
  float* __restrict padded = row_buffer_.data();  // cap blocking cells on each side of the row
  float* __restrict best = best_buffer_.data();
  for (std::size_t iy = 0; iy < n; ++iy) {
    float* __restrict row = dist + iy * n;
    for (std::size_t ix = 0; ix < n; ++ix) best[ix] = padded[cap + ix] = row[ix];
    for (int dx = 1; dx <= cap; ++dx) {
      const auto dx2 = static_cast<float>(dx * dx);
      const float* __restrict left = padded + cap - dx;
      const float* __restrict right = padded + cap + dx;
      for (std::size_t ix = 0; ix < n; ++ix) best[ix] = std::min(best[ix], dx2 + std::min(left[ix], right[ix]));
    }
    for (std::size_t ix = 0; ix < n; ++ix) row[ix] = std::sqrt(std::min(best[ix], beyond));
  }
  compute_obstacle_distances();
}

void OccupancyMap::compute_obstacle_distances() {
  // Each box stamps the cell centres within the cap (and a cell) with its distance: a few
  // hundred boxes, a disc of ~150 cells each at the defaults -- exact, and cheaper than a
  // transform of the whole grid, as boxes are few and sparse. Squared until the end.
  const double res = params_.resolution;
  const int reach = cap_cells_;
  const auto far = static_cast<float>((reach * res) * (reach * res));
  float* __restrict d2 = obstacle_distance_.data();
  std::int32_t* __restrict owner = nearest_box_.data();
  const std::size_t cells = obstacle_distance_.size();
  std::fill(d2, d2 + cells, far);
  std::fill(owner, owner + cells, -1);
  boxed_list_.clear();
  for (std::size_t k = 0; k < cells; ++k)
    if (boxed_[k]) boxed_list_.push_back(static_cast<std::int32_t>(k));
  const float* __restrict centre = centre_buffer_.data();  // cell centres along an axis [m]
  float* __restrict ex2 = span_buffer_.data();             // per column of a box's disc: dx^2
  auto outside = [](float v, float lo, float hi) {  // how far v lies outside [lo, hi]
    const float below = lo - v, above = v - hi;
    const float out = below > above ? below : above;
    return out > 0.0f ? out : 0.0f;
  };
  for (const std::int32_t b : boxed_list_) {
    const Box box = box_[static_cast<std::size_t>(b)];
    const int bx = b % n_, by = b / n_;
    const int c0 = std::max(0, bx - reach), c1 = std::min(n_ - 1, bx + reach);
    for (int ix = c0; ix <= c1; ++ix) {  // the box's distance is separable: dx^2 + dy^2
      const float ex = outside(centre[ix], box.x0, box.x1);
      ex2[ix - c0] = ex * ex;
    }
    for (int dy = -reach; dy <= reach; ++dy) {
      const int iy = by + dy;
      if (iy < 0 || iy >= n_) continue;
      const int half = disc_half_[static_cast<std::size_t>(dy + reach)];
      const int x0 = std::max(0, bx - half), x1 = std::min(n_ - 1, bx + half);
      const float ey = outside(centre[iy], box.y0, box.y1);
      const float ey2 = ey * ey;
      float* __restrict row = d2 + static_cast<std::size_t>(iy) * static_cast<std::size_t>(n_);
      std::int32_t* __restrict row_owner = owner + static_cast<std::size_t>(iy) * static_cast<std::size_t>(n_);
      for (int ix = x0; ix <= x1; ++ix) {
        const float e2 = ex2[ix - c0] + ey2;
        if (e2 < row[ix]) {
          row[ix] = e2;
          row_owner[ix] = b;
        }
      }
    }
  }
  for (std::size_t k = 0; k < cells; ++k) d2[k] = std::sqrt(d2[k]);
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
  for (const std::size_t c : around) {  // the boxes nearest to the four centres, from the point
    const std::int32_t b = nearest_box_[c];
    if (b >= 0) best = std::min(best, static_cast<double>(box_[static_cast<std::size_t>(b)].distance(static_cast<float>(x), static_cast<float>(y))));
  }
  return std::max(0.0, best);
}

}  // namespace forceguide::reference
