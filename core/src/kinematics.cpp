#include "forceguide/kinematics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "validation.hpp"

namespace forceguide {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kEquatorEps = 1e-12;
}  // namespace

void KinematicsParams::validate() const {
  detail::require_positive(icr_length_scale, "KinematicsParams.icr_length_scale");
  detail::require_positive(min_contact_speed, "KinematicsParams.min_contact_speed");
}

bool Icr::planar(double length_scale, Vec2& out) const {
  if (std::abs(z) < kEquatorEps) return false;
  out = {x * length_scale / z, y * length_scale / z};
  return true;
}

Icr icr_from_twist(const Twist& twist, double length_scale) {
  const double hx = -twist.vy, hy = twist.vx, hz = twist.wz * length_scale;
  const double eta = std::sqrt(hx * hx + hy * hy + hz * hz);
  if (eta == 0.0) return Icr{0.0, 0.0, 1.0, 0.0};  // at rest: the centre, by convention
  return Icr{hx / eta, hy / eta, hz / eta, eta};
}

Twist twist_from_icr(const Icr& icr, double length_scale) {
  return {icr.eta * icr.y, -icr.eta * icr.x, icr.eta * icr.z / length_scale};
}

double angle_difference(double a, double b) {
  return wrap_angle(a - b);
}

double limit_steer(const WheelGeometry& wheel, double beta, double current, bool& flipped) {
  constexpr double kTol = 1e-9;
  double best = std::numeric_limits<double>::quiet_NaN();
  double best_distance = std::numeric_limits<double>::infinity();
  // beta + k pi for k = 0, -1, 1, ..., +-4 covers ranges within [-2 pi, 2 pi]; on a tie the
  // smallest |k| wins, so the unflipped wheel is preferred.
  const double wrapped = wrap_angle(beta);
  // The common case, decided at once: the unflipped angle in range and within pi/2 of the
  // current one; every other candidate is then at least pi/2 + kTol away and cannot win.
  if (wrapped >= wheel.steer_min - kTol && wrapped <= wheel.steer_max + kTol &&
      std::abs(wrapped - current) <= 0.5 * kPi - kTol) {
    flipped = false;
    return std::clamp(wrapped, wheel.steer_min, wheel.steer_max);
  }
  for (int j = 0; j <= 8; ++j) {
    const int k = (j % 2 == 0) ? j / 2 : -(j + 1) / 2;
    const double candidate = wrapped + k * kPi;
    if (candidate < wheel.steer_min - kTol || candidate > wheel.steer_max + kTol) continue;
    const double distance = std::abs(candidate - current);
    if (distance < best_distance - kTol) {
      best = candidate;
      best_distance = distance;
      flipped = (k % 2) != 0;
    }
  }
  // validate() guarantees a range of at least pi, so some candidate always fits.
  if (best > wheel.steer_max) best = wheel.steer_max;
  if (best < wheel.steer_min) best = wheel.steer_min;
  return best;
}

Kinematics::Kinematics(const Geometry& geometry, const KinematicsParams& params)
    : geometry_(geometry), params_(params) {
  geometry_.validate();
  params_.validate();
}

WheelCommand Kinematics::to_wheels(const Icr& icr, const WheelArray& current_steer) const {
  return to_wheels(twist_from_icr(icr, params_.icr_length_scale), current_steer);
}

WheelCommand Kinematics::to_wheels(const Twist& twist, const WheelArray& current_steer) const {
  WheelCommand command;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const WheelGeometry& wheel = geometry_.wheels[i];
    // Velocity of the steering axis A_i: perpendicular to the line from the ICR to A_i.
    const double ax = twist.vx - twist.wz * wheel.axis.y;
    const double ay = twist.vy + twist.wz * wheel.axis.x;
    double beta = current_steer[i];
    if (norm(ax, ay) >= params_.min_contact_speed) {
      bool flipped = false;
      beta = limit_steer(wheel, std::atan2(ay, ax), current_steer[i], flipped);
    } else if (beta < wheel.steer_min || beta > wheel.steer_max) {
      bool flipped = false;  // ICR on A_i: any angle works, but it must stay within the range
      beta = limit_steer(wheel, beta, beta, flipped);
    }
    // The contact B_i lies on the same axle line, so its velocity is along u(beta) too: the
    // projection gives the wheel speed with the sign of the (possibly flipped) wheel.
    const Vec2 b = contact_point(wheel, beta);
    const Vec2 u = rolling_direction(beta);
    const double bx = twist.vx - twist.wz * b.y;
    const double by = twist.vy + twist.wz * b.x;
    command.steer_angle[i] = beta;
    command.wheel_speed[i] = (bx * u.x + by * u.y) / geometry_.wheel_radius;
  }
  return command;
}

Twist Kinematics::to_twist(const WheelArray& steer_angle, const WheelArray& wheel_speed) const {
  WheelArray c{}, s{};
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    c[i] = std::cos(steer_angle[i]);
    s[i] = std::sin(steer_angle[i]);
  }
  return to_twist(c, s, wheel_speed);
}

Twist Kinematics::to_twist(const WheelArray& cos_steer, const WheelArray& sin_steer,
                           const WheelArray& wheel_speed) const {
  // Least squares of the 8 rows: rolling  [c, s, bx s - by c] x = radius * phi_dot,
  //                              no slip [-s, c, bx c + by s] x = 0.
  // Each wheel's two rows are the rigid motion of its contact B_i in an orthonormal frame, so
  // their normal matrix is that of the point B_i alone, [[1, 0, -by], [0, 1, bx], [-by, bx, |b|^2]]:
  // summed, N = [[n, 0, -Sy], [0, n, Sx], [-Sy, Sx, S2]], solved by eliminating vx and vy.
  double sx = 0.0, sy = 0.0, s2 = 0.0;
  double r[3] = {};
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const double c = cos_steer[i], s = sin_steer[i];
    const Vec2 b = contact_point(geometry_.wheels[i], c, s);
    const double speed = geometry_.wheel_radius * wheel_speed[i];
    sx += b.x;
    sy += b.y;
    s2 += b.x * b.x + b.y * b.y;
    r[0] += c * speed;
    r[1] += s * speed;
    r[2] += (b.x * s - b.y * c) * speed;
  }
  constexpr double n = static_cast<double>(kNumWheels);
  // The polar moment of the contacts about their centroid: zero only if they all coincide.
  const double spread = s2 - (sx * sx + sy * sy) / n;
  if (!(spread > 1e-12)) return {};
  const double wz = (r[2] + (sy * r[0] - sx * r[1]) / n) / spread;
  return {(r[0] + sy * wz) / n, (r[1] - sx * wz) / n, wz};
}

}  // namespace forceguide
