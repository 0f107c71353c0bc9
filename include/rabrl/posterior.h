#pragma once
// RABRL (paper Sec. III-B to III-E): the posterior over the discrete reward space, each
// feature's marginal and its normalised Shannon entropy, and the risk-averse weights.
//   log P(w | D) = log P(w) + log P(D | w) - log sum_R P(w) P(D | w)          (Eq. 3, log space)
//   p_i(k)   = sum of P(w | D) over vectors with w_i = W_k                     (Eq. 14)
//   H_i      = -sum_k p_i(k) log2 p_i(k) / log2 |W|                           (Eq. 15, see below)
//   w_i^RA   = min W            if H_i >= 1 - epsilon
//            = E[w_i]           otherwise.
// Eq. 15 as printed divides by log2 |R|; then H could not reach 1 as the paper says it does, and
// its Table I only fits log2 |W|. We divide by log2 |W| (docs/model.md).
#include <functional>
#include <string>
#include <vector>

#include "rabrl/demonstration.h"
#include "rabrl/prior.h"
#include "rabrl/reward_space.h"
#include "rabrl/robot_model.h"

namespace rabrl {

// How P(D | w) is computed.
//   maxent: beta * sum_i log P(xi_i | w)             (the robot model's likelihood; default)
//   paper : beta * sum_i w . mu_w(start_i, goal_i)  (Eq. 8 as printed; it ignores the path
//           between the endpoints, kept to reproduce the paper)
enum class LikelihoodKind { kMaxEnt, kPaper };
const char* LikelihoodKindToString(LikelihoodKind k);
bool StringToLikelihoodKind(const std::string& text, LikelihoodKind* k);

struct PosteriorOptions {
  std::vector<double> values = {-2, -1, 0, 1};  // W, the paper's
  PriorKind prior = PriorKind::kUniform;
  std::vector<double> alpha;  // dirichlet only, one per feature
  LikelihoodKind likelihood = LikelihoodKind::kMaxEnt;
  double beta = 0.3;      // confidence in the demonstrator, [0, 1]
  double epsilon = 0.01;  // risk threshold, [0, 1]
  double max_vectors = 1e6;
  int threads = 0;  // 0 = all cores
  bool Validate(std::string* error) const;
};

struct FeatureUncertainty {
  std::string name;
  std::vector<double> marginal;  // over W (ascending)
  double entropy = 0.0;          // normalised, [0, 1]
  double mean = 0.0;             // E[w_i]
  double selected = 0.0;         // the risk-averse weight
  std::string rule;              // "lowest" or "mean"
};

struct Posterior {
  std::vector<std::string> features;
  std::vector<double> values;  // W ascending
  std::vector<std::vector<double>> vectors;
  std::vector<double> log_prior, log_likelihood, log_posterior, posterior;
  std::vector<FeatureUncertainty> uncertainty;
  std::vector<double> selected, map_vector, mean_vector;
  double seconds_likelihood = 0.0, seconds_total = 0.0;
  long distinct_vectors = 0;  // distinct cost fields actually solved (robot_model.h)
  long solves = 0, sweeps = 0;
  std::string BriefReport() const;
  std::string FullReport() const;
};

// From per-vector log prior and log likelihood (already times beta): normalise, marginalise,
// select. Pure arithmetic, exposed for tests and for other likelihoods.
Posterior PosteriorFromLogTerms(const RewardSpace& space, std::vector<double> log_prior,
                                std::vector<double> log_likelihood, double epsilon);

// The whole computation on a map and demonstrations; features are the model map's, in order.
Posterior ComputePosterior(const RobotModel& model, const std::vector<Demonstration>& demos,
                           const PosteriorOptions& options,
                           const std::function<void(std::size_t, std::size_t)>& progress = {});

// Normalised Shannon entropy of a distribution over n outcomes (exactly 1 when every p is
// equal, exactly 0 for a point mass).
double NormalizedEntropy(const std::vector<double>& p);

}  // namespace rabrl
