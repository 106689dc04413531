// Second-order IIR low-pass filters: the Chebyshev type I of eq. 4.2 and a Butterworth, designed
// exactly as scipy.signal.cheby1 / butter do (analog prototype, pre-warped bilinear transform),
// run in transposed direct form II as scipy.signal.lfilter does.
#pragma once

#include <cmath>
#include <limits>

namespace forceguide {

/// Coefficients of H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2).
struct BiquadCoefficients {
  double b0 = 1.0, b1 = 0.0, b2 = 0.0;
  double a1 = 0.0, a2 = 0.0;

  double dc_gain() const { return (b0 + b1 + b2) / (1.0 + a1 + a2); }
};

enum class FilterKind { kChebyshev1, kButterworth };

/// 2nd-order Chebyshev type I low-pass, cutoff normalised to Nyquist (0 < cutoff < 1), pass-band
/// ripple in dB (> 0). With normalise_dc the numerator is scaled to a unit DC gain: an even-order
/// Chebyshev I has DC gain 10^(-ripple/20) as designed, which would under-report a steady push.
BiquadCoefficients design_cheby1_lowpass(double cutoff, double ripple_db, bool normalise_dc);

/// 2nd-order Butterworth low-pass, cutoff normalised to Nyquist (unit DC gain by construction).
BiquadCoefficients design_butter_lowpass(double cutoff);

BiquadCoefficients design_lowpass(FilterKind kind, double cutoff, double ripple_db);

/// One channel of a biquad; the state is two doubles, so stepping never allocates.
class Biquad {
 public:
  Biquad() = default;
  explicit Biquad(const BiquadCoefficients& c) : c_(c) {}

  double step(double x) {
    const double y = c_.b0 * x + z1_;
    z1_ = c_.b1 * x - c_.a1 * y + z2_;
    z2_ = c_.b2 * x - c_.a2 * y;
    return y;
  }
  void reset() { z1_ = z2_ = 0.0; }
  /// Sets the state to the steady state of a constant input x (no start-up transient).
  void reset_to(double x);
  const BiquadCoefficients& coefficients() const { return c_; }

 private:
  BiquadCoefficients c_{};
  double z1_ = 0.0, z2_ = 0.0;
};

/// One exact step of a first-order lag x' = (target - x) / tau, given its gain (a LagGain's).
inline double lag_toward(double x, double target, double gain) { return x + gain * (target - x); }

/// The gain 1 - exp(-dt / tau) of one exact step of a first-order lag, remembered for the last
/// (tau, dt): both rarely change between ticks, and expm1 is among a tick's dearest operations.
class LagGain {
 public:
  double operator()(double tau, double dt) {
    if (!(tau == tau_ && dt == dt_)) {
      tau_ = tau;
      dt_ = dt;
      gain_ = -std::expm1(-dt / tau);
    }
    return gain_;
  }

 private:
  double tau_ = std::numeric_limits<double>::quiet_NaN(), dt_ = tau_, gain_ = 0.0;
};

}  // namespace forceguide
