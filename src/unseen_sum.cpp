#include "rabrl/unseen_sum.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include "rabrl/error.h"

namespace rabrl {
namespace {
constexpr double kStateLimit = 5e7;

double LogAdd(double a, double b) {
  const double m = std::max(a, b);
  return m == -INFINITY ? m : m + std::log(std::exp(a - m) + std::exp(b - m));
}

// log sum_i e^(x_i) over a stream of terms: the sum is kept relative to the largest term so far,
// compensated (Neumaier), and logged once. Summing tens of thousands of terms by pairwise
// log-add lost up to 5e-10 relative at 64 features; this keeps the sums to ~1e-15.
class LogSum {
 public:
  void Add(double x) {
    if (x == -INFINITY) return;
    if (x > max_) {
      const double r = max_ == -INFINITY ? 0.0 : std::exp(max_ - x);
      sum_ *= r;
      comp_ *= r;
      max_ = x;
      Accumulate(1.0);
    } else {
      Accumulate(std::exp(x - max_));
    }
  }
  double Log() const { return max_ == -INFINITY ? max_ : max_ + std::log(sum_ + comp_); }

 private:
  void Accumulate(double v) {
    const double t = sum_ + v;
    comp_ += std::abs(sum_) >= std::abs(v) ? (sum_ - t) + v : (v - t) + sum_;
    sum_ = t;
  }
  double max_ = -INFINITY, sum_ = 0.0, comp_ = 0.0;
};

// Binomial coefficients C(n, k) for n < rows, k < cols, as doubles (exact below 2^53).
std::vector<std::vector<double>> Pascal(int rows, int cols) {
  std::vector<std::vector<double>> c(rows, std::vector<double>(cols, 0.0));
  for (int n = 0; n < rows; ++n) {
    c[n][0] = 1.0;
    for (int k = 1; k < cols && k <= n; ++k)
      c[n][k] = c[n - 1][k - 1] + (k <= n - 1 ? c[n - 1][k] : 0.0);
  }
  return c;
}
}  // namespace

UnseenSum::UnseenSum(const RewardSpace& space, PriorKind kind, const std::vector<double>& alpha)
    : space_(space), kind_(kind), alpha_(alpha) {
  const int D = space.dimension();
  for (int k = 0; k < D; ++k)
    if (space.summed()[k]) summed_.push_back(k);
  U_ = static_cast<int>(summed_.size());
  K_ = space.num_values();
  if (U_ == 0) throw Error("unseen sum: the space sums no feature out");
  if (kind == PriorKind::kDirichlet) {
    if (static_cast<int>(alpha.size()) != D)
      throw Error("dirichlet prior: expected one alpha per feature (" + std::to_string(D) +
                  "), got " + std::to_string(alpha.size()));
    for (int k = 0; k < D; ++k)
      if (!(alpha[k] > 1.0) || !std::isfinite(alpha[k]))
        throw Error("dirichlet prior: alpha of '" + space.features()[k] +
                    "' must be a finite number > 1 (the paper's condition), got " +
                    std::to_string(alpha[k]));
    for (double a : alpha) excess_ += a - 1.0;
  }
  coupled_ = kind == PriorKind::kDirichlet ||
             (kind == PriorKind::kUniform && space.gauge() == Gauge::kNone);
  // Per enumerated vector: log sum over its seen weights of e^(b_i), and the digit its seen
  // weights share (-1 when they differ).
  const long n = space.size();
  seen_exp_.resize(n);
  constant_.resize(n);
  for (long i = 0; i < n; ++i) {
    double lse = -INFINITY;
    int c = -2;
    for (int k = 0; k < D; ++k) {
      if (space.summed()[k]) continue;
      lse = LogAdd(lse, space.values()[space.digit(i, k)]);
      const int d = space.digit(i, k);
      c = c == -2 ? d : (c == d ? c : -1);
    }
    seen_exp_[i] = lse;
    constant_[i] = c;
  }
  if (coupled_) BuildProgramme();
  // The prior's normaliser over the whole space.
  LogSum norm;
  for (long i = 0; i < n; ++i) {
    const double f = LogF(i);
    if (f == -INFINITY) continue;
    if (!coupled_) {
      norm.Add(f + U_ * std::log(static_cast<double>(K_)));
      continue;
    }
    for (std::size_t c = 0; c < log_f_[U_].size(); ++c) norm.Add(f + log_f_[U_][c] + LogG(i, c));
  }
  log_norm_ = norm.Log();
  if (log_norm_ == -INFINITY) throw Error("the prior excludes every vector of this space");
}

// Compositions of j into K parts are ranked by the combinatorial number system: with
// c_t = N_0 + ... + N_(t-1) + t - 1 (t = 1..K-1, strictly increasing), rank = sum_t C(c_t, t),
// a bijection onto [0, C(j + K - 1, K - 1)). Rank 0 is every feature at max W, the last rank
// every feature at min W.
void UnseenSum::BuildProgramme() {
  double total = 0.0;
  {
    // C(U + K, K) compositions over all levels.
    double c = 1.0;
    for (int t = 1; t <= K_; ++t) c = c * (U_ + t) / t;
    total = c;
  }
  if (total > kStateLimit) {
    std::ostringstream o;
    o << "the prior's sum over the " << U_ << " unseen features needs " << total
      << " states (compositions of " << U_ << " into |W| = " << K_ << " parts), over the limit of "
      << kStateLimit << ": use fewer values in W, or the uniform or flat prior (closed forms)";
    throw Error(o.str());
  }
  binom_ = Pascal(U_ + K_ + 1, K_ + 1);
  counts_.assign(U_ + 1, {});
  next_.assign(U_, {});
  log_f_.assign(U_ + 1, {});
  counts_[0].assign(K_, 0);
  log_f_[0] = {0.0};
  std::vector<int> c(K_);
  for (int j = 0; j < U_; ++j) {
    const std::size_t here = log_f_[j].size();
    const std::size_t there = static_cast<std::size_t>(binom_[j + 1 + K_ - 1][K_ - 1]);
    counts_[j + 1].assign(there * K_, 0);
    log_f_[j + 1].assign(there, -INFINITY);
    next_[j].assign(here * K_, 0);
    for (std::size_t a = 0; a < here; ++a)
      for (int v = 0; v < K_; ++v) {
        std::copy_n(&counts_[j][a * K_], K_, c.begin());
        ++c[v];
        const std::size_t b = Rank(c.data());
        next_[j][a * K_ + v] = static_cast<int>(b);
        std::copy(c.begin(), c.end(), &counts_[j + 1][b * K_]);
        log_f_[j + 1][b] = LogAdd(log_f_[j + 1][b], log_f_[j][a] + LogTheta(j, v));
      }
  }
  unseen_exp_.resize(log_f_[U_].size());
  for (std::size_t b = 0; b < unseen_exp_.size(); ++b) {
    double lse = -INFINITY;
    for (int v = 0; v < K_; ++v) {
      const int nv = counts_[U_][b * K_ + v];
      if (nv > 0) lse = LogAdd(lse, std::log(static_cast<double>(nv)) + space_.values()[v]);
    }
    unseen_exp_[b] = lse;
  }
}

std::size_t UnseenSum::Rank(const int* counts) const {
  double r = 0.0;
  int prefix = 0;
  for (int t = 1; t < K_; ++t) {
    prefix += counts[t - 1];
    r += binom_[prefix + t - 1][t];
  }
  return static_cast<std::size_t>(r);
}

double UnseenSum::LogTheta(int j, int v) const {
  return kind_ == PriorKind::kDirichlet ? (alpha_[summed_[j]] - 1.0) * space_.values()[v] : 0.0;
}

double UnseenSum::LogF(long i) const {
  switch (kind_) {
    case PriorKind::kDirichlet: {
      double s = 0.0;
      for (int k = 0; k < space_.dimension(); ++k)
        if (!space_.summed()[k]) s += (alpha_[k] - 1.0) * space_.values()[space_.digit(i, k)];
      return s;
    }
    case PriorKind::kUniform:
      if (space_.gauge() == Gauge::kSeenMax && space_.num_seen() >= 2 && constant_[i] >= 0)
        return -INFINITY;
      return 0.0;
    case PriorKind::kFlat:
      return 0.0;
  }
  return 0.0;
}

double UnseenSum::LogG(long i, std::size_t c) const {
  if (kind_ == PriorKind::kDirichlet) return -excess_ * LogAdd(seen_exp_[i], unseen_exp_[c]);
  if (kind_ == PriorKind::kUniform && space_.gauge() == Gauge::kNone && constant_[i] >= 0 &&
      counts_[U_][c * K_ + constant_[i]] == U_)
    return -INFINITY;  // every one of the D weights equal (Eq. 11)
  return 0.0;
}

std::vector<double> UnseenSum::LogBlockPrior() const {
  const long n = space_.size();
  std::vector<double> lp(n);
  for (long i = 0; i < n; ++i) {
    const double f = LogF(i);
    if (f == -INFINITY || !coupled_) {
      lp[i] = f == -INFINITY ? f : f + U_ * std::log(static_cast<double>(K_)) - log_norm_;
      continue;
    }
    LogSum s;
    for (std::size_t c = 0; c < log_f_[U_].size(); ++c) s.Add(log_f_[U_][c] + LogG(i, c));
    lp[i] = f + s.Log() - log_norm_;
  }
  return lp;
}

std::vector<std::vector<double>> UnseenSum::Marginals(
    const std::vector<double>& log_likelihood) const {
  std::vector<std::vector<double>> out(U_, std::vector<double>(K_, 1.0 / K_));
  if (!coupled_) return out;  // theta and g constant: every unseen feature exactly uniform
  const long n = space_.size();
  // T(N) = sum_b L(b) f(b) g(b, N) on the last level.
  const std::size_t last = log_f_[U_].size();
  std::vector<LogSum> ts(last);
  for (long i = 0; i < n; ++i) {
    const double f = LogF(i);
    if (f == -INFINITY || std::isnan(log_likelihood[i]) || log_likelihood[i] == -INFINITY) continue;
    for (std::size_t c = 0; c < last; ++c) ts[c].Add(log_likelihood[i] + f + LogG(i, c));
  }
  std::vector<double> t(last);
  for (std::size_t c = 0; c < last; ++c) t[c] = ts[c].Log();
  // The adjoint pass, level by level from the last: B_U = T, B_j(c) = sum_v theta_j(v)
  // B_(j+1)(next(c, v)); feature j's marginal at v is sum_c F_j(c) theta_j(v) B_(j+1)(next(c, v)).
  std::vector<double> b = std::move(t);
  for (int j = U_ - 1; j >= 0; --j) {
    const std::size_t here = log_f_[j].size();
    std::vector<double> prev(here);
    std::vector<LogSum> m(K_);
    for (std::size_t a = 0; a < here; ++a) {
      LogSum p;
      for (int v = 0; v < K_; ++v) {
        const double x = LogTheta(j, v) + b[next_[j][a * K_ + v]];
        p.Add(x);
        m[v].Add(log_f_[j][a] + x);
      }
      prev[a] = p.Log();
    }
    LogSum z;
    for (const auto& x : m) z.Add(x.Log());
    if (!std::isfinite(z.Log())) throw Error("posterior: every reward vector has probability zero");
    for (int v = 0; v < K_; ++v) out[j][v] = std::exp(m[v].Log() - z.Log());
    b = std::move(prev);
  }
  return out;
}

void UnseenSum::Mode(const std::vector<double>& log_likelihood, long* block,
                     std::vector<int>* digits) const {
  // Summed features in the order that takes values from max W down: larger alpha first (the
  // largest sum of (alpha_k - 1) x_k for given counts), later features first among equals.
  std::vector<int> order(U_);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    const double ta = LogTheta(a, K_ - 1) - LogTheta(a, 0),
                 tb = LogTheta(b, K_ - 1) - LogTheta(b, 0);
    return ta != tb ? ta > tb : a > b;
  });
  auto assign = [&](const int* counts, std::vector<int>* d, double* theta) {
    d->assign(U_, 0);
    *theta = 0.0;
    int at = 0;
    for (int v = K_ - 1; v >= 0; --v)
      for (int q = 0; q < counts[v]; ++q, ++at) {
        (*d)[order[at]] = v;
        *theta += LogTheta(order[at], v);
      }
  };
  const long n = space_.size();
  double best = -INFINITY;
  *block = -1;
  std::size_t best_c = 0;
  std::vector<int> all_low(K_, 0);
  all_low[0] = U_;
  std::vector<int> d;
  // Per composition of the last level, the best sum of log theta over its assignments.
  std::vector<double> theta(coupled_ ? log_f_[U_].size() : 0);
  for (std::size_t c = 0; c < theta.size(); ++c) assign(&counts_[U_][c * K_], &d, &theta[c]);
  for (long i = 0; i < n; ++i) {
    const double f = LogF(i);
    if (f == -INFINITY || std::isnan(log_likelihood[i]) || log_likelihood[i] == -INFINITY) continue;
    if (!coupled_) {
      if (log_likelihood[i] + f > best) {
        best = log_likelihood[i] + f;
        *block = i;
      }
      continue;
    }
    // Compositions from the last rank (all at min W) down.
    for (std::size_t c = theta.size(); c-- > 0;) {
      const double s = log_likelihood[i] + f + theta[c] + LogG(i, c);
      if (s > best) {
        best = s;
        *block = i;
        best_c = c;
      }
    }
  }
  if (*block < 0) throw Error("posterior: every reward vector has probability zero");
  double unused;
  assign(coupled_ ? &counts_[U_][best_c * K_] : all_low.data(), digits, &unused);
}

double UnseenSum::LogPrior(long i, const std::vector<int>& digits) const {
  const double f = LogF(i);
  if (f == -INFINITY) return f;
  if (!coupled_) return f - log_norm_;
  double theta = 0.0;
  std::vector<int> counts(K_, 0);
  for (int j = 0; j < U_; ++j) {
    theta += LogTheta(j, digits[j]);
    ++counts[digits[j]];
  }
  return f + theta + LogG(i, Rank(counts.data())) - log_norm_;
}

}  // namespace rabrl
