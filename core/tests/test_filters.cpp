// Tests of the second-order low-pass filters (thesis eq. 4.2). Every expectation comes from the
// analog prototypes and the bilinear transform worked out by hand below, never from the code:
//   Chebyshev I, order 2:  |H(jW)|^2 = 1 / (1 + eps^2 T2(W/Wc)^2),  T2(x) = 2x^2 - 1,
//                          eps = sqrt(10^(ripple/10) - 1), so |H(0)| = |H(jWc)| = 10^(-ripple/20).
//   Butterworth, order 2:  |H(jW)|^2 = 1 / (1 + (W/Wc)^4).
// The pre-warped bilinear transform maps the digital frequency w [rad/sample] to W = tan(w/2)
// and the cutoff (normalised to Nyquist) to Wc = tan(pi * cutoff / 2), so the digital response is
// the analog one at W = tan(w/2) exactly.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "forceguide/filters.hpp"

namespace {

using forceguide::Biquad;
using forceguide::BiquadCoefficients;
using forceguide::FilterKind;

constexpr double kPi = 3.14159265358979323846;

// H(e^{jw}) evaluated straight from the coefficients.
std::complex<double> response(const BiquadCoefficients& c, double w) {
  const std::complex<double> z1 = std::polar(1.0, -w);  // z^-1
  const std::complex<double> z2 = z1 * z1;
  return (c.b0 + c.b1 * z1 + c.b2 * z2) / (1.0 + c.a1 * z1 + c.a2 * z2);
}

double cheby_eps(double ripple_db) { return std::sqrt(std::pow(10.0, ripple_db / 10.0) - 1.0); }

// |H|^2 of the 2nd-order Chebyshev I prototype, mapped by the bilinear transform.
double cheby_magnitude(double cutoff, double ripple_db, double w) {
  const double x = std::tan(w / 2.0) / std::tan(kPi * cutoff / 2.0);
  const double t2 = 2.0 * x * x - 1.0;
  const double eps = cheby_eps(ripple_db);
  return 1.0 / std::sqrt(1.0 + eps * eps * t2 * t2);
}

double butter_magnitude(double cutoff, double w) {
  const double x = std::tan(w / 2.0) / std::tan(kPi * cutoff / 2.0);
  return 1.0 / std::sqrt(1.0 + x * x * x * x);
}

const std::vector<double> kCutoffs{0.01, 0.05, 0.1, 0.3, 0.5, 0.8};
const std::vector<double> kRipples{0.1, 0.5, 1.0, 3.0};

}  // namespace

// An even-order Chebyshev I sits at the bottom of its ripple at DC: 10^(-ripple/20) as designed.
TEST(Cheby1Design, UnnormalisedDcGainIsTheRippleFloor) {
  for (double ripple : kRipples) {
    const BiquadCoefficients c = forceguide::design_cheby1_lowpass(0.05, ripple, false);
    EXPECT_NEAR(c.dc_gain(), std::pow(10.0, -ripple / 20.0), 1e-12) << "ripple " << ripple;
  }
  // The architecture guide's numbers: 0.944 at 0.5 dB, 0.891 at 1 dB.
  EXPECT_NEAR(forceguide::design_cheby1_lowpass(0.05, 0.5, false).dc_gain(), 0.944, 5e-4);
  EXPECT_NEAR(forceguide::design_cheby1_lowpass(0.05, 1.0, false).dc_gain(), 0.891, 5e-4);
}

// Normalised, a steady torque passes unchanged: DC gain exactly 1 (also evaluated as H(z=1)).
TEST(Cheby1Design, NormalisedDcGainIsOne) {
  for (double cutoff : kCutoffs) {
    for (double ripple : kRipples) {
      const BiquadCoefficients c = forceguide::design_cheby1_lowpass(cutoff, ripple, true);
      EXPECT_NEAR(c.dc_gain(), 1.0, 1e-12);
      EXPECT_NEAR(std::abs(response(c, 0.0)), 1.0, 1e-12);
    }
  }
}

// The coefficients are those of H(s) = K / (s^2 + a s + b) with s = c (1 - z^-1)/(1 + z^-1),
// c = 2 fs = 4, poles of the prototype -sinh(mu) sin(pi/4) +- j cosh(mu) cos(pi/4) scaled by the
// pre-warped cutoff Wa = 4 tan(pi cutoff / 2), K = b 10^(-ripple/20). Substituting by hand:
//   b0 = K/D0, b1 = 2K/D0, b2 = K/D0, a1 = (2b - 2c^2)/D0, a2 = (c^2 - a c + b)/D0,
//   D0 = c^2 + a c + b.
TEST(Cheby1Design, CoefficientsMatchHandBilinearTransform) {
  for (double cutoff : kCutoffs) {
    for (double ripple : kRipples) {
      const double eps = cheby_eps(ripple);
      const double mu = std::asinh(1.0 / eps) / 2.0;
      const double wa = 4.0 * std::tan(kPi * cutoff / 2.0);
      const double re = -std::sinh(mu) * std::sin(kPi / 4.0) * wa;
      const double im = std::cosh(mu) * std::cos(kPi / 4.0) * wa;
      const double a = -2.0 * re, b = re * re + im * im;
      const double k = b * std::pow(10.0, -ripple / 20.0);
      const double c = 4.0;
      const double d0 = c * c + a * c + b;
      const BiquadCoefficients got = forceguide::design_cheby1_lowpass(cutoff, ripple, false);
      const double tol = 1e-12;
      EXPECT_NEAR(got.b0, k / d0, tol) << cutoff << " " << ripple;
      EXPECT_NEAR(got.b1, 2.0 * k / d0, tol);
      EXPECT_NEAR(got.b2, k / d0, tol);
      EXPECT_NEAR(got.a1, (2.0 * b - 2.0 * c * c) / d0, tol);
      EXPECT_NEAR(got.a2, (c * c - a * c + b) / d0, tol);
    }
  }
}

// The whole magnitude response follows the Chebyshev closed form: equal to the ripple floor at
// DC and at the cutoff (the ripple edge), 1 at the ripple peak W = Wc / sqrt(2), falling beyond.
TEST(Cheby1Design, MagnitudeResponseMatchesClosedForm) {
  for (double cutoff : kCutoffs) {
    for (double ripple : kRipples) {
      const BiquadCoefficients c = forceguide::design_cheby1_lowpass(cutoff, ripple, false);
      for (int k = 0; k < 200; ++k) {
        const double w = kPi * 0.995 * k / 199.0;
        EXPECT_NEAR(std::abs(response(c, w)), cheby_magnitude(cutoff, ripple, w), 1e-9)
            << "cutoff " << cutoff << " ripple " << ripple << " w " << w;
      }
      const double floor = std::pow(10.0, -ripple / 20.0);
      EXPECT_NEAR(std::abs(response(c, kPi * cutoff)), floor, 1e-10);  // edge of the ripple band
      const double w_peak = 2.0 * std::atan(std::tan(kPi * cutoff / 2.0) / std::sqrt(2.0));
      EXPECT_NEAR(std::abs(response(c, w_peak)), 1.0, 1e-10);
      EXPECT_LT(std::abs(response(c, kPi * std::min(0.99, cutoff * 1.5))), floor);
      EXPECT_NEAR(std::abs(response(c, kPi)), 0.0, 1e-12);  // double zero at Nyquist
    }
  }
}

// Normalised, the response is the closed form scaled by 10^(ripple/20): 1 at DC and at the cutoff.
TEST(Cheby1Design, NormalisedResponseIsUnityAtDcAndCutoff) {
  const BiquadCoefficients c = forceguide::design_cheby1_lowpass(0.05, 0.5, true);
  EXPECT_NEAR(std::abs(response(c, kPi * 0.05)), 1.0, 1e-10);
  const double scale = std::pow(10.0, 0.5 / 20.0);
  for (double w : {0.01, 0.1, 0.3, 1.0, 2.0})
    EXPECT_NEAR(std::abs(response(c, w)), scale * cheby_magnitude(0.05, 0.5, w), 1e-9);
}

// A stable filter: both poles (roots of z^2 + a1 z + a2) strictly inside the unit circle.
TEST(Cheby1Design, PolesInsideUnitCircle) {
  for (double cutoff : kCutoffs) {
    for (double ripple : kRipples) {
      for (bool normalise : {false, true}) {
        const BiquadCoefficients c = forceguide::design_cheby1_lowpass(cutoff, ripple, normalise);
        const std::complex<double> disc = std::sqrt(std::complex<double>(c.a1 * c.a1 - 4.0 * c.a2));
        EXPECT_LT(std::abs((-c.a1 + disc) / 2.0), 1.0) << cutoff << " " << ripple;
        EXPECT_LT(std::abs((-c.a1 - disc) / 2.0), 1.0) << cutoff << " " << ripple;
      }
    }
  }
}

// Low-frequency group delay: the bilinear map gives tau_d(0) = (c/2) * tau_a(0) samples with
// tau_a(0) = a / b for K / (s^2 + a s + b); about 6 samples at cutoff 0.05, 0.5 dB (the
// architecture guide's estimation delay). tau_d from the coefficients:
//   sum(n b_n)/sum(b_n) - sum(n a_n)/sum(a_n).
TEST(Cheby1Design, GroupDelayAtDcAboutSixSamples) {
  const double cutoff = 0.05, ripple = 0.5;
  const BiquadCoefficients c = forceguide::design_cheby1_lowpass(cutoff, ripple, true);
  const double tau = (c.b1 + 2.0 * c.b2) / (c.b0 + c.b1 + c.b2) - (c.a1 + 2.0 * c.a2) / (1.0 + c.a1 + c.a2);
  const double mu = std::asinh(1.0 / cheby_eps(ripple)) / 2.0;
  const double wa = 4.0 * std::tan(kPi * cutoff / 2.0);
  const double a = 2.0 * std::sinh(mu) * std::sin(kPi / 4.0) * wa;
  const double b = wa * wa * (std::pow(std::sinh(mu) * std::sin(kPi / 4.0), 2) +
                              std::pow(std::cosh(mu) * std::cos(kPi / 4.0), 2));
  EXPECT_NEAR(tau, 2.0 * a / b, 1e-9);
  EXPECT_NEAR(tau, 6.0, 0.5);
}

// Butterworth: maximally flat, exactly 1/sqrt(2) (-3 dB) at the cutoff, unit DC gain, and the
// closed form everywhere.
TEST(ButterDesign, HalfPowerAtCutoffAndClosedForm) {
  for (double cutoff : kCutoffs) {
    const BiquadCoefficients c = forceguide::design_butter_lowpass(cutoff);
    EXPECT_NEAR(c.dc_gain(), 1.0, 1e-12);
    EXPECT_NEAR(std::abs(response(c, kPi * cutoff)), 1.0 / std::sqrt(2.0), 1e-12) << cutoff;
    for (int k = 0; k < 100; ++k) {
      const double w = kPi * 0.99 * k / 99.0;
      EXPECT_NEAR(std::abs(response(c, w)), butter_magnitude(cutoff, w), 1e-9);
    }
    const std::complex<double> disc = std::sqrt(std::complex<double>(c.a1 * c.a1 - 4.0 * c.a2));
    EXPECT_LT(std::abs((-c.a1 + disc) / 2.0), 1.0);
    EXPECT_LT(std::abs((-c.a1 - disc) / 2.0), 1.0);
  }
}

// design_lowpass picks the kind; its Chebyshev is the DC-normalised one (eq. 4.2 as used).
TEST(LowpassDesign, DispatchesOnKind) {
  const BiquadCoefficients butter = forceguide::design_lowpass(FilterKind::kButterworth, 0.05, 0.5);
  EXPECT_NEAR(std::abs(response(butter, kPi * 0.05)), 1.0 / std::sqrt(2.0), 1e-12);
  const BiquadCoefficients cheby = forceguide::design_lowpass(FilterKind::kChebyshev1, 0.05, 1.0);
  EXPECT_NEAR(cheby.dc_gain(), 1.0, 1e-12);
  EXPECT_NEAR(std::abs(response(cheby, kPi * 0.05)), 1.0, 1e-10);
}

// The step response of a stable filter settles to its DC gain (un-normalised: the ripple floor).
TEST(Biquad, StepResponseSettlesToDcGain) {
  for (bool normalise : {false, true}) {
    const BiquadCoefficients c = forceguide::design_cheby1_lowpass(0.05, 1.0, normalise);
    Biquad f(c);
    double y = 0.0;
    for (int n = 0; n < 2000; ++n) y = f.step(2.5);
    EXPECT_NEAR(y, 2.5 * (normalise ? 1.0 : std::pow(10.0, -1.0 / 20.0)), 1e-9);
  }
}

// The filter computes the difference equation
//   y[n] = b0 x[n] + b1 x[n-1] + b2 x[n-2] - a1 y[n-1] - a2 y[n-2]
// (direct form I, written here independently) on an arbitrary input.
TEST(Biquad, MatchesDifferenceEquation) {
  const BiquadCoefficients c = forceguide::design_cheby1_lowpass(0.1, 0.5, true);
  Biquad f(c);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> noise(-1.0, 1.0);
  double x1 = 0, x2 = 0, y1 = 0, y2 = 0;
  for (int n = 0; n < 500; ++n) {
    const double x = noise(rng);
    const double expected = c.b0 * x + c.b1 * x1 + c.b2 * x2 - c.a1 * y1 - c.a2 * y2;
    EXPECT_NEAR(f.step(x), expected, 1e-12);
    x2 = x1; x1 = x; y2 = y1; y1 = expected;
  }
}

// reset_to(x) puts the filter in the steady state of a constant x: no start-up transient.
// reset() returns it to rest: the impulse response starts again with b0.
TEST(Biquad, ResetToSteadyStateAndReset) {
  const BiquadCoefficients c = forceguide::design_cheby1_lowpass(0.05, 0.5, false);
  Biquad f(c);
  f.reset_to(3.0);
  for (int n = 0; n < 50; ++n) EXPECT_NEAR(f.step(3.0), 3.0 * std::pow(10.0, -0.5 / 20.0), 1e-12);
  f.reset();
  EXPECT_DOUBLE_EQ(f.step(1.0), c.b0);
  EXPECT_DOUBLE_EQ(f.step(0.0), c.b1 - c.a1 * c.b0);
}

// A cutoff outside (0, 1) of Nyquist, or a non-positive ripple, has no filter: rejected by name.
TEST(FilterDesign, InvalidArgumentsThrowNamingTheField) {
  auto expect_throw = [](auto&& call, const std::string& field) {
    try {
      call();
      ADD_FAILURE() << "no exception for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  expect_throw([] { forceguide::design_cheby1_lowpass(0.0, 0.5, true); }, "cutoff");
  expect_throw([] { forceguide::design_cheby1_lowpass(1.0, 0.5, true); }, "cutoff");
  expect_throw([] { forceguide::design_cheby1_lowpass(-0.1, 0.5, true); }, "cutoff");
  expect_throw([] { forceguide::design_cheby1_lowpass(std::nan(""), 0.5, true); }, "cutoff");
  expect_throw([] { forceguide::design_cheby1_lowpass(0.05, 0.0, true); }, "ripple");
  expect_throw([] { forceguide::design_cheby1_lowpass(0.05, -1.0, true); }, "ripple");
  expect_throw([] { forceguide::design_butter_lowpass(1.5); }, "cutoff");
  expect_throw([] { forceguide::design_butter_lowpass(0.0); }, "cutoff");
}

// LagGain is 1 - exp(-dt / tau), whichever of the two changed since the last call.
TEST(LagGain, IsTheExactStepOfAFirstOrderLagForTheCurrentTauAndDt) {
  forceguide::LagGain gain;
  EXPECT_NEAR(gain(0.005, 1e-3), 1.0 - std::exp(-0.2), 1e-15);
  EXPECT_NEAR(gain(0.005, 1e-3), 1.0 - std::exp(-0.2), 1e-15);  // remembered
  EXPECT_NEAR(gain(0.005, 2e-3), 1.0 - std::exp(-0.4), 1e-15);  // a longer tick
  EXPECT_NEAR(gain(0.010, 2e-3), 1.0 - std::exp(-0.2), 1e-15);  // another time constant
  EXPECT_NEAR(gain(1e9, 1e-3), 1e-12, 1e-24);                   // no cancellation for a slow lag
}
