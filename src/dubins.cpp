#include "rabrl/dubins.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rabrl {
namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;

double Mod2Pi(double a) {
  a = std::fmod(a, kTwoPi);
  return a < 0.0 ? a + kTwoPi : a;
}

}  // namespace

// In the frame where the goal lies on the +x axis at distance d = D / R (units of R), with
// a = yaw0 - phi and b = yaw1 - phi, each word's three segment lengths (t, p, q) in closed form
// (Shkel and Lumelsky 2001); the length is R (t + p + q).
double DubinsLength(double x0, double y0, double yaw0, double x1, double y1, double yaw1,
                    double radius) {
  const double dx = x1 - x0, dy = y1 - y0;
  const double d = std::hypot(dx, dy) / radius;
  const double phi = d > 0.0 ? std::atan2(dy, dx) : 0.0;
  const double a = Mod2Pi(yaw0 - phi), b = Mod2Pi(yaw1 - phi);
  const double sa = std::sin(a), sb = std::sin(b), ca = std::cos(a), cb = std::cos(b);
  const double c_ab = std::cos(a - b);
  double best = std::numeric_limits<double>::infinity();
  auto consider = [&](double t, double p, double q) { best = std::min(best, t + p + q); };
  {  // LSL
    const double p_sq = 2.0 + d * d - 2.0 * c_ab + 2.0 * d * (sa - sb);
    if (p_sq >= 0.0) {
      const double tmp = std::atan2(cb - ca, d + sa - sb);
      consider(Mod2Pi(tmp - a), std::sqrt(p_sq), Mod2Pi(b - tmp));
    }
  }
  {  // RSR
    const double p_sq = 2.0 + d * d - 2.0 * c_ab + 2.0 * d * (sb - sa);
    if (p_sq >= 0.0) {
      const double tmp = std::atan2(ca - cb, d - sa + sb);
      consider(Mod2Pi(a - tmp), std::sqrt(p_sq), Mod2Pi(tmp - b));
    }
  }
  {  // LSR
    const double p_sq = -2.0 + d * d + 2.0 * c_ab + 2.0 * d * (sa + sb);
    if (p_sq >= 0.0) {
      const double p = std::sqrt(p_sq);
      const double tmp = std::atan2(-ca - cb, d + sa + sb) - std::atan2(-2.0, p);
      consider(Mod2Pi(tmp - a), p, Mod2Pi(tmp - b));
    }
  }
  {  // RSL
    const double p_sq = -2.0 + d * d + 2.0 * c_ab - 2.0 * d * (sa + sb);
    if (p_sq >= 0.0) {
      const double p = std::sqrt(p_sq);
      const double tmp = std::atan2(ca + cb, d - sa - sb) - std::atan2(2.0, p);
      consider(Mod2Pi(a - tmp), p, Mod2Pi(b - tmp));
    }
  }
  {  // RLR
    const double tmp = (6.0 - d * d + 2.0 * c_ab + 2.0 * d * (sa - sb)) / 8.0;
    if (std::abs(tmp) <= 1.0) {
      const double ph = std::atan2(ca - cb, d - sa + sb);
      const double p = Mod2Pi(kTwoPi - std::acos(tmp));
      const double t = Mod2Pi(a - ph + Mod2Pi(p / 2.0));
      consider(t, p, Mod2Pi(a - b - t + Mod2Pi(p)));
    }
  }
  {  // LRL
    const double tmp = (6.0 - d * d + 2.0 * c_ab + 2.0 * d * (sb - sa)) / 8.0;
    if (std::abs(tmp) <= 1.0) {
      const double ph = std::atan2(ca - cb, d + sa - sb);
      const double p = Mod2Pi(kTwoPi - std::acos(tmp));
      const double t = Mod2Pi(-a - ph + p / 2.0);
      consider(t, p, Mod2Pi(Mod2Pi(b) - a - t + Mod2Pi(p)));
    }
  }
  return best * radius;
}

}  // namespace rabrl
