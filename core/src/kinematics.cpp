#include "forceguide/kinematics.hpp"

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
    if (std::hypot(ax, ay) >= params_.min_contact_speed) {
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
  // Normal equations N x = r of the 8 rows: rolling  [c, s, bx s - by c] x = radius * phi_dot,
  //                                          no slip [-s, c, bx c + by s] x = 0.
  double n[3][3] = {};
  double r[3] = {};
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const double c = std::cos(steer_angle[i]), s = std::sin(steer_angle[i]);
    const Vec2 b = contact_point(geometry_.wheels[i], steer_angle[i]);
    const double rolling[3] = {c, s, b.x * s - b.y * c};
    const double lateral[3] = {-s, c, b.x * c + b.y * s};
    const double speed = geometry_.wheel_radius * wheel_speed[i];
    for (int row = 0; row < 3; ++row) {
      r[row] += rolling[row] * speed;
      for (int col = 0; col < 3; ++col)
        n[row][col] += rolling[row] * rolling[col] + lateral[row] * lateral[col];
    }
  }
  // Cramer's rule on the symmetric 3x3 system.
  auto det3 = [](const double m[3][3]) {
    return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
           m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
           m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
  };
  const double det = det3(n);
  if (std::abs(det) < 1e-15) return {};
  double x[3];
  for (int col = 0; col < 3; ++col) {
    double m[3][3];
    for (int row = 0; row < 3; ++row)
      for (int k = 0; k < 3; ++k) m[row][k] = k == col ? r[row] : n[row][k];
    x[col] = det3(m) / det;
  }
  return {x[0], x[1], x[2]};
}

}  // namespace forceguide
