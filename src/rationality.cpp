#include "rabrl/rationality.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "rabrl/error.h"

namespace rabrl {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kSimpson = 16;  // sub-intervals per piece (even)

// log of sum exp(x_i) w_i over a Simpson grid of f on [a, b], f given at n + 1 points.
double LogSimpson(const std::vector<double>& f, double h) {
  double m = -kInf;
  for (double v : f) m = std::max(m, v);
  if (m == -kInf) return -kInf;
  double s = 0.0;
  const int n = static_cast<int>(f.size()) - 1;
  for (int i = 0; i <= n; ++i) {
    const double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
    s += w * std::exp(f[i] - m);
  }
  return m + std::log(s * h / 3.0);
}
}  // namespace

bool RationalityOptions::Validate(double base_cost, std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!std::isfinite(tau_min) || !std::isfinite(tau_max) || !(tau_min > 0) || tau_max < tau_min)
    return fail("tau range must satisfy 0 < tau_min <= tau_max < inf");
  if (tau_min < MinimumFiniteTau(base_cost) * (1 - 1e-12)) {
    std::ostringstream o;
    o << "tau_min " << tau_min << " is below " << MinimumFiniteTau(base_cost)
      << ", where Z is not finite on every map at base cost " << base_cost;
    return fail(o.str());
  }
  if (initial_nodes < 3) return fail("initial_nodes must be >= 3");
  if (!(marginal_tolerance > 0)) return fail("marginal_tolerance must be > 0");
  if (max_levels < 0) return fail("max_levels must be >= 0");
  if (!(prune_margin >= 0)) return fail("prune_margin must be >= 0");
  return true;
}

double MinimumFiniteTau(double base_cost) {
  // 4 e^-x + 4 e^-(sqrt2 x) = 1 by bisection (decreasing in x).
  double lo = 1.0, hi = 3.0;
  for (int i = 0; i < 200; ++i) {
    const double x = 0.5 * (lo + hi);
    (4 * std::exp(-x) + 4 * std::exp(-std::sqrt(2.0) * x) > 1 ? lo : hi) = x;
  }
  return hi / base_cost;
}

void TauCurve::Add(double u, double ell) {
  if (!std::isfinite(u) || std::isnan(ell)) throw Error("tau curve: a node is not a number");
  const auto it = std::lower_bound(u_.begin(), u_.end(), u);
  const std::size_t j = it - u_.begin();
  fitted_ = false;
  if (it != u_.end() && *it == u) {
    ell_[j] = ell;
    return;
  }
  u_.insert(it, u);
  ell_.insert(ell_.begin() + j, ell);
}

void TauCurve::Fit() const {
  // Not-a-knot cubic spline in u through the nodes: second derivatives M from
  //   h_{i-1} M_{i-1} + 2 (h_{i-1} + h_i) M_i + h_i M_{i+1} = 6 (d_i - d_{i-1}),  d_i the slopes,
  // with a continuous third derivative at the second and the last but one node. ell is nearly
  // quadratic in u around tau's posterior mode, where an O(h^4) interpolant needs far fewer
  // nodes than three-point slopes did (fewer refinement rounds, each a round of solves).
  const std::size_t n = u_.size();
  m_.assign(n, 0.0);
  fitted_ = true;
  if (n < 3) return;
  if (n == 3) {  // the parabola through the three nodes
    const double d0 = (ell_[1] - ell_[0]) / (u_[1] - u_[0]),
                 d1 = (ell_[2] - ell_[1]) / (u_[2] - u_[1]);
    const double c = 2 * (d1 - d0) / (u_[2] - u_[0]);
    m_.assign(3, c);
    return;
  }
  std::vector<double> a(n * n, 0.0), r(n, 0.0);
  auto A = [&](std::size_t i, std::size_t j) -> double& { return a[i * n + j]; };
  auto h = [&](std::size_t i) { return u_[i + 1] - u_[i]; };
  for (std::size_t i = 1; i + 1 < n; ++i) {
    A(i, i - 1) = h(i - 1);
    A(i, i) = 2 * (h(i - 1) + h(i));
    A(i, i + 1) = h(i);
    r[i] = 6 * ((ell_[i + 1] - ell_[i]) / h(i) - (ell_[i] - ell_[i - 1]) / h(i - 1));
  }
  A(0, 0) = h(1);
  A(0, 1) = -(h(0) + h(1));
  A(0, 2) = h(0);
  A(n - 1, n - 3) = h(n - 2);
  A(n - 1, n - 2) = -(h(n - 3) + h(n - 2));
  A(n - 1, n - 1) = h(n - 3);
  // Gaussian elimination with partial pivoting (n is at most a few hundred).
  for (std::size_t k = 0; k < n; ++k) {
    std::size_t p = k;
    for (std::size_t i = k + 1; i < n; ++i)
      if (std::abs(A(i, k)) > std::abs(A(p, k))) p = i;
    if (p != k) {
      for (std::size_t j = 0; j < n; ++j) std::swap(A(k, j), A(p, j));
      std::swap(r[k], r[p]);
    }
    for (std::size_t i = k + 1; i < n; ++i) {
      const double f = A(i, k) / A(k, k);
      if (f == 0.0) continue;
      for (std::size_t j = k; j < n; ++j) A(i, j) -= f * A(k, j);
      r[i] -= f * r[k];
    }
  }
  for (std::size_t k = n; k-- > 0;) {
    double v = r[k];
    for (std::size_t j = k + 1; j < n; ++j) v -= A(k, j) * m_[j];
    m_[k] = v / A(k, k);
  }
}

double TauCurve::operator()(double u) const {
  // The spline, clamped between concavity's bounds on the piece (in tau): above the chord,
  // below the neighbouring chords extended (and ell <= 0).
  const std::size_t n = u_.size();
  if (n == 0) throw Error("tau curve: no nodes");
  if (n == 1) return ell_[0];
  if (!fitted_) Fit();
  std::size_t j = std::upper_bound(u_.begin(), u_.end(), u) - u_.begin();
  j = std::clamp<std::size_t>(j, 1, n - 1) - 1;
  const double h = u_[j + 1] - u_[j], p = u_[j + 1] - u, q = u - u_[j];
  double v = m_[j] * p * p * p / (6 * h) + m_[j + 1] * q * q * q / (6 * h) +
             (ell_[j] / h - m_[j] * h / 6) * p + (ell_[j + 1] / h - m_[j + 1] * h / 6) * q;
  auto t = [&](std::size_t i) { return std::exp(u_[i]); };
  const double x = std::exp(u);
  auto line = [&](std::size_t a, double xx) {
    return ell_[a] + (ell_[a + 1] - ell_[a]) * (xx - t(a)) / (t(a + 1) - t(a));
  };
  double upper = 0.0;
  if (j >= 1) upper = std::min(upper, line(j - 1, x));
  if (j + 2 < n) upper = std::min(upper, line(j + 1, x));
  const double lower = line(j, x);
  return std::max(lower, std::min(v, std::max(upper, lower)));
}

namespace {
// log of the integral of exp(f) over each piece [u_j, u_j+1], by Simpson's rule on kSimpson
// sub-intervals; f(x, j) is evaluated on piece j.
template <class F>
std::vector<double> PieceLogMasses(const std::vector<double>& u, const F& f) {
  std::vector<double> out(u.size() > 1 ? u.size() - 1 : 0);
  std::vector<double> v(kSimpson + 1);
  for (std::size_t j = 0; j + 1 < u.size(); ++j) {
    const double h = (u[j + 1] - u[j]) / kSimpson;
    for (int i = 0; i <= kSimpson; ++i) v[i] = f(u[j] + i * h, j);
    out[j] = LogSimpson(v, h);
  }
  return out;
}

// log of (1 / (u_n - u_0)) * integral of exp(f) over the nodes' range.
template <class F>
double LogAverageOf(const std::vector<double>& u, const F& f) {
  if (u.size() == 1) return f(u[0], 0);
  double total = -kInf;
  for (double piece : PieceLogMasses(u, f)) {
    const double m = std::max(total, piece);
    if (m > -kInf) total = m + std::log(std::exp(total - m) + std::exp(piece - m));
  }
  return total - std::log(u.back() - u.front());
}
}  // namespace

double TauCurve::LogAverage() const {
  if (u_.empty()) return -kInf;
  if (u_.size() == 1) return ell_[0];
  return LogAverageOf(u_, [&](double x, std::size_t) { return (*this)(x); });
}

double TauCurve::LogAverageLowerBound() const {
  if (u_.size() == 1) return ell_[0];
  return LogAverageOf(u_, [&](double x, std::size_t j) {
    // The chord in tau between nodes j and j + 1 (ell is concave in tau).
    j = std::min(j, u_.size() - 2);
    const double t0 = std::exp(u_[j]), t1 = std::exp(u_[j + 1]), t = std::exp(x);
    return ell_[j] + (ell_[j + 1] - ell_[j]) * (t - t0) / (t1 - t0);
  });
}

double TauCurve::UpperBound() const {
  const std::size_t n = u_.size();
  if (n == 1) return ell_[0];
  double ub = -kInf;
  for (double b : IntervalUpperBounds()) ub = std::max(ub, b);
  return ub;
}

std::vector<double> TauCurve::IntervalUpperBounds() const {
  const std::size_t n = u_.size();
  std::vector<double> out(n > 1 ? n - 1 : 0, 0.0);
  if (n < 3) return out;
  std::vector<double> t(n);
  for (std::size_t j = 0; j < n; ++j) t[j] = std::exp(u_[j]);
  auto line = [&](std::size_t a, double x) {  // the chord through nodes a and a + 1, at x
    return ell_[a] + (ell_[a + 1] - ell_[a]) * (x - t[a]) / (t[a + 1] - t[a]);
  };
  for (std::size_t j = 0; j + 1 < n; ++j) {
    double ub = -kInf;
    const bool left = j >= 1, right = j + 2 < n;
    auto bound = [&](double x) {
      double b = kInf;
      if (left) b = std::min(b, line(j - 1, x));
      if (right) b = std::min(b, line(j + 1, x));
      return b;
    };
    std::vector<double> xs{t[j], t[j + 1]};
    if (left && right) {
      // Where the two lines cross, if inside the interval.
      const double s1 = (ell_[j] - ell_[j - 1]) / (t[j] - t[j - 1]);
      const double s2 = (ell_[j + 2] - ell_[j + 1]) / (t[j + 2] - t[j + 1]);
      if (s1 != s2) {
        const double x = (line(j + 1, 0.0) - line(j - 1, 0.0)) / (s1 - s2);
        if (x > t[j] && x < t[j + 1]) xs.push_back(x);
      }
    }
    for (double x : xs) ub = std::max(ub, bound(x));
    out[j] = std::min(ub, 0.0);
  }
  return out;
}

std::vector<double> TauCurve::IntervalShares() const {
  std::vector<double> share = PieceLogMasses(u_, [&](double x, std::size_t) { return (*this)(x); });
  double m = -kInf;
  for (double v : share) m = std::max(m, v);
  if (m == -kInf) {
    std::fill(share.begin(), share.end(), 0.0);
    return share;
  }
  double s = 0.0;
  for (double& x : share) s += (x = std::exp(x - m));
  for (double& x : share) x /= s;
  return share;
}

TauPosterior MakeTauPosterior(const std::vector<TauCurve>& curves,
                              const std::vector<double>& log_weight, double tau_min,
                              double tau_max) {
  TauPosterior tp;
  tp.tau_min = tau_min;
  tp.tau_max = tau_max;
  if (tau_min == tau_max) {
    tp.mean = tp.median = tp.mode = tp.q05 = tp.q95 = tau_min;
    tp.tau = {tau_min};
    tp.density = {1.0};
    return tp;
  }
  tp.marginalised = true;
  const int G = 400;
  const double a = std::log(tau_min), b = std::log(tau_max), h = (b - a) / G;
  std::vector<double> lf(G + 1, -kInf);
  for (int i = 0; i <= G; ++i) {
    const double x = a + i * h;
    double m = -kInf;
    std::vector<double> terms;
    for (std::size_t c = 0; c < curves.size(); ++c) {
      if (log_weight[c] == -kInf || curves[c].u().empty()) continue;
      // A curve without its lower end (the quadrature proved that piece's mass negligible)
      // holds no mass below its first node, as in its average.
      if (x < curves[c].u().front() - 1e-12) continue;
      terms.push_back(log_weight[c] + curves[c](x));
      m = std::max(m, terms.back());
    }
    if (m == -kInf) continue;
    double s = 0.0;
    for (double t : terms) s += std::exp(t - m);
    lf[i] = m + std::log(s);
  }
  const double m = *std::max_element(lf.begin(), lf.end());
  if (m == -kInf) throw Error("tau posterior: no mass");
  tp.tau.resize(G + 1);
  tp.density.resize(G + 1);
  double z = 0.0;
  for (int i = 0; i <= G; ++i) {
    tp.tau[i] = std::exp(a + i * h);
    tp.density[i] = std::exp(lf[i] - m);
    z += (i == 0 || i == G ? 0.5 : 1.0) * tp.density[i] * h;
  }
  for (auto& d : tp.density) d /= z;
  // Moments and quantiles by the trapezoid rule in u.
  double mean = 0.0, cdf = 0.0;
  bool got05 = false, got50 = false, got95 = false;
  int best = 0;
  for (int i = 0; i <= G; ++i) {
    if (tp.density[i] > tp.density[best]) best = i;
    mean += (i == 0 || i == G ? 0.5 : 1.0) * tp.density[i] * h * tp.tau[i];
    if (i > 0) {
      const double add = 0.5 * (tp.density[i] + tp.density[i - 1]) * h;
      auto cross = [&](double q, bool* got, double* out) {
        if (!*got && cdf + add >= q) {
          const double f = add > 0 ? (q - cdf) / add : 0.0;
          *out = std::exp(a + (i - 1 + f) * h);
          *got = true;
        }
      };
      cross(0.05, &got05, &tp.q05);
      cross(0.5, &got50, &tp.median);
      cross(0.95, &got95, &tp.q95);
      cdf += add;
    }
  }
  if (!got05) tp.q05 = tau_max;
  if (!got50) tp.median = tau_max;
  if (!got95) tp.q95 = tau_max;
  tp.mean = mean;
  tp.mode = tp.tau[best];
  const double dmax = tp.density[best];
  tp.at_lower_end = tp.density.front() >= 0.1 * dmax;
  tp.at_upper_end = tp.density.back() >= 0.1 * dmax;
  return tp;
}

std::string TauPosterior::BriefReport() const {
  std::ostringstream o;
  o.precision(4);
  if (!marginalised) {
    o << "tau fixed at " << mean << " nats per unit of path cost";
    return o.str();
  }
  o << "tau (nats per unit of path cost) posterior: median " << median << ", 90% in [" << q05
    << ", " << q95 << "], mean " << mean << " (prior log-uniform on [" << tau_min << ", " << tau_max
    << "])";
  if (at_upper_end)
    o << "; it sits at the upper end of its range: the demonstrations are more deterministic "
         "than tau_max allows (raise --tau-max)";
  if (at_lower_end) o << "; it sits at the lower end of its range";
  return o.str();
}

}  // namespace rabrl
