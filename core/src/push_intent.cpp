#include "forceguide/push_intent.hpp"

#include <algorithm>
#include <cmath>

#include "validation.hpp"

namespace forceguide {

namespace {
constexpr double kHalfPi = 1.5707963267948966;

// |arc length| from P to a goal at distance rho and bearing gamma on the arc tangent to x:
// the chord-tangent angle is half the central angle, so the arc is rho * gamma / sin(gamma).
double arc_length_to(double rho, double gamma) {
  const double ratio = std::abs(gamma) < 1e-8 ? 1.0 : gamma / std::sin(gamma);
  return std::abs(rho) * ratio;
}
}  // namespace

void PushIntentParams::validate() const {
  detail::require_finite(c_rho_g, "PushIntentParams.c_rho_g");
  detail::require_finite(c_gamma_g, "PushIntentParams.c_gamma_g");
  detail::require_non_negative(t_deadband, "PushIntentParams.t_deadband");
  detail::require_positive(rho_max, "PushIntentParams.rho_max");
  if (!(gamma_max > 0.0 && gamma_max <= kHalfPi + 1e-12))
    detail::fail("PushIntentParams.gamma_max", "in (0, pi/2]", gamma_max);
  detail::require_positive(path_spacing, "PushIntentParams.path_spacing");
  const double longest = arc_length_to(rho_max, gamma_max);
  if (std::ceil(longest / path_spacing) > static_cast<double>(kMaxPathPoints))
    detail::fail("PushIntentParams.path_spacing",
                 "large enough for the longest arc (rho_max, gamma_max) to fit in 128 points",
                 path_spacing);
}

PushIntent::PushIntent(const PushIntentParams& params) : params_(params) { params_.validate(); }

Vec2 arc_point(double curvature, double s) {
  const double phi = curvature * s;
  if (std::abs(phi) < 1e-6) {  // series of sin(phi)/k and (1 - cos(phi))/k
    return {s * (1.0 - phi * phi / 6.0), 0.5 * phi * s * (1.0 - phi * phi / 12.0)};
  }
  const double half_sine = std::sin(0.5 * phi);  // 1 - cos(phi) = 2 sin^2(phi/2), without cancellation
  return {std::sin(phi) / curvature, 2.0 * half_sine * half_sine / curvature};
}

void PushIntent::compute(const Wrench& wrench, PushGoal& out) const {
  const PushIntentParams& p = params_;
  out.rho = std::clamp(p.c_rho_g * wrench.fx, -p.rho_max, p.rho_max);            // eq. 4.20
  const double intent = std::copysign(std::max(0.0, std::abs(wrench.tz) - p.t_deadband), wrench.tz);
  out.gamma = std::clamp(p.c_gamma_g * intent, -p.gamma_max, p.gamma_max);       // eq. 4.21
  out.point = {out.rho * std::cos(out.gamma), out.rho * std::sin(out.gamma)};
  // The circle through P tangent to the heading and through g (the ICR on the lateral axis,
  // reachable in Mode 1): centre (0, 1/k) with k = 2 sin(gamma) / rho.
  out.curvature = out.rho == 0.0 ? 0.0 : 2.0 * std::sin(out.gamma) / out.rho;
  out.arc_length = arc_length_to(out.rho, out.gamma);
  out.path_size = 0;
  // A goal closer than a hair of the spacing (round-off of a zero force) has no path.
  if (out.arc_length < 1e-9 * p.path_spacing) return;
  const double step = out.rho < 0.0 ? -p.path_spacing : p.path_spacing;
  const auto count = std::clamp<std::size_t>(
      static_cast<std::size_t>(std::ceil(out.arc_length / p.path_spacing - 1e-9)), 1, kMaxPathPoints);
  fill_arc(out.curvature, step, count, out.path.data());
  out.path_size = count;
  out.path[count - 1] = out.point;  // the goal itself, exactly (the last step may be shorter)
}

void fill_arc(double curvature, double step, std::size_t count, Vec2* points) {
  const double dphi = curvature * step;
  if (std::abs(dphi * static_cast<double>(count)) < 1e-3) {  // nearly straight: the series is exact enough
    for (std::size_t j = 1; j <= count; ++j) points[j - 1] = arc_point(curvature, step * static_cast<double>(j));
    return;
  }
  // Rotate (cos phi, sin phi) by dphi at each point: one sine and cosine for the whole path.
  const double c = std::cos(dphi), s = std::sin(dphi);
  double cos_phi = 1.0, sin_phi = 0.0;
  for (std::size_t j = 1; j <= count; ++j) {
    const double next_cos = cos_phi * c - sin_phi * s;
    sin_phi = sin_phi * c + cos_phi * s;
    cos_phi = next_cos;
    // 1 - cos(phi) = sin^2(phi) / (1 + cos(phi)) avoids the cancellation for small phi.
    const double versine = cos_phi > 0.0 ? sin_phi * sin_phi / (1.0 + cos_phi) : 1.0 - cos_phi;
    points[j - 1] = {sin_phi / curvature, versine / curvature};
  }
}

}  // namespace forceguide
