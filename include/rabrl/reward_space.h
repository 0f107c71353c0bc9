#pragma once
// The discrete reward space (paper Sec. III-B): every weight takes a value of W.
//
// The paper's R = W^D. On a label map (every free cell has exactly one feature) adding a
// constant to every weight changes no cost (docs/model.md, "One gauge"), so W^D holds each
// cost field up to |W| times and its marginals mix "unknown" with "defined only up to a shift".
// The gauge kSeenMax enumerates one representative per shift class instead: the vectors whose
// largest *seen* weight (a feature with cells on the training map) is max W. Unseen features
// range over all of W relative to the seen ones. kNone is the paper's W^D.
//
// Unseen features summed out (RewardSpace::SumUnseen): the features without cells on the training
// map enter no likelihood, so a space may enumerate the seen block only and leave the unseen
// features to exact sums over W^U (unseen_sum.h). Their digit is then 0 and their weight in
// vector() the placeholder min W, which changes no training cost. MakeRewardSpace
// (posterior.h) does so when the whole space is over max_vectors.
//
// Vectors are enumerated like digits: w_k = W[digit_k], the first feature the most significant
// digit, W sorted ascending, skipping the vectors the gauge leaves out. So with kNone vector 0
// is all-lowest and vector |R|-1 all-highest.
#include <cstdint>
#include <string>
#include <vector>

namespace rabrl {

class FeatureMap;

enum class Gauge { kSeenMax, kNone };
const char* GaugeToString(Gauge g);
bool StringToGauge(const std::string& text, Gauge* g);

// Which features have at least one free cell with a non-zero value (the "seen" features).
std::vector<bool> FeaturesWithCells(const FeatureMap& map);
// True when every free cell's features sum to the same value (a label map: 1), i.e. a common
// shift of all weights changes no cost; the gauge kSeenMax needs it.
bool IsShiftInvariant(const FeatureMap& map);

class RewardSpace {
 public:
  // W^D. Throws Error when W is empty, has duplicates or non-finite values, or the space has
  // more than max_vectors vectors.
  RewardSpace(std::vector<std::string> features, std::vector<double> values,
              double max_vectors = 1e6);
  // With a gauge; seen has one flag per feature (kSeenMax needs at least one seen feature).
  RewardSpace(std::vector<std::string> features, std::vector<double> values, std::vector<bool> seen,
              Gauge gauge, double max_vectors = 1e6);
  const std::vector<std::string>& features() const { return features_; }
  const std::vector<double>& values() const { return values_; }  // ascending
  const std::vector<bool>& seen() const { return seen_; }
  // The same space with the unseen features summed out (not enumerated; see above): only the
  // seen block counts against max_vectors, and its size is refused in one line naming it.
  static RewardSpace SumUnseen(std::vector<std::string> features, std::vector<double> values,
                               std::vector<bool> seen, Gauge gauge, double max_vectors = 1e6);
  // Per feature: summed out of the enumeration (an unseen feature of a SumUnseen space).
  const std::vector<bool>& summed() const { return summed_; }
  bool sums_unseen() const;
  // Vectors of the whole space (the enumerated ones times |W| per summed feature), as a double.
  double full_size() const;
  Gauge gauge() const { return gauge_; }
  int num_seen() const;
  int dimension() const { return static_cast<int>(features_.size()); }
  int num_values() const { return static_cast<int>(values_.size()); }
  long size() const { return size_; }
  // Index into values() of feature k of vector i.
  int digit(long i, int k) const { return digits_[static_cast<std::size_t>(i) * dimension() + k]; }
  std::vector<double> vector(long i) const;
  std::vector<std::vector<double>> all() const;

 private:
  void Enumerate(double max_vectors);
  struct SumUnseenTag {};
  RewardSpace(SumUnseenTag, std::vector<std::string> features, std::vector<double> values,
              std::vector<bool> seen, Gauge gauge, double max_vectors);
  void CheckAndSortValues();
  std::vector<std::string> features_;
  std::vector<double> values_;
  std::vector<bool> seen_;
  std::vector<bool> summed_;
  Gauge gauge_ = Gauge::kNone;
  long size_ = 0;
  std::vector<std::uint16_t> digits_;  // size x D
};

}  // namespace rabrl
