#pragma once
// Planning for the path's CVaR under the posterior (BROIL's objective, Brown et al. 2020), with a
// certified gap. A path's cost under vector w_k is C_k(xi) (PathCosts: sum over moves of length
// in cells x the entered cell's cost); its risk is CVaR_a of C(xi) over the posterior p:
//   CVaR_a(xi) = max over q in Q of sum_k q_k C_k(xi),  Q = {0 <= q_k <= p_k / (1 - a), sum q = 1}
// (the dual form of Rockafellar-Uryasev). Minimising it over paths is a zero-sum game between
// the path and q. For any q, L(q) = min over paths of sum_k q_k C_k(xi) is the cheapest path on
// the mixture costmap sum_k q_k c_k, one A*, and a lower bound on every path's CVaR (min max >=
// max min). Fictitious play alternates best responses: the path against the average of the q's
// so far, q against the average of the paths so far. Every path found is a candidate (its CVaR
// exact); every q gives a lower bound. The average of the paths (a randomised path, BROIL's
// stochastic policy) converges to the game's value, which is also BROIL's LP optimum; a single
// path can stay above it (the integrality gap), and the result says by how much at most.
#include <vector>

#include "rabrl/feature_map.h"

namespace rabrl {

struct CvarPlanOptions {
  double alpha = 0.9;       // CVaR level in [0, 1)
  int iterations = 50;      // fictitious-play rounds (one A* each), >= 1
  double tolerance = 1e-9;  // stop when (best CVaR - lower bound) <= tolerance * best CVaR
};

struct CvarPlanResult {
  std::vector<int> cells;    // the path of least CVaR found (grid planner's moves)
  double cvar = 0.0;         // its CVaR_a, exact
  double mean = 0.0;         // its expected cost under the posterior
  double lower_bound = 0.0;  // <= the CVaR of every path (and of every randomised path)
  // The least CVaR of a randomised path found (an average of the paths, or the best one):
  // >= the game's value (BROIL's LP optimum) >= lower_bound.
  double mixed_cvar = 0.0;
  int iterations = 0;
  int distinct_paths = 0;
};

// Throws Error for alpha outside [0, 1), iterations < 1, sizes that disagree, probabilities that
// do not sum to 1, or an endpoint off the map, in an obstacle or unreachable.
CvarPlanResult PlanMinCvar(const FeatureMap& map, const std::vector<std::vector<double>>& vectors,
                           const std::vector<double>& posterior, double base_cost, Cell start,
                           Cell goal, const CvarPlanOptions& options = {});

}  // namespace rabrl
