#pragma once
// RABRL (paper Sec. III-B to III-E): the posterior over the discrete reward space (one vector
// per shift class under the gauge, reward_space.h), each feature's marginal and its normalised
// Shannon entropy, and the risk-averse weights.
//   log P(w | D) = log P(w) + log P(D | w) - log sum_R P(w) P(D | w)          (Eq. 3, log space)
//   P(D | w)     = E_tau[ prod_i P(xi_i | w, tau)^beta ], tau log-uniform    (rationality.h)
//   p_i(k)   = sum of P(w | D) over vectors with w_i = W_k                     (Eq. 14)
//   H_i      = -sum_k p_i(k) log2 p_i(k) / log2 |W|                           (Eq. 15, see below)
//   w_i^RA   = min W            if H_i >= 1 - epsilon
//            = E[w_i]           otherwise.
// Eq. 15 as printed divides by log2 |R|; then H could not reach 1 as the paper says it does, and
// its Table I only fits log2 |W|. We divide by log2 |W| (docs/model.md).
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "rabrl/demonstration.h"
#include "rabrl/prior.h"
#include "rabrl/rationality.h"
#include "rabrl/reward_space.h"
#include "rabrl/robot_model.h"
#include "rabrl/unseen_sum.h"

namespace rabrl {

// How P(D | w) is computed.
//   maxent: beta * sum_i log P(xi_i | w, tau), tau marginalised (the robot model's; default)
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
  double beta = 0.3;      // confidence in the demonstrator, [0, 1] (tempers the likelihood)
  double epsilon = 0.01;  // risk threshold, [0, 1]
  // The gauge (reward_space.h); unset = seen-max on a label map, none where a common shift of
  // the weights changes costs (feature layers that do not sum to a constant).
  std::optional<Gauge> gauge;
  // The demonstrator's rationality tau (rationality.h): log-uniform on [1, 64] and
  // marginalised by default. The paper likelihood has no tau (it is fixed at 1 there).
  RationalityOptions rationality;
  double max_vectors = 1e6;
  int threads = 0;  // 0 = all cores (per rank when sharded)
  // The likelihood's solves split over processes (shards.h; not owned): every rank calls
  // ComputePosterior with the same arguments and gets the same bits. Null: this process alone.
  const Shards* shards = nullptr;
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
  std::vector<bool> seen;      // features with cells on the training map
  Gauge gauge = Gauge::kNone;  // of the space the vectors come from
  std::vector<double> values;  // W ascending
  // Per feature: summed out of the table below (an unseen feature of a space over max_vectors,
  // RewardSpace::SumUnseen): vectors then holds the seen block, its summed weights are
  // placeholders (min W), and log_prior is the seen block's prior. Marginals, entropies, the
  // selected, mean and MAP vectors are over every feature, exact either way.
  std::vector<bool> summed;
  std::vector<std::vector<double>> vectors;
  // log_likelihood: tau-marginalised, beta applied; NaN for vectors no prior in use admits
  // (never solved). log_prior -inf there.
  std::vector<double> log_prior, log_likelihood, log_posterior, posterior;
  std::vector<FeatureUncertainty> uncertainty;
  std::vector<double> selected, map_vector, mean_vector;
  TauPosterior tau;
  double seconds_likelihood = 0.0, seconds_total = 0.0;
  long distinct_vectors = 0;  // likelihood classes (distinct training cost fields)
  long solves = 0, sweeps = 0;
  long corridor_solves = 0;  // of the solves, those swept in their own corridor
  double map_sweeps = 0;  // the sweeps' work in sweeps of the whole map (a corridor's: its share)
  long tau_evaluations = 0;        // (class, tau node) pairs solved
  long pruned_classes = 0;         // classes whose likelihood bounds proved negligible
  long never_solved_classes = 0;   // of those, bounded away before any solve (never solved)
  int quadrature_levels = 0;       // refinements of the tau nodes
  double quadrature_change = 0.0;  // the last refinement's largest marginal change
  std::string BriefReport() const;
  std::string FullReport() const;
};

// From per-vector log prior and log likelihood (already times beta): normalise, marginalise,
// select. Pure arithmetic, exposed for tests and for other likelihoods. A vector of zero prior
// may have a NaN likelihood (not computed). A space that sums unseen features out needs its
// prior's UnseenSum (their marginals and the MAP vector come from it); others ignore it.
Posterior PosteriorFromLogTerms(const RewardSpace& space, std::vector<double> log_prior,
                                std::vector<double> log_likelihood, double epsilon,
                                const UnseenSum* unseen = nullptr);

// The likelihood of every vector of a space, tau marginalised (rationality.h), for one or more
// priors at once (they share it; the tau quadrature is refined until no marginal of any of
// them changes by more than the tolerance).
//
// Vectors with equal training cost fields (equal up to a shift, or differing only in unseen
// features) form one likelihood class, solved once per tau node. Nodes: `initial_nodes`
// equally spaced in ln tau over the prior's range, then midpoints where a class still carries
// more than 1e-6 of its tau-averaged likelihood, level by level, until a level changes no
// marginal (and no tau median by 1e-3 relative) by more than `marginal_tolerance`. A class
// whose concavity upper bound plus log prior is `prune_margin` nats below the best class's
// lower bound under every prior is not refined (its mass is below e^-30 of the best's).
// A space that sums unseen features out needs each prior's UnseenSum in `unseen` (one per
// prior, in order): the refinement test covers the summed features' marginals too.
struct LikelihoodTable {
  std::vector<double> log_likelihood;  // per vector; NaN where every prior is zero
  std::vector<long> class_of;          // per vector; -1 where every prior is zero
  std::vector<TauCurve> curves;        // per class: beta sum_i log P(xi_i | w, tau) over ln tau
  double tau_min = 1, tau_max = 1;
  long solves = 0, sweeps = 0, evaluations = 0, pruned = 0, corridor_solves = 0;
  double map_sweeps = 0;  // positions swept / the map's free cells
  long never_solved = 0;  // classes bounded away before any solve (counted in pruned too)
  int levels = 0;
  double change = 0.0;
};
LikelihoodTable ComputeLikelihoodTable(
    const RobotModel& model, const RewardSpace& space, const std::vector<Demonstration>& demos,
    const PosteriorOptions& options, const std::vector<std::vector<double>>& log_priors,
    const std::function<void(std::size_t, std::size_t)>& progress = {},
    const std::vector<const UnseenSum*>& unseen = {});
// The posterior of one prior from a table (tau's posterior included).
Posterior PosteriorFromTable(const RewardSpace& space, const std::vector<double>& log_prior,
                             const LikelihoodTable& table, double epsilon,
                             const UnseenSum* unseen = nullptr);

// The reward space ComputePosterior uses: W over the map's features, with the options' gauge
// (or the automatic one) and the map's seen features; the whole space when it has at most
// max_vectors vectors, else the seen block with the unseen features summed out (refused when
// the seen block alone is over max_vectors).
RewardSpace MakeRewardSpace(const FeatureMap& map, const PosteriorOptions& options);

// The whole computation on a map and demonstrations; features are the model map's, in order.
Posterior ComputePosterior(const RobotModel& model, const std::vector<Demonstration>& demos,
                           const PosteriorOptions& options,
                           const std::function<void(std::size_t, std::size_t)>& progress = {});

// Normalised Shannon entropy of a distribution over n outcomes (exactly 1 when every p is
// equal, exactly 0 for a point mass).
double NormalizedEntropy(const std::vector<double>& p);

}  // namespace rabrl
