#pragma once
// The discrete reward space R = W^D (paper Sec. III-B): every weight takes a value of W.
// Vectors are enumerated like digits: vector i has w_k = W[digit_k(i)], the first feature the
// most significant digit, W sorted ascending. So vector 0 is all-lowest, vector |R|-1 all-highest.
#include <string>
#include <vector>

namespace rabrl {

class RewardSpace {
 public:
  // Throws Error when W is empty, has duplicates or non-finite values, or |W|^D > max_vectors.
  RewardSpace(std::vector<std::string> features, std::vector<double> values,
              double max_vectors = 1e6);
  const std::vector<std::string>& features() const { return features_; }
  const std::vector<double>& values() const { return values_; }  // ascending
  int dimension() const { return static_cast<int>(features_.size()); }
  int num_values() const { return static_cast<int>(values_.size()); }
  long size() const { return size_; }
  // Index into values() of feature k of vector i.
  int digit(long i, int k) const;
  std::vector<double> vector(long i) const;
  std::vector<std::vector<double>> all() const;

 private:
  std::vector<std::string> features_;
  std::vector<double> values_;
  long size_ = 0;
};

}  // namespace rabrl
