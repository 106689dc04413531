#include "forceguide/filters.hpp"

#include <cmath>
#include <complex>

#include "validation.hpp"

namespace forceguide {

namespace {

constexpr double kPi = 3.14159265358979323846;

// A conjugate pair of analog prototype poles (the one with positive imaginary part) and the
// prototype gain, mapped as scipy does: lp2lp_zpk to the pre-warped cutoff, then bilinear_zpk
// at fs = 2 (frequencies normalised to Nyquist), zeros of a low-pass at z = -1.
BiquadCoefficients from_analog_prototype(std::complex<double> pole, double gain, double cutoff) {
  const double fs2 = 4.0;  // 2 * fs with fs = 2
  const double warped = fs2 * std::tan(kPi * cutoff / 2.0);
  const std::complex<double> p = pole * warped;
  const double k = gain * warped * warped;
  const std::complex<double> pz = (fs2 + p) / (fs2 - p);
  const double kz = k / std::norm(fs2 - p);  // k / prod(fs2 - p) over the pair, real
  BiquadCoefficients c;
  c.b0 = kz;
  c.b1 = 2.0 * kz;
  c.b2 = kz;
  c.a1 = -2.0 * pz.real();
  c.a2 = std::norm(pz);
  return c;
}

}  // namespace

BiquadCoefficients design_cheby1_lowpass(double cutoff, double ripple_db, bool normalise_dc) {
  detail::require_in_open_interval(cutoff, 0.0, 1.0, "cutoff");
  detail::require_positive(ripple_db, "ripple_db");
  // scipy.signal.cheb1ap(2, rp): poles -sinh(mu + j theta), theta = +-pi/4.
  const double eps = std::sqrt(std::pow(10.0, 0.1 * ripple_db) - 1.0);
  const double mu = std::asinh(1.0 / eps) / 2.0;
  const std::complex<double> pole = -std::sinh(std::complex<double>(mu, kPi / 4.0));
  const double gain = std::norm(pole) / std::sqrt(1.0 + eps * eps);  // even order: DC = 1/sqrt(1+eps^2)
  BiquadCoefficients c = from_analog_prototype(pole, gain, cutoff);
  if (normalise_dc) {
    const double scale = 1.0 / c.dc_gain();
    c.b0 *= scale;
    c.b1 *= scale;
    c.b2 *= scale;
  }
  return c;
}

BiquadCoefficients design_butter_lowpass(double cutoff) {
  detail::require_in_open_interval(cutoff, 0.0, 1.0, "cutoff");
  const std::complex<double> pole = -std::exp(std::complex<double>(0.0, -kPi / 4.0));  // buttap(2)
  return from_analog_prototype(pole, 1.0, cutoff);
}

BiquadCoefficients design_lowpass(FilterKind kind, double cutoff, double ripple_db) {
  return kind == FilterKind::kButterworth ? design_butter_lowpass(cutoff)
                                          : design_cheby1_lowpass(cutoff, ripple_db, true);
}

BiquadState biquad_steady_state(const BiquadCoefficients& c, double x) {
  const double y = c.dc_gain() * x;
  BiquadState s;
  s.z2 = c.b2 * x - c.a2 * y;
  s.z1 = y - c.b0 * x;
  return s;
}

}  // namespace forceguide
