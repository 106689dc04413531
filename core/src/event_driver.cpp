#include "forceguide/event_driver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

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
  pending_.assign(params_.scan_capacity, Pending{});
  ranges_.assign(params_.scan_capacity * max_beams_, 0.0);
  applied_.assign(params_.scan_capacity, AppliedScan{});
}

void EventDriver::reset() {
  head_ = count_ = applied_count_ = 0;
  has_reference_ = has_stray_ = false;
  last_dt_ = 0.0;
  restarted_ = false;
}

bool EventDriver::push_scan(std::int64_t stamp, std::int64_t apply_at, const ScanView& scan) {
  // A scan of more beams than the map holds is queued all the same, its ranges cut to what the
  // buffer holds and its count kept: the map then rejects it (and names why) at its slot,
  // before reading a range, as it would have rejected it directly.
  const std::size_t kept = scan.ranges == nullptr ? 0 : std::min(scan.count, max_beams_);
  bool kept_all = kept == scan.count;
  if (count_ == pending_.size()) {  // full: the oldest goes, as a bounded queue drops it
    head_ = (head_ + 1) % pending_.size();
    --count_;
    kept_all = false;
  }
  const std::size_t slot = (head_ + count_) % pending_.size();
  double* ranges = ranges_.data() + slot * max_beams_;
  if (kept > 0) std::copy(scan.ranges, scan.ranges + kept, ranges);
  const double* view = scan.ranges == nullptr ? nullptr : ranges;
  pending_[slot] = {stamp, apply_at, {view, scan.count, scan.angle_min, scan.angle_max, scan.angle_increment}};
  ++count_;
  return kept_all;
}

void EventDriver::apply_scans(std::int64_t stamp) {
  // In arrival order (the live graph's queue): a scan waits for its slot, and those behind it
  // wait with it.
  applied_count_ = 0;
  while (count_ > 0 && pending_[head_].apply_at <= stamp) {
    const Pending& p = pending_[head_];
    applied_[applied_count_++] = {p.stamp, controller_.update_scan(p.view)};
    head_ = (head_ + 1) % pending_.size();
    --count_;
  }
}

double EventDriver::dt_of(std::int64_t stamp, double gap) {
  restarted_ = false;
  const double max_dt = controller_.params().options.max_dt;
  const bool silent = !has_reference_ || !(gap <= params_.silence);  // NaN gap: a silence
  if (!silent) {
    const double dt = seconds_between(stamp, reference_);
    if (dt > 0.0 && dt <= max_dt) {
      reference_ = stamp;
      has_stray_ = false;
      return dt;
    }
    const bool follows_stray = has_stray_ && [&] {
      const double from_stray = seconds_between(stamp, stray_);
      return from_stray > 0.0 && from_stray <= max_dt;
    }();
    stray_ = stamp;
    has_stray_ = true;
    if (!follows_stray) return dt;  // the Controller's kFaultDt; the reference stays
  }
  controller_.reset();  // the first message, back after a silence, or a new time base
  restarted_ = true;
  has_reference_ = true;
  reference_ = stamp;
  has_stray_ = false;
  return params_.nominal_dt;
}

const Command& EventDriver::joint_state(std::int64_t stamp, const Frame& frame, double gap) {
  last_dt_ = dt_of(stamp, gap);
  apply_scans(stamp);
  return controller_.step(frame, last_dt_);
}

}  // namespace forceguide
