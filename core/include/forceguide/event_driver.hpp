// EventDriver: the one policy by which stamped inputs reach a Controller. The live ROS graph
// and the replay of a bag drive it alike, so that a replay is the run (docs/ros.md):
//  - a scan goes in before the first joint state stamped at or after its slot -- its stamp plus
//    the scan delay live, or where a recording says the live graph applied it -- whatever order
//    the messages arrived in; a joint state's scans go in before its step;
//  - a joint state's dt is the difference of the stamps [ns]. A stamp out of line (not after
//    the last, or a gap beyond ControllerOptions::max_dt) is stepped as it is (the Controller's
//    kFaultDt: a safe stop) but does not become the time reference -- one message stamped
//    1000 s ahead must not make every later one bad -- unless the next one follows it: then
//    the sender's clock has moved for good, and the Controller restarts from rest on it;
//  - the first joint state, and the first after a silence longer than `silence` (measured by
//    the caller: wall time live, stamps in a replay), restart the Controller from rest with
//    the nominal dt: the watchdog stopped the robot meanwhile.
// Scans are copied into buffers allocated at construction: no allocation per event.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "forceguide/controller.hpp"

namespace forceguide {

struct EventDriverParams {
  double scan_delay = 0.0;        ///< a scan's slot is its stamp plus this [s] (ros.scan_delay)
  double silence = 0.1;           ///< a longer gap restarts from rest [s] (ros.joint_states_timeout)
  double nominal_dt = 1e-3;       ///< the dt of a restart [s] (1 / estimator.sample_rate_hz)
  std::size_t scan_capacity = 8;  ///< scans waiting for their slot; beyond, the oldest is dropped

  /// Throws std::invalid_argument naming the first invalid field.
  void validate() const;
};

/// A scan the last joint_state() applied: its stamp [ns] and what the map made of it.
struct AppliedScan {
  std::int64_t stamp = 0;
  ScanStats stats{};
};

/// A scan waiting for its slot.
struct PendingScan {
  std::int64_t stamp = 0, apply_at = 0;
  ScanView view{};  ///< angles; ranges null, or pointing into its slot of EventDriverState::ranges
};

/// What EventDriver carries from one event to the next (a snapshot; it allocates, the driver's
/// events never do): the scans waiting in their ring, the time reference, what the last joint
/// state did.
struct EventDriverState {
  std::vector<PendingScan> pending;   ///< a ring of scan_capacity
  std::vector<double> ranges;         ///< scan_capacity x max_beams
  std::vector<AppliedScan> applied;   ///< scan_capacity
  std::size_t head = 0, count = 0, applied_count = 0;
  bool has_reference = false;
  std::int64_t reference = 0;  ///< the last stamp in line
  bool has_stray = false;
  std::int64_t stray = 0;      ///< the last stamp out of line, if the last message's
  double last_dt = 0.0;
  bool restarted = false;
};

class EventDriver {
 public:
  /// Drives `controller` (which must outlive the driver); scans of up to
  /// OccupancyMapParams::max_beams beams.
  EventDriver(Controller& controller, const EventDriverParams& params);

  /// A scan stamped `stamp` [ns], to go in before the first joint state stamped at or after
  /// `apply_at` [ns] (live: stamp + scan_delay, see slot()). Returns false if it pushed the oldest
  /// waiting scan out (scan_capacity), or has more beams than the map holds (it goes in all the
  /// same, and the map rejects it at its slot, naming why).
  bool push_scan(std::int64_t stamp, std::int64_t apply_at, const ScanView& scan);
  /// A joint state stamped `stamp` [ns], `gap` [s] after the last one by the caller's clock:
  /// its scans, then Controller::step with the dt of the rule above.
  const Command& joint_state(std::int64_t stamp, const Frame& frame, double gap);
  /// Forgets the time reference and the waiting scans (the Controller is the caller's to reset).
  void reset();
  const EventDriverState& state() const { return state_; }
  /// Throws std::invalid_argument if `state` is of a driver of another scan_capacity or
  /// max_beams (then nothing changes).
  void restore(const EventDriverState& state);

  /// The live slot of a scan stamped `stamp`: stamp + scan_delay [ns] (at most the last stamp).
  std::int64_t slot(std::int64_t stamp) const;
  /// What the last joint_state() did: its dt [s], whether it restarted the Controller, and the
  /// scans it applied (in order).
  double last_dt() const { return state_.last_dt; }
  bool restarted() const { return state_.restarted; }
  std::size_t applied_count() const { return state_.applied_count; }
  const AppliedScan& applied(std::size_t i) const { return state_.applied[i]; }
  std::size_t waiting() const { return state_.count; }
  const EventDriverParams& params() const { return params_; }

 private:
  double dt_of(std::int64_t stamp, double gap);
  void apply_scans(std::int64_t stamp);
  double* slot_ranges(std::size_t slot) { return state_.ranges.data() + slot * max_beams_; }

  Controller& controller_;
  EventDriverParams params_;
  std::int64_t delay_ns_ = 0;
  std::size_t max_beams_ = 0;
  EventDriverState state_{};
};

}  // namespace forceguide
