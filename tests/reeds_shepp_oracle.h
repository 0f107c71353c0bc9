#pragma once
// The Reeds-Shepp shortest path length (Reeds and Shepp 1990), for the tests only: the 48
// words' closed forms as OMPL writes them (ompl/base/spaces/src/ReedsSheppStateSpace.cpp,
// Copyright (c) 2010 Rice University, BSD licence), lengths only. Independent of the planner.
#include <algorithm>
#include <cmath>
#include <limits>

namespace rabrl::test::rs {

constexpr double kPi = 3.14159265358979323846, kZero = 10 * std::numeric_limits<double>::epsilon();

inline double Mod2Pi(double x) {
  double v = std::fmod(x, 2 * kPi);
  if (v < -kPi)
    v += 2 * kPi;
  else if (v > kPi)
    v -= 2 * kPi;
  return v;
}
inline void Polar(double x, double y, double& r, double& theta) {
  r = std::sqrt(x * x + y * y);
  theta = std::atan2(y, x);
}
inline void TauOmega(double u, double v, double xi, double eta, double phi, double& tau,
                     double& omega) {
  const double delta = Mod2Pi(u - v), A = std::sin(u) - std::sin(delta),
               B = std::cos(u) - std::cos(delta) - 1.;
  const double t1 = std::atan2(eta * A - xi * B, xi * A + eta * B),
               t2 = 2. * (std::cos(delta) - std::cos(v) - std::cos(u)) + 3;
  tau = (t2 < 0) ? Mod2Pi(t1 + kPi) : Mod2Pi(t1);
  omega = Mod2Pi(tau - u + v - phi);
}
inline bool LpSpLp(double x, double y, double phi, double& t, double& u, double& v) {
  Polar(x - std::sin(phi), y - 1. + std::cos(phi), u, t);
  if (t < -kZero) return false;
  v = Mod2Pi(phi - t);
  return v >= -kZero;
}
inline bool LpSpRp(double x, double y, double phi, double& t, double& u, double& v) {
  double t1, u1;
  Polar(x + std::sin(phi), y - 1. - std::cos(phi), u1, t1);
  u1 = u1 * u1;
  if (u1 < 4.) return false;
  u = std::sqrt(u1 - 4.);
  t = Mod2Pi(t1 + std::atan2(2., u));
  v = Mod2Pi(t - phi);
  return t >= -kZero && v >= -kZero;
}
inline bool LpRmL(double x, double y, double phi, double& t, double& u, double& v) {
  double u1, theta;
  Polar(x - std::sin(phi), y - 1. + std::cos(phi), u1, theta);
  if (u1 > 4.) return false;
  u = -2. * std::asin(.25 * u1);
  t = Mod2Pi(theta + .5 * u + kPi);
  v = Mod2Pi(phi - t + u);
  return t >= -kZero && u <= kZero;
}
inline bool LpRupLumRm(double x, double y, double phi, double& t, double& u, double& v) {
  const double xi = x + std::sin(phi), eta = y - 1. - std::cos(phi),
               rho = .25 * (2. + std::sqrt(xi * xi + eta * eta));
  if (rho > 1.) return false;
  u = std::acos(rho);
  TauOmega(u, -u, xi, eta, phi, t, v);
  return t >= -kZero && v <= kZero;
}
inline bool LpRumLumRp(double x, double y, double phi, double& t, double& u, double& v) {
  const double xi = x + std::sin(phi), eta = y - 1. - std::cos(phi),
               rho = (20. - xi * xi - eta * eta) / 16.;
  if (!(rho >= 0 && rho <= 1)) return false;
  u = -std::acos(rho);
  if (u < -.5 * kPi) return false;
  TauOmega(u, u, xi, eta, phi, t, v);
  return t >= -kZero && v >= -kZero;
}
inline bool LpRmSmLm(double x, double y, double phi, double& t, double& u, double& v) {
  double rho, theta;
  Polar(x - std::sin(phi), y - 1. + std::cos(phi), rho, theta);
  if (rho < 2.) return false;
  const double r = std::sqrt(rho * rho - 4.);
  u = 2. - r;
  t = Mod2Pi(theta + std::atan2(r, -2.));
  v = Mod2Pi(phi - .5 * kPi - t);
  return t >= -kZero && u <= kZero && v <= kZero;
}
inline bool LpRmSmRm(double x, double y, double phi, double& t, double& u, double& v) {
  const double xi = x + std::sin(phi), eta = y - 1. - std::cos(phi);
  double rho, theta;
  Polar(-eta, xi, rho, theta);
  if (rho < 2.) return false;
  t = theta;
  u = 2. - rho;
  v = Mod2Pi(t + .5 * kPi - phi);
  return t >= -kZero && u <= kZero && v <= kZero;
}
inline bool LpRmSLmRp(double x, double y, double phi, double& t, double& u, double& v) {
  const double xi = x + std::sin(phi), eta = y - 1. - std::cos(phi);
  double rho, theta;
  Polar(xi, eta, rho, theta);
  if (rho < 2.) return false;
  u = 4. - std::sqrt(rho * rho - 4.);
  if (u > kZero) return false;
  t = Mod2Pi(std::atan2((4 - u) * xi - 2 * eta, -2 * xi + (u - 4) * eta));
  v = Mod2Pi(t - phi);
  return t >= -kZero && v >= -kZero;
}

// Shortest length in units of the turning radius, from (0, 0, 0) to (x, y, phi).
inline double UnitLength(double x, double y, double phi) {
  double best = std::numeric_limits<double>::infinity(), t, u, v;
  using Word = bool (*)(double, double, double, double&, double&, double&);
  // Each word under time flip and reflection; `extra` is the fixed part of its length; the
  // "backwards" forms of CCC and CCSC use the end pose seen from the goal.
  auto four = [&](Word w, double xx, double yy, double pp, double ku, double extra) {
    const double s[4][3] = {{xx, yy, pp}, {-xx, yy, -pp}, {xx, -yy, -pp}, {-xx, -yy, pp}};
    for (const auto& q : s)
      if (w(q[0], q[1], q[2], t, u, v))
        best = std::min(best, std::abs(t) + ku * std::abs(u) + std::abs(v) + extra);
  };
  const double xb = x * std::cos(phi) + y * std::sin(phi),
               yb = x * std::sin(phi) - y * std::cos(phi);
  four(LpSpLp, x, y, phi, 1, 0);
  four(LpSpRp, x, y, phi, 1, 0);
  four(LpRmL, x, y, phi, 1, 0);
  four(LpRmL, xb, yb, phi, 1, 0);
  four(LpRupLumRm, x, y, phi, 2, 0);
  four(LpRumLumRp, x, y, phi, 2, 0);
  four(LpRmSmLm, x, y, phi, 1, .5 * kPi);
  four(LpRmSmRm, x, y, phi, 1, .5 * kPi);
  four(LpRmSmLm, xb, yb, phi, 1, .5 * kPi);
  four(LpRmSmRm, xb, yb, phi, 1, .5 * kPi);
  four(LpRmSLmRp, x, y, phi, 1, kPi);
  return best;
}

// Between two poses in metres and radians, turning radius r.
inline double Length(double x0, double y0, double yaw0, double x1, double y1, double yaw1,
                     double r) {
  const double dx = x1 - x0, dy = y1 - y0, c = std::cos(yaw0), s = std::sin(yaw0);
  return r * UnitLength((c * dx + s * dy) / r, (-s * dx + c * dy) / r, yaw1 - yaw0);
}

}  // namespace rabrl::test::rs
