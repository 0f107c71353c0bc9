#pragma once
// Welch's two-sample t-test (two-tailed), p-values from Boost.Math's Student t distribution.
#include <string>
#include <vector>

namespace rabrl {

struct WelchResult {
  double mean_a = 0, mean_b = 0, var_a = 0, var_b = 0;
  double t = 0, df = 0, p = 1;
  bool defined = true;  // false when both samples have zero variance
  std::string note;
};

// Needs at least two values per sample. With zero variance on both sides the test is undefined:
// p is 1 when the means are equal and 0 otherwise, and `note` says so.
WelchResult WelchTTest(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace rabrl
