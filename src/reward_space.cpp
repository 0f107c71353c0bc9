#include "rabrl/reward_space.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "rabrl/error.h"
#include "rabrl/feature_map.h"

namespace rabrl {

const char* GaugeToString(Gauge g) { return g == Gauge::kSeenMax ? "seen-max" : "none"; }

bool StringToGauge(const std::string& text, Gauge* g) {
  if (text == "seen-max")
    *g = Gauge::kSeenMax;
  else if (text == "none")
    *g = Gauge::kNone;
  else
    return false;
  return true;
}

std::vector<bool> FeaturesWithCells(const FeatureMap& map) {
  std::vector<bool> seen(map.num_features(), false);
  for (int i = 0; i < map.num_cells(); ++i) {
    if (map.is_obstacle(i)) continue;
    for (int k = 0; k < map.num_features(); ++k)
      if (map.feature(k, i) != 0.0) seen[k] = true;
  }
  return seen;
}

bool IsShiftInvariant(const FeatureMap& map) {
  bool first = true;
  double total = 0.0;
  for (int i = 0; i < map.num_cells(); ++i) {
    if (map.is_obstacle(i)) continue;
    double s = 0.0;
    for (int k = 0; k < map.num_features(); ++k) s += map.feature(k, i);
    if (first) {
      total = s;
      first = false;
    } else if (std::abs(s - total) > 1e-12 * std::max(1.0, std::abs(total))) {
      return false;
    }
  }
  return !first && total != 0.0;
}

RewardSpace::RewardSpace(std::vector<std::string> features, std::vector<double> values,
                         double max_vectors)
    : RewardSpace(features, std::move(values), std::vector<bool>(features.size(), true),
                  Gauge::kNone, max_vectors) {}

RewardSpace::RewardSpace(std::vector<std::string> features, std::vector<double> values,
                         std::vector<bool> seen, Gauge gauge, double max_vectors)
    : features_(std::move(features)),
      values_(std::move(values)),
      seen_(std::move(seen)),
      summed_(features_.size(), false),
      gauge_(gauge) {
  CheckAndSortValues();
  Enumerate(max_vectors);
}

RewardSpace RewardSpace::SumUnseen(std::vector<std::string> features, std::vector<double> values,
                                   std::vector<bool> seen, Gauge gauge, double max_vectors) {
  return RewardSpace(SumUnseenTag{}, std::move(features), std::move(values), std::move(seen), gauge,
                     max_vectors);
}

RewardSpace::RewardSpace(SumUnseenTag, std::vector<std::string> features,
                         std::vector<double> values, std::vector<bool> seen, Gauge gauge,
                         double max_vectors)
    : features_(std::move(features)),
      values_(std::move(values)),
      seen_(std::move(seen)),
      gauge_(gauge) {
  CheckAndSortValues();
  summed_.resize(features_.size());
  for (std::size_t k = 0; k < features_.size(); ++k) summed_[k] = !seen_[k];
  if (num_seen() == 0)
    throw Error("reward space: summing the unseen features out needs a feature with cells");
  Enumerate(max_vectors);
}

bool RewardSpace::sums_unseen() const {
  return std::find(summed_.begin(), summed_.end(), true) != summed_.end();
}

double RewardSpace::full_size() const {
  const auto u = std::count(summed_.begin(), summed_.end(), true);
  return static_cast<double>(size_) * std::pow(static_cast<double>(values_.size()), u);
}

void RewardSpace::CheckAndSortValues() {
  if (features_.empty()) throw Error("reward space: no features");
  if (seen_.size() != features_.size()) throw Error("reward space: one seen flag per feature");
  if (values_.empty()) throw Error("reward space: W is empty");
  if (values_.size() > 65535) throw Error("reward space: W has more than 65535 values");
  for (double v : values_)
    if (!std::isfinite(v)) throw Error("reward space: W has a non-finite value");
  std::sort(values_.begin(), values_.end());
  if (std::adjacent_find(values_.begin(), values_.end()) != values_.end())
    throw Error("reward space: W has a repeated value");
  if (gauge_ == Gauge::kSeenMax && num_seen() == 0)
    throw Error("reward space: the gauge 'seen-max' needs a feature with cells on the map");
}

int RewardSpace::num_seen() const {
  return static_cast<int>(std::count(seen_.begin(), seen_.end(), true));
}

void RewardSpace::Enumerate(double max_vectors) {
  const double K = static_cast<double>(values_.size());
  const int D = dimension();
  // Gauge kSeenMax: |W|^U (|W|^S - (|W| - 1)^S) vectors (some seen weight at max W). Summed-out
  // features are not enumerated (their digit stays 0).
  const int S = num_seen();
  const int U = static_cast<int>(std::count(summed_.begin(), summed_.end(), true));
  const int E = D - U;  // enumerated features
  const double n = gauge_ == Gauge::kNone
                       ? std::pow(K, E)
                       : std::pow(K, E - S) * (std::pow(K, S) - std::pow(K - 1.0, S));
  if (n > max_vectors && U > 0) {
    std::ostringstream o;
    o.setf(std::ios::fixed);
    o.precision(0);
    o << "reward space too large: the seen block alone has " << n
      << " vectors (|W| = " << values_.size() << ", " << S << " seen features; the " << U
      << " unseen ones are summed out), over the limit of " << max_vectors
      << " (--max-vectors): use fewer values in W, merge seen classes, or raise --max-vectors";
    throw Error(o.str());
  }
  // Whatever max_vectors says, an index must fit (2^40 vectors would need terabytes anyway).
  if (n > max_vectors || n > 1099511627776.0) {
    std::ostringstream o;
    o.setf(std::ios::fixed);
    o.precision(0);
    o << "reward space too large: " << n << " vectors ";
    if (gauge_ == Gauge::kNone)
      o << "(|W|^D = " << values_.size() << "^" << D << ")";
    else
      o << "(|W| = " << values_.size() << ", " << D << " features of which " << S << " seen)";
    o << ", over the limit of " << max_vectors << " (--max-vectors)";
    throw Error(o.str());
  }
  size_ = static_cast<long>(n);
  digits_.reserve(static_cast<std::size_t>(size_) * D);
  const int top = static_cast<int>(values_.size()) - 1;
  std::vector<std::uint16_t> d(D, 0);
  for (;;) {
    bool keep = gauge_ == Gauge::kNone;
    for (int k = 0; k < D && !keep; ++k) keep = seen_[k] && d[k] == top;
    if (keep) digits_.insert(digits_.end(), d.begin(), d.end());
    int k = D - 1;  // increment, the last feature the least significant digit
    while (k >= 0 && (summed_[k] || d[k] == top)) {
      if (!summed_[k]) d[k] = 0;
      --k;
    }
    if (k < 0) break;
    ++d[k];
  }
  if (static_cast<long>(digits_.size() / D) != size_)
    throw Error("reward space: enumeration count mismatch");
}

std::vector<double> RewardSpace::vector(long i) const {
  std::vector<double> w(dimension());
  for (int k = 0; k < dimension(); ++k) w[k] = values_[digit(i, k)];
  return w;
}

std::vector<std::vector<double>> RewardSpace::all() const {
  std::vector<std::vector<double>> out;
  out.reserve(size_);
  for (long i = 0; i < size_; ++i) out.push_back(vector(i));
  return out;
}

}  // namespace rabrl
