#include "forceguide/event_driver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "validation.hpp"

namespace forceguide {

namespace {
constexpr double kNs = 1e9;
constexpr std::int64_t kMaxStamp = std::numeric_limits<std::int64_t>::max();
constexpr std::int64_t kMinStamp = std::numeric_limits<std::int64_t>::min();

// later - earlier in seconds, without the overflow of int64 (stamps come from anywhere).
double seconds_between(std::int64_t later, std::int64_t earlier) {
  if ((earlier > 0 && later < kMinStamp + earlier) || (earlier < 0 && later > kMaxStamp + earlier))
    return later > earlier ? std::numeric_limits<double>::infinity() : -std::numeric_limits<double>::infinity();
  return static_cast<double>(later - earlier) / kNs;
}
}  // namespace

std::int64_t EventDriver::slot(std::int64_t stamp) const {
  return stamp > kMaxStamp - delay_ns_ ? kMaxStamp : stamp + delay_ns_;  // delay_ns_ >= 0
}

void EventDriverParams::validate() const {
  detail::require_non_negative(scan_delay, "EventDriverParams.scan_delay");
  if (scan_delay > 10.0) detail::fail("EventDriverParams.scan_delay", "at most 10 s", scan_delay);
  detail::require_positive(silence, "EventDriverParams.silence");
  detail::require_positive(nominal_dt, "EventDriverParams.nominal_dt");
  if (scan_capacity < 1 || scan_capacity > 1024)
    detail::fail("EventDriverParams.scan_capacity", "in [1, 1024]", static_cast<double>(scan_capacity));
}

EventDriver::EventDriver(Controller& controller, const EventDriverParams& params)
    : controller_(controller), params_(params) {
  params_.validate();
  delay_ns_ = static_cast<std::int64_t>(std::llround(params_.scan_delay * kNs));
  max_beams_ = controller.params().occupancy_map.max_beams;
  state_.pending.assign(params_.scan_capacity, PendingScan{});
  state_.ranges.assign(params_.scan_capacity * max_beams_, 0.0);
  state_.applied.assign(params_.scan_capacity, AppliedScan{});
}

void EventDriver::reset() {
  state_.head = state_.count = state_.applied_count = 0;
  state_.has_reference = state_.has_stray = false;
  state_.last_dt = 0.0;
  state_.restarted = false;
}

void EventDriver::restore(const EventDriverState& state) {
  if (state.pending.size() != state_.pending.size() || state.ranges.size() != state_.ranges.size() ||
      state.applied.size() != state_.applied.size())
    throw std::invalid_argument("EventDriver.restore: the state is of a driver of another "
                                "EventDriverParams.scan_capacity or OccupancyMapParams.max_beams");
  state_ = state;  // the same sizes: copied into the buffers, no allocation
  for (std::size_t slot = 0; slot < state_.pending.size(); ++slot) {  // into this driver's buffer
    ScanView& view = state_.pending[slot].view;
    if (view.ranges != nullptr) view.ranges = slot_ranges(slot);
  }
}

bool EventDriver::push_scan(std::int64_t stamp, std::int64_t apply_at, const ScanView& scan) {
  // A scan of more beams than the map holds is queued all the same, its ranges cut to what the
  // buffer holds and its count kept: the map then rejects it (and names why) at its slot,
  // before reading a range, as it would have rejected it directly.
  const std::size_t kept = scan.ranges == nullptr ? 0 : std::min(scan.count, max_beams_);
  bool kept_all = kept == scan.count;
  if (state_.count == state_.pending.size()) {  // full: the oldest goes, as a bounded queue drops it
    state_.head = (state_.head + 1) % state_.pending.size();
    --state_.count;
    kept_all = false;
  }
  const std::size_t slot = (state_.head + state_.count) % state_.pending.size();
  double* ranges = slot_ranges(slot);
  if (kept > 0) std::copy(scan.ranges, scan.ranges + kept, ranges);
  const double* view = scan.ranges == nullptr ? nullptr : ranges;
  state_.pending[slot] = {stamp, apply_at, {view, scan.count, scan.angle_min, scan.angle_max, scan.angle_increment}};
  ++state_.count;
  return kept_all;
}

void EventDriver::apply_scans(std::int64_t stamp) {
  // In arrival order (the live graph's queue): a scan waits for its slot, and those behind it
  // wait with it.
  state_.applied_count = 0;
  while (state_.count > 0 && state_.pending[state_.head].apply_at <= stamp) {
    const PendingScan& p = state_.pending[state_.head];
    state_.applied[state_.applied_count++] = {p.stamp, controller_.update_scan(p.view)};
    state_.head = (state_.head + 1) % state_.pending.size();
    --state_.count;
  }
}

double EventDriver::dt_of(std::int64_t stamp, double gap) {
  state_.restarted = false;
  const double max_dt = controller_.params().options.max_dt;
  const bool silent = !state_.has_reference || !(gap <= params_.silence);  // NaN gap: a silence
  if (!silent) {
    const double dt = seconds_between(stamp, state_.reference);
    if (dt > 0.0 && dt <= max_dt) {
      state_.reference = stamp;
      state_.has_stray = false;
      return dt;
    }
    const bool follows_stray = state_.has_stray && [&] {
      const double from_stray = seconds_between(stamp, state_.stray);
      return from_stray > 0.0 && from_stray <= max_dt;
    }();
    state_.stray = stamp;
    state_.has_stray = true;
    if (!follows_stray) return dt;  // the Controller's kFaultDt; the reference stays
  }
  controller_.reset();  // the first message, back after a silence, or a new time base
  state_.restarted = true;
  state_.has_reference = true;
  state_.reference = stamp;
  state_.has_stray = false;
  return params_.nominal_dt;
}

const Command& EventDriver::joint_state(std::int64_t stamp, const Frame& frame, double gap) {
  state_.last_dt = dt_of(stamp, gap);
  apply_scans(stamp);
  return controller_.step(frame, state_.last_dt);
}

}  // namespace forceguide
