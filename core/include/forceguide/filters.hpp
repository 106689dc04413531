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

/// What a biquad carries from one sample to the next: the two delays of transposed direct form II.
struct BiquadState {
  double z1 = 0.0, z2 = 0.0;
};

/// One sample through H(z) in transposed direct form II (scipy.signal.lfilter's), the state
/// kept apart from the coefficients: a component's filters are its parameters' coefficients and
/// its state's delays.
inline double biquad_step(const BiquadCoefficients& c, BiquadState& s, double x) {
  const double y = c.b0 * x + s.z1;
  s.z1 = c.b1 * x - c.a1 * y + s.z2;
  s.z2 = c.b2 * x - c.a2 * y;
  return y;
}

/// The state of the steady state of a constant input x (no start-up transient).
BiquadState biquad_steady_state(const BiquadCoefficients& c, double x);

/// One channel of a biquad; the state is two doubles, so stepping never allocates.
class Biquad {
 public:
  Biquad() = default;
  explicit Biquad(const BiquadCoefficients& c) : c_(c) {}

  double step(double x) { return biquad_step(c_, state_, x); }
  void reset() { state_ = {}; }
  /// Sets the state to the steady state of a constant input x (no start-up transient).
  void reset_to(double x) { state_ = biquad_steady_state(c_, x); }
  const BiquadCoefficients& coefficients() const { return c_; }
  const BiquadState& state() const { return state_; }
  void restore(const BiquadState& state) { state_ = state; }

 private:
  BiquadCoefficients c_{};
  BiquadState state_{};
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
