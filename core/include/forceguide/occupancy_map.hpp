// OccupancyMap (thesis section 4.5.5, fig. 4.10): a robot-centred local grid built from the
// laser scan, with a memory of obstacles that have left the field of view.
//
// Each scan: a median filter over neighbouring beams, then every cell of the robot-frame grid
// is classified against the beam that covers its bearing (a precomputed polar table, so there
// is no ray casting): nearer than the beam's return -> free, at the return -> occupied, beyond it
// or outside the field of view -> unknown. Obstacles are also written into a world-fixed memory
// (odometry frame) and re-projected into the grid while they are younger than memory_time, so an
// obstacle beside or behind the robot is not forgotten; so are the cells a scan saw free, for
// free_memory_time. Cells under the robot's own footprint are free (it stands there).
//
// The planner's collision check is the clearance: the distance to the nearest obstacle or
// unknown cell. Unknown -- a shadow behind an obstacle, beyond the range, an invalid beam, or
// outside the field of view and not seen free recently (a shadow: for shadow_memory_time) --
// blocks as a whole cell: space is never assumed free (the disc the robot sweeps turning in
// place is taken as seen free at the first scan, see initial_free_radius). After a rejected
// scan every cell but the footprint's blocks.
//
// An obstacle is not its cells but its returns (departure from the thesis's 10 cm cells as
// obstacles: a cell-sized obstacle is up to 12 cm nearer than the surface the laser saw, half
// a cell of range band and half a diagonal, which closes every gap with less than ~15 cm to
// spare per side -- a doorway). Each cell keeps the box that bounds the raw returns in it, and
// each remembered world cell its own, in the odometry frame; consecutive returns are joined
// unless the range jumps (a silhouette), and the shadow just behind them (kShadowCells) is
// bounded by them and by a ray beyond each silhouette, so it carries no cell geometry. The
// cells' states stay the filtered scan's; occupied cells of the range band carry no geometry
// of their own (the returns beside them do). docs/physics.md, "The local map".
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "forceguide/types.hpp"

namespace forceguide {

enum class CellState : std::uint8_t { kUnknown = 0, kFree = 1, kOccupied = 2 };

/// An axis-aligned box [x0, x1] x [y0, y1] (an empty one has x0 > x1).
struct Box {
  float x0 = 1.0f, y0 = 1.0f, x1 = 0.0f, y1 = 0.0f;
  void add(float x, float y) {
    if (x0 > x1) {
      x0 = x1 = x;
      y0 = y1 = y;
      return;
    }
    x0 = x < x0 ? x : x0;
    x1 = x > x1 ? x : x1;
    y0 = y < y0 ? y : y0;
    y1 = y > y1 ? y : y1;
  }
  /// Distance from (x, y) to the box, 0 inside.
  float distance(float x, float y) const { return std::sqrt(squared_distance(x, y)); }
  /// Its square: the least of several distances takes one root (sqrt is correctly rounded and
  /// monotonic, so the root of the least square is the least root, to the bit).
  float squared_distance(float x, float y) const {
    const float dx = x < x0 ? x0 - x : (x > x1 ? x - x1 : 0.0f);
    const float dy = y < y0 ? y0 - y : (y > y1 ? y - y1 : 0.0f);
    return dx * dx + dy * dy;
  }
};

struct OccupancyMapParams {
  double resolution = 0.1;      ///< cell size [m] (thesis: 10 cm).
  double size = 7.0;            ///< side of the square grid centred on P [m] (not given): 3.5 m
                                ///< ahead, so that the lane around the first obstacle is chosen
                                ///< seeing the second (5 m stopped 7 of 90 corridor runs).
  int median_window = 5;        ///< beams in the median filter, odd (not given).
  double max_range = 5.6;       ///< laser range: a reading at or beyond it is "no obstacle" there [m].
  /// +inf means "no return within range" (REP-117) only if the laser's driver says so: off, a
  /// +inf beam is invalid and clears nothing, as Nav2's obstacle layer does without
  /// inf_is_valid -- a covered or failed laser that reports +inf must not read as open space.
  bool inf_is_no_return = false;
  /// A scan whose no-return beams would erase an obstacle seen less than this long ago, with no
  /// finite return beyond it, is suspect [s] (not given): the obstacle is kept, and the scan
  /// does not count as fresh (the platform stops when the last trusted scan is stale). An
  /// obstacle does not vanish in front of a laser within a second; a blinded laser does.
  double suspect_time = 1.0;
  /// ... and that many cells at least (not given): a median filter at an obstacle's edge may
  /// see past one or two of its cells; a blinded laser erases all of them.
  int suspect_cells = 3;
  double min_range = 0.02;      ///< returns below this are invalid [m].
  double memory_time = 30.0;    ///< obstacles are remembered this long after last seen [s] (not given):
                                ///< long, since forgetting a wall beside the robot is what hurts.
  /// Cells seen free are trusted this long once out of view [s] (not given): the space the
  /// robot backs or swings into must have been seen, and recently (a person may step there).
  double free_memory_time = 10.0;
  /// ... and this long in a shadow the laser now has in view but cannot see into [s] (not
  /// given): behind the obstacle the robot is passing, where it looked a moment ago, but where
  /// someone may step sooner than out of view.
  double shadow_memory_time = 3.0;
  /// At the first scan the disc of this radius about P counts as seen free [m] (not given): the
  /// robot was placed there and turns in place within it (chassis and wheels reach 0.39 m; plus
  /// the planner's 5 cm margin and the map's cell: 0.6 m).
  double initial_free_radius = 0.6;
  Vec2 laser_position{0.27, 0.0};  ///< laser origin in the robot frame [m] (2 cm ahead of the chassis).
  double laser_yaw = 0.0;          ///< laser heading in the robot frame [rad].
  double footprint_half_x = 0.32;  ///< robot footprint, chassis plus wheels at any steering angle [m].
  double footprint_half_y = 0.32;
  std::size_t max_beams = 2048;    ///< capacity of a scan (buffers allocated once).
  double clearance_cap = 0.6;      ///< clearance() is exact up to this [m] (the footprint check needs ~0.4).

  void validate() const;
};

/// One laser scan, as sensor_msgs/LaserScan has it. `ranges` is borrowed for the call.
struct ScanView {
  const double* ranges = nullptr;
  std::size_t count = 0;
  double angle_min = 0.0;        ///< bearing of beam 0 in the laser frame [rad]
  double angle_max = 0.0;        ///< bearing of the last beam [rad]
  double angle_increment = 0.0;  ///< [rad]
};

struct ScanStats {
  std::size_t beams = 0;
  std::size_t valid = 0;      ///< returns within [min_range, max_range), readings beyond it, +inf if
                              ///< OccupancyMapParams::inf_is_no_return
  std::size_t invalid = 0;    ///< NaN, -inf, negative, zero, below min_range, +inf unless a no-return
  std::size_t returns = 0;    ///< valid beams that hit an obstacle
  /// Remembered obstacles, seen within suspect_time, that this scan's no-return beams would
  /// have erased: kept (an obstacle stays until a finite return beyond it proves it gone).
  std::size_t contradicted = 0;
  bool contradicts_memory = false;  ///< contradicted >= suspect_cells
  bool accepted = false;      ///< false: the scan was rejected as a whole (empty, geometry)
  const char* rejected_because = "";  ///< why, when not accepted
  /// The scan is not trusted as fresh evidence: rejected, or contradicting recent obstacles.
  bool suspect() const { return !accepted || contradicts_memory; }
};

class OccupancyMap {
 public:
  explicit OccupancyMap(const OccupancyMapParams& params);

  /// Moves the robot in the odometry frame by a twist over dt (integrated exactly for constant
  /// twist). The grid is rebuilt only by update(); the memory follows the pose.
  void move(const Twist& twist, double dt);
  /// Classifies the grid from a scan taken at the current pose; `time` is the controller's clock
  /// [s]. Invalid beams are ignored and counted; a scan with no valid beam leaves every cell
  /// outside the footprint unknown.
  const ScanStats& update(const ScanView& scan, double time);
  /// Forgets everything (pose, memory, grid).
  void reset();

  /// The grid is in the robot frame at the last scan (cells() and cell() too).
  CellState cell(int ix, int iy) const { return grid_[index(ix, iy)]; }
  /// Distance from a point of the robot frame *now* to the nearest obstacle box or unknown
  /// cell [m] (0 inside one, and 0 outside the grid); the motion since the scan (from move())
  /// is accounted for. To the boxes: exact, to the nearest of those nearest to the four
  /// surrounding cell centres. To unknown cells: between cell centres, bilinear, less half a
  /// cell's diagonal (conservative but for the interpolation, at most resolution/sqrt(2),
  /// which the planner's margin covers). Exact up to clearance_cap; beyond, about the cap.
  double clearance(double x, double y) const;
  bool in_footprint(double x, double y, double margin) const;

  int cells_per_side() const { return n_; }
  /// Robot-frame coordinates of cell (0, 0)'s corner [m].
  double origin() const { return -0.5 * n_ * params_.resolution; }
  const std::vector<CellState>& cells() const { return grid_; }
  const ScanStats& last_stats() const { return stats_; }
  /// How many scans update() has taken (accepted or not): a new grid when it changes.
  std::uint64_t scan_count() const { return scan_count_; }
  /// Distance in cells from each cell centre to the nearest unknown cell's centre (up to the cap).
  const std::vector<float>& distance_cells() const { return distance_; }
  /// Distance [m] from each cell centre to the nearest obstacle box (up to about the cap).
  const std::vector<float>& obstacle_distances() const { return obstacle_distance_; }
  /// The box of the returns in cell k (scan frame), if it has one: the obstacle's geometry.
  bool obstacle_box(std::size_t k, Box& box) const {
    if (!boxed_[k]) return false;
    box = box_[k];
    return true;
  }
  std::array<double, 4> to_scan() const { return {to_scan_c_, to_scan_s_, to_scan_x_, to_scan_y_}; }
  const OccupancyMapParams& params() const { return params_; }
  /// Pose of the robot in the map's odometry frame (x, y, yaw).
  Vec2 odom_position() const { return {pose_x_, pose_y_}; }
  double odom_yaw() const { return pose_yaw_; }

 private:
  std::size_t index(int ix, int iy) const { return static_cast<std::size_t>(iy) * static_cast<std::size_t>(n_) + static_cast<std::size_t>(ix); }
  void median_filter(const ScanView& scan);
  /// Cell k (of the grid) lies on a beam of this scan that found no return.
  bool seen_by_no_return(std::size_t k) const;
  void rebuild_polar_table(const ScanView& scan);
  void sort_cells_by_beam(std::size_t beams);
  void classify_cells(std::size_t beams);  ///< from filtered_: free, occupied, unknown, shadowed
  void remember(const ScanView& scan, double time);
  void project_memory(double time);
  void remember_free(double time);
  void project_free(double time);
  void remember_disc_free(double radius, double time);
  std::size_t slot_of(std::int32_t cx, std::int32_t cy) const;
  void seen_free(std::int32_t cx, std::int32_t cy, double time);  ///< world cell (cx, cy) seen free at time
  void mark_footprint_free();
  void add_surface_point(double x, double y, double wx, double wy, double time);
  void add_surface_point_in(int cell, Vec2 q, double wx, double wy, double time);  ///< q's cell known (cell_at)
  int cell_at(Vec2 q) const;  ///< the grid cell of a robot-frame point, -1 outside the grid
  int surface_pieces(Vec2 p, Vec2 q) const;  ///< ceil(|q - p| / half a cell): the surface's pieces
  void add_box_point(Vec2 q);  ///< into its cell's box (robot frame)
  void add_box_point_in(int cell, Vec2 q);  ///< q's cell known (cell_at)
  void mark_return(Vec2 q);    ///< a filtered return: its cell is occupied (robot frame)
  void mark_return_in(int cell);  ///< that cell known (cell_at; -1: outside the grid)
  void allocate_distance_scratch();
  void compute_distance_field();
  template <typename T>
  void squared_distance_field(T* __restrict column, T* __restrict gap, T* __restrict padded);
  void list_boxed_cells();  ///< boxed_list_: the cells with a box, in order
  void compute_obstacle_distances();
  void reset_scan_frame();

  OccupancyMapParams params_;
  int n_ = 0;
  double origin_ = 0.0, inverse_resolution_ = 1.0;  // origin() and 1 / resolution, computed once
  double near_returns2_ = 0.0;  // [m^2] returns nearer than this need no surface piece between
  // Polar table of the grid for the current scan geometry: beam index (-1 outside the field of
  // view) and range from the laser of each cell.
  std::vector<int> cell_beam_;
  std::vector<float> cell_range_;
  std::vector<std::uint8_t> in_view_;  // 1 where a beam covers the cell
  // The same table by beam: beam b's cells are beam_cells_[beam_first_[b] .. beam_first_[b + 1]),
  // nearest first, with their ranges beside them (a beam is classified outwards).
  std::vector<std::int32_t> beam_first_, beam_cells_;
  std::vector<float> beam_cell_ranges_;
  std::vector<std::uint8_t> returned_;  // 1 where this scan has a return
  ScanView table_geometry_{};
  std::vector<double> beam_cos_, beam_sin_;   // beam directions in the robot frame
  std::vector<std::size_t> footprint_cells_;  // cells under the robot
  // Buffers.
  std::vector<double> clean_;     // valid beams clamped to max_range, NaN if invalid
  std::vector<int> valid_run_;    // number of consecutive valid beams ending at each beam
  std::vector<double> filtered_;  // clean_ after the median filter
  std::vector<std::uint8_t> shadowed_;  // 1 where a cell lies in that shadow (unknown, no cell geometry)
  std::vector<CellState> grid_;
  std::vector<float> distance_;  // [cells] to the nearest unknown cell
  std::vector<Box> box_;                 // per cell: the box of its returns (scan frame)
  std::vector<std::uint8_t> boxed_;      // 1 where box_ holds one
  std::vector<std::int32_t> boxed_list_;  // the boxed cells (capacity: every cell)
  std::vector<float> obstacle_distance_;  // [m] from each cell centre to the nearest box
  std::vector<std::int32_t> nearest_box_;  // that box's cell, -1 if none within the cap
  std::vector<float> centre_buffer_;      // cell centres along an axis [m]
  std::vector<int> disc_half_;            // half widths of the disc of the cap, per row
  std::vector<float> span_buffer_;        // one row of a box's disc (and a block): squared distances
  std::vector<float> padded_centres_;     // cell centres, the cap before the grid and a row of a disc after (infinite)
  std::vector<float> disc_mask_;          // 0 for 2 cap + 1 lanes, then a block of inf
  std::size_t box_stride_ = 0;            // a row of the boxes' scratch: the grid's, the cap and a block each side
  float box_far_ = 0.0f;                  // [m^2] the cap squared: no box within it
  std::vector<float> box_d2_;             // padded scratch: squared distance to the nearest box
  std::vector<std::int32_t> box_owner_;   // padded scratch: that box's cell
  bool initial_disc_pending_ = true;  // no scan accepted since reset()
  int cap_cells_ = 0;            // distances are exact up to this many cells
  // The distance field's scratch, rows of stride_ (n rounded up to a block): squared distances
  // along the columns, a sweep's gaps, a row padded by the cap, its minimum; bytes or floats.
  std::size_t stride_ = 0;
  bool distances_fit_bytes_ = false;
  std::vector<std::uint8_t> byte_scratch_;
  std::vector<float> float_scratch_;
  std::vector<float> sqrt_of_;  // square roots of 0 .. (cap + 1)^2
  std::size_t column_cells() const { return static_cast<std::size_t>(n_) * stride_; }
  // World memory of obstacles: a rolling window of last-seen times in the odometry frame, one
  // slot (its fields together: one cache line per look-up) per world cell.
  struct MemorySlot {
    double seen = -std::numeric_limits<double>::infinity();
    Vec2 lo{}, hi{};            // the box of its returns (odometry frame)
    std::int32_t cx = 0, cy = 0;  // world cell of the slot
    std::uint8_t listed = 0;    // in memory_list_
  };
  int memory_n_ = 0;
  std::vector<MemorySlot> memory_;
  std::vector<std::size_t> memory_list_;             // slots holding an obstacle
  // World memory of free cells: last time each was seen free (same slots as the obstacles').
  struct FreeSlot {
    std::int32_t cx = 0, cy = 0;
    double seen = -std::numeric_limits<double>::infinity();
  };
  std::vector<FreeSlot> free_memory_;
  // The odometry-frame cell of each grid cell at this scan, and its memory slot.
  std::vector<std::int32_t> world_cx_, world_cy_;
  std::vector<std::uint32_t> world_slot_;
  double pose_x_ = 0.0, pose_y_ = 0.0, pose_yaw_ = 0.0;
  // From the robot frame now to the robot frame of the last scan (rotation c, s; translation).
  double to_scan_c_ = 1.0, to_scan_s_ = 0.0, to_scan_x_ = 0.0, to_scan_y_ = 0.0;
  ScanStats stats_{};
  std::uint64_t scan_count_ = 0;

 public:
  // Snapshots (Controller::snapshot): a copy of the map is its state -- the memories of
  // obstacles and free cells, the grid and fields of the last scan, the pose -- and allocates.
  /// Takes everything from `snapshot` but the parameters (what follows from them alone is the
  /// same: Controller refuses other structural parameters).
  void restore(const OccupancyMap& snapshot);
};

}  // namespace forceguide
