// Helpers shared by the GoogleTest files.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "forceguide/geometry.hpp"
#include "forceguide/types.hpp"

namespace forceguide::testing {

/// The wrench balanced by ground rolling forces f_i at the contacts B_i (hand statics, written
/// out here rather than taken from the core): F = -sum f_i u_i, T = -sum f_i (B_i x u_i)_z.
inline Wrench wrench_balanced_by(const Geometry& g, const WheelArray& f, const WheelArray& beta) {
  Wrench w;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const double c = std::cos(beta[i]), s = std::sin(beta[i]);
    const double off = g.wheels[i].arm_side * g.wheels[i].arm;
    const double bx = g.wheels[i].axis.x - off * s, by = g.wheels[i].axis.y + off * c;
    w.fx -= f[i] * c;
    w.fy -= f[i] * s;
    w.tz -= f[i] * (bx * s - by * c);
  }
  return w;
}

/// Solves m x = rhs (3x3) by Gaussian elimination with partial pivoting; false if singular
/// (a pivot below `tiny` times the largest entry).
inline bool solve3_gauss(double m[3][3], double rhs[3], double x[3], double tiny = 1e-12) {
  double scale = 0.0;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) scale = std::max(scale, std::abs(m[r][c]));
  if (!(scale > 0.0)) return false;
  for (int p = 0; p < 3; ++p) {
    int best = p;
    for (int r = p + 1; r < 3; ++r)
      if (std::abs(m[r][p]) > std::abs(m[best][p])) best = r;
    if (!(std::abs(m[best][p]) > tiny * scale)) return false;
    for (int c = 0; c < 3; ++c) std::swap(m[p][c], m[best][c]);
    std::swap(rhs[p], rhs[best]);
    for (int r = p + 1; r < 3; ++r) {
      const double k = m[r][p] / m[p][p];
      for (int c = p; c < 3; ++c) m[r][c] -= k * m[p][c];
      rhs[r] -= k * rhs[p];
    }
  }
  for (int r = 2; r >= 0; --r) {
    double v = rhs[r];
    for (int c = r + 1; c < 3; ++c) v -= m[r][c] * x[c];
    x[r] = v / m[r][r];
  }
  return true;
}

/// Contact point B_i by hand: offset arm_side * arm from A_i along the axle (-sin b, cos b).
inline Vec2 contact_by_hand(const WheelGeometry& w, double beta) {
  const double off = w.arm_side * w.arm;
  return {w.axis.x - off * std::sin(beta), w.axis.y + off * std::cos(beta)};
}

/// The rigid-body speed of each contact along its rolling direction, over r: the wheel speeds of
/// a platform moving with `t` on wheels at `beta` (hand kinematics).
inline WheelArray wheel_speeds_for(const Geometry& g, const Twist& t, const WheelArray& beta) {
  WheelArray speed{};
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const Vec2 b = contact_by_hand(g.wheels[i], beta[i]);
    const double vx = t.vx - t.wz * b.y, vy = t.vy + t.wz * b.x;
    speed[i] = (vx * std::cos(beta[i]) + vy * std::sin(beta[i])) / g.wheel_radius;
  }
  return speed;
}

/// Brute-force compliance statics, written independently of the core: the chassis rests on
/// four contacts, each a spring of stiffness 1 along its rolling direction u_i and `rho`
/// across it (along the axle n_i). A small chassis displacement d = (dx, dy, dtheta) moves
/// contact B_i by (dx - dtheta B_iy, dy + dtheta B_ix); the ground answers each contact with
/// -(u.delta) u - rho (n.delta) n. The stiffness matrix is assembled column by column by
/// probing unit displacements and summing the forces and moments geometrically, equilibrium
/// K d = w (applied wrench w at P) is solved by Gaussian elimination, and the rolling forces
/// (ground on wheel along u_i) are returned. `ok` is false when K is singular (rho = 0 with
/// parallel wheels: a wrench the rolling forces cannot carry).
inline WheelArray compliant_rolling_forces(const Geometry& g, const WheelArray& beta, const Wrench& w,
                                           double rho, bool* ok = nullptr) {
  auto contact_moves = [&](std::size_t i, const double d[3]) {
    const Vec2 b = contact_by_hand(g.wheels[i], beta[i]);
    return Vec2{d[0] - d[2] * b.y, d[1] + d[2] * b.x};
  };
  auto ground_wrench = [&](const double d[3], double out[3]) {
    out[0] = out[1] = out[2] = 0.0;
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      const double c = std::cos(beta[i]), s = std::sin(beta[i]);
      const Vec2 delta = contact_moves(i, d);
      const double along = c * delta.x + s * delta.y, across = -s * delta.x + c * delta.y;
      const double fx = -along * c - rho * across * (-s), fy = -along * s - rho * across * c;
      const Vec2 b = contact_by_hand(g.wheels[i], beta[i]);
      out[0] += fx;
      out[1] += fy;
      out[2] += b.x * fy - b.y * fx;
    }
  };
  double k[3][3];
  for (int j = 0; j < 3; ++j) {
    double unit[3] = {0.0, 0.0, 0.0}, col[3];
    unit[j] = 1.0;
    ground_wrench(unit, col);
    for (int r = 0; r < 3; ++r) k[r][j] = -col[r];  // the ground resists: K d = w
  }
  double rhs[3] = {w.fx, w.fy, w.tz}, d[3] = {0.0, 0.0, 0.0};
  const bool solved = solve3_gauss(k, rhs, d);
  if (ok != nullptr) *ok = solved;
  WheelArray f{};
  if (!solved) return f;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const Vec2 delta = contact_moves(i, d);
    f[i] = -(std::cos(beta[i]) * delta.x + std::sin(beta[i]) * delta.y);
  }
  return f;
}

/// Steering torques of the wheel statics for rolling forces f: tau_i = s_i a f_i.
inline WheelArray torques_of_rolling(const Geometry& g, const WheelArray& f) {
  WheelArray tau{};
  for (std::size_t i = 0; i < kNumWheels; ++i) tau[i] = g.wheels[i].arm_side * g.wheels[i].arm * f[i];
  return tau;
}

/// Smallest singular value of the 4x3 no-side-slip matrix of steering angles beta: rows
/// [-sin b, cos b, A_ix cos b + A_iy sin b] (the velocity of A_i across its axle, per unit
/// twist). Zero exactly when the four axle lines meet at one point (or are all parallel: a
/// point at infinity). Jacobi eigenvalues of N^T N.
inline double axle_concurrency(const Geometry& g, const WheelArray& beta) {
  double n[3][3] = {};
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const double c = std::cos(beta[i]), s = std::sin(beta[i]);
    const double row[3] = {-s, c, g.wheels[i].axis.x * c + g.wheels[i].axis.y * s};
    for (int r = 0; r < 3; ++r)
      for (int q = 0; q < 3; ++q) n[r][q] += row[r] * row[q];
  }
  for (int sweep = 0; sweep < 50; ++sweep) {
    double off = std::abs(n[0][1]) + std::abs(n[0][2]) + std::abs(n[1][2]);
    if (off < 1e-30) break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        if (std::abs(n[p][q]) < 1e-300) continue;
        const double theta = 0.5 * std::atan2(2.0 * n[p][q], n[q][q] - n[p][p]);
        const double c = std::cos(theta), s = std::sin(theta);
        for (int k = 0; k < 3; ++k) {  // columns
          const double a = n[k][p], b = n[k][q];
          n[k][p] = c * a - s * b;
          n[k][q] = s * a + c * b;
        }
        for (int k = 0; k < 3; ++k) {  // rows
          const double a = n[p][k], b = n[q][k];
          n[p][k] = c * a - s * b;
          n[q][k] = s * a + c * b;
        }
      }
  }
  const double smallest = std::min({n[0][0], n[1][1], n[2][2]});
  return std::sqrt(std::max(0.0, smallest));
}

/// `make()` must throw std::invalid_argument whose message names `field`.
template <class F>
void expect_invalid(F&& make, const std::string& field) {
  try {
    make();
    ADD_FAILURE() << "no exception; expected one naming " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

}  // namespace forceguide::testing
