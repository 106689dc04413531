// The occupancy map as it was before the speed-up of issue 14 (item 4), kept verbatim but for
// its namespace, as the reference that test_occupancy_map_equivalence.cpp holds the optimised
// OccupancyMap to: the same cells, boxes, distances, statistics and clearances for every input
// (a simulation campaign runs on this behaviour). Not part of the library.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "forceguide/occupancy_map.hpp"

namespace forceguide::reference {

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
  void remember(const ScanView& scan, double time);
  void project_memory(double time);
  void remember_free(double time);
  void project_free(double time);
  void remember_disc_free(double radius, double time);
  std::size_t slot_of(std::int32_t cx, std::int32_t cy) const;
  void seen_free(std::int32_t cx, std::int32_t cy, double time);  ///< world cell (cx, cy) seen free at time
  void mark_footprint_free();
  void add_surface_point(double x, double y, double wx, double wy, double time);
  int cell_at(Vec2 q) const;  ///< the grid cell of a robot-frame point, -1 outside the grid
  void add_box_point(Vec2 q);  ///< into its cell's box (robot frame)
  void mark_return(Vec2 q);    ///< a filtered return: its cell is occupied (robot frame)
  void compute_distance_field();
  void compute_obstacle_distances();
  void reset_scan_frame();

  OccupancyMapParams params_;
  int n_ = 0;
  // Polar table of the grid for the current scan geometry: beam index (-1 outside the field of
  // view) and range from the laser of each cell.
  std::vector<int> cell_beam_;
  std::vector<float> cell_range_;
  std::vector<std::uint8_t> in_view_;  // 1 where a beam covers the cell
  std::vector<std::uint8_t> returned_;  // 1 where this scan has a return
  ScanView table_geometry_{};
  std::vector<double> beam_cos_, beam_sin_;   // beam directions in the robot frame
  std::vector<std::size_t> footprint_cells_;  // cells under the robot
  // Buffers.
  std::vector<double> clean_;     // valid beams clamped to max_range, NaN if invalid
  std::vector<int> valid_run_;    // number of consecutive valid beams ending at each beam
  std::vector<double> filtered_;  // clean_ after the median filter
  std::vector<float> free_below_, occupied_below_;  // per beam: cell range limits of free / occupied
  std::vector<float> shadow_below_;  // per beam: the shadow bounded by the returns ends here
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
  std::vector<float> span_buffer_;        // one row of a box's disc: squared distances
  bool initial_disc_pending_ = true;  // no scan accepted since reset()
  int cap_cells_ = 0;            // distances are exact up to this many cells
  std::vector<float> row_buffer_, best_buffer_;
  // World memory of obstacles: a rolling window of last-seen times in the odometry frame.
  int memory_n_ = 0;
  std::vector<double> memory_seen_;
  std::vector<std::int32_t> memory_cx_, memory_cy_;  // world cell of each memory slot
  std::vector<Vec2> memory_lo_, memory_hi_;          // and the box of its returns (odometry frame)
  std::vector<std::size_t> memory_list_;             // slots holding an obstacle
  std::vector<std::uint8_t> memory_listed_;
  // World memory of free cells: last time each was seen free (same slots as the obstacles').
  std::vector<double> free_seen_;
  std::vector<std::int32_t> free_cx_, free_cy_;
  double pose_x_ = 0.0, pose_y_ = 0.0, pose_yaw_ = 0.0;
  // From the robot frame now to the robot frame of the last scan (rotation c, s; translation).
  double to_scan_c_ = 1.0, to_scan_s_ = 0.0, to_scan_x_ = 0.0, to_scan_y_ = 0.0;
  ScanStats stats_{};
  std::uint64_t scan_count_ = 0;
};

}  // namespace forceguide::reference
