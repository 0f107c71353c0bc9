#include "rabrl/statistics.h"

#include <algorithm>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>

#include "rabrl/error.h"

namespace rabrl {

WelchResult WelchTTest(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() < 2 || b.size() < 2)
    throw Error("Welch t-test needs at least two values per sample");
  WelchResult r;
  auto moments = [](const std::vector<double>& x, double* m, double* v) {
    // Identical values have variance exactly 0 (the rounded mean could otherwise leave ~1e-32
    // and a meaningless t of 1e16).
    if (std::all_of(x.begin(), x.end(), [&](double y) { return y == x[0]; })) {
      *m = x[0];
      *v = 0.0;
      return;
    }
    double s = 0;
    for (double y : x) s += y;
    *m = s / x.size();
    double q = 0;
    for (double y : x) q += (y - *m) * (y - *m);
    *v = q / (x.size() - 1);
  };
  moments(a, &r.mean_a, &r.var_a);
  moments(b, &r.mean_b, &r.var_b);
  const double sa = r.var_a / a.size(), sb = r.var_b / b.size();
  if (sa + sb == 0.0) {
    r.defined = false;
    r.p = r.mean_a == r.mean_b ? 1.0 : 0.0;
    r.t = r.mean_a == r.mean_b ? 0.0 : INFINITY;
    r.note = r.mean_a == r.mean_b ? "zero variance on both sides, equal means"
                                  : "zero variance on both sides, different means";
    return r;
  }
  r.t = (r.mean_a - r.mean_b) / std::sqrt(sa + sb);
  r.df = (sa + sb) * (sa + sb) / (sa * sa / (a.size() - 1) + sb * sb / (b.size() - 1));
  boost::math::students_t dist(r.df);
  r.p = 2.0 * boost::math::cdf(boost::math::complement(dist, std::abs(r.t)));
  return r;
}

}  // namespace rabrl
