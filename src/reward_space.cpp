#include "rabrl/reward_space.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "rabrl/error.h"

namespace rabrl {

RewardSpace::RewardSpace(std::vector<std::string> features, std::vector<double> values,
                         double max_vectors)
    : features_(std::move(features)), values_(std::move(values)) {
  if (features_.empty()) throw Error("reward space: no features");
  if (values_.empty()) throw Error("reward space: W is empty");
  for (double v : values_)
    if (!std::isfinite(v)) throw Error("reward space: W has a non-finite value");
  std::sort(values_.begin(), values_.end());
  if (std::adjacent_find(values_.begin(), values_.end()) != values_.end())
    throw Error("reward space: W has a repeated value");
  const double n = std::pow(static_cast<double>(values_.size()), features_.size());
  if (n > max_vectors) {
    std::ostringstream o;
    o.setf(std::ios::fixed);
    o.precision(0);
    o << "reward space too large: |W|^D = " << values_.size() << "^" << features_.size() << " = "
      << n << " vectors, over the limit of " << max_vectors << " (--max-vectors)";
    throw Error(o.str());
  }
  size_ = static_cast<long>(n);
}

int RewardSpace::digit(long i, int k) const {
  const long base = num_values();
  for (int j = dimension() - 1; j > k; --j) i /= base;
  return static_cast<int>(i % base);
}

std::vector<double> RewardSpace::vector(long i) const {
  std::vector<double> w(dimension());
  for (int k = dimension() - 1; k >= 0; --k) {
    w[k] = values_[i % num_values()];
    i /= num_values();
  }
  return w;
}

std::vector<std::vector<double>> RewardSpace::all() const {
  std::vector<std::vector<double>> out;
  out.reserve(size_);
  for (long i = 0; i < size_; ++i) out.push_back(vector(i));
  return out;
}

}  // namespace rabrl
