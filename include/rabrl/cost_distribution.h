#pragma once
// Costmaps from the whole posterior (beyond the paper's epsilon rule): under the posterior every
// cell's cost is a random variable, C(s) = r_max(w) - w . phi(s) + b over the reward vectors w
// with their posterior probabilities (exact: the enumerated table of posterior.csv). A risk
// measure turns each cell's distribution into one cost:
//   mean        E[C]
//   var:a       VaR_a, the a-quantile: the least c with P(C <= c) >= a
//   cvar:a      CVaR_a = (1 / (1 - a)) int_a^1 VaR_u du, the mean of the worst (1 - a) tail
//               (Rockafellar-Uryasev; exact for a discrete distribution, a in [0, 1))
//   mean-std:k  E[C] + k sd(C)
//   worst       the largest cost over vectors of non-zero posterior
// r_max(w) is over the free cells of the map being costed, as in MakeCostmap. Cells with equal
// feature rows share their distribution (computed once per distinct row).
#include <string>
#include <vector>

#include "rabrl/costmap.h"
#include "rabrl/feature_map.h"

namespace rabrl {

enum class RiskMeasure { kMean, kVaR, kCVaR, kMeanStd, kWorst };
struct RiskSpec {
  RiskMeasure measure = RiskMeasure::kMean;
  double level = 0.0;  // a for var and cvar, k for mean-std
};
// Parses "mean", "var:0.95", "cvar:0.9", "mean-std:1", "worst"; false (and *error) otherwise.
bool ParseRiskSpec(const std::string& text, RiskSpec* spec, std::string* error);

// One cell's cost distribution reduced by the measure: costs[i] with probabilities p[i] (summing
// to 1 within 1e-9; zero-probability entries ignored).
double ApplyRisk(const RiskSpec& spec, std::vector<double> costs, std::vector<double> p);

// The costmap of `map` under the posterior over `vectors` (one weight per map feature each) with
// probabilities `posterior`. Throws Error for sizes that disagree or probabilities that do not
// sum to 1.
// C_w(xi) of a cell path for every vector (the model's path cost, as PathCost on that vector's
// costmap: sum over moves of length in cells x the entered cell's cost), for its distribution
// under the posterior (`rabrl evaluate --model`).
std::vector<double> PathCosts(const FeatureMap& map,
                              const std::vector<std::vector<double>>& vectors,
                              const std::vector<int>& cells, double base_cost);

Costmap PosteriorRiskCostmap(const FeatureMap& map, const std::vector<std::vector<double>>& vectors,
                             const std::vector<double>& posterior, const RiskSpec& spec,
                             double base_cost);

// ---- uncertainty maps (`rabrl uncertainty`) ----
// Per cell the posterior standard deviation of its cost, sd(C(s)) = sqrt(E[C^2] - E[C]^2) over
// the vectors (computed about the mean, exact to rounding); obstacles +inf. Same arguments and
// errors as PosteriorRiskCostmap.
Costmap PosteriorCostStd(const FeatureMap& map, const std::vector<std::vector<double>>& vectors,
                         const std::vector<double>& posterior, double base_cost);
// Per cell the normalized entropy of its feature weights: sum_f phi_f(s) H(w_f) / sum_f phi_f(s)
// with H(w_f) in [0, 1] the feature's normalized marginal entropy (model.json); on a label map
// the entropy of the cell's class. 0 on a free cell without features, +inf on obstacles.
// `entropy` has one entry per map feature.
Costmap CellEntropyMap(const FeatureMap& map, const std::vector<double>& entropy);

}  // namespace rabrl
