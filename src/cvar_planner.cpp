#include "rabrl/cvar_planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

#include "rabrl/cost_distribution.h"
#include "rabrl/error.h"
#include "rabrl/planner.h"

namespace rabrl {
namespace {

// q's best response to a cost vector: the weights p_k / (1 - a) on the largest costs until the
// mass is 1 (the last one partial); sum_k q_k c_k is then CVaR_a(c).
std::vector<double> TailWeights(const std::vector<double>& c, const std::vector<double>& p,
                                double alpha) {
  std::vector<std::size_t> order(c.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return c[a] > c[b]; });
  std::vector<double> q(c.size(), 0.0);
  double left = 1.0;
  for (std::size_t k : order) {
    if (left <= 0.0) break;
    q[k] = std::min(left, p[k] / (1.0 - alpha));
    left -= q[k];
  }
  return q;
}

double Dot(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) s += a[k] * b[k];
  return s;
}

}  // namespace

CvarPlanResult PlanMinCvar(const FeatureMap& map, const std::vector<std::vector<double>>& vectors,
                           const std::vector<double>& posterior, double base_cost, Cell start,
                           Cell goal, const CvarPlanOptions& o) {
  if (!(o.alpha >= 0.0 && o.alpha < 1.0))
    throw Error("path CVaR level must be in [0, 1), got " + std::to_string(o.alpha));
  if (o.iterations < 1) throw Error("path CVaR planning needs at least 1 iteration");
  const RiskSpec mean{RiskMeasure::kMean, 0.0}, cvar{RiskMeasure::kCVaR, o.alpha};
  CvarPlanResult out;
  out.cvar = out.mixed_cvar = std::numeric_limits<double>::infinity();
  out.lower_bound = -std::numeric_limits<double>::infinity();
  std::vector<double> q_sum(posterior.size(), 0.0), c_sum(posterior.size(), 0.0);
  std::vector<double> q = posterior;  // round 0: the posterior mean costmap
  std::vector<std::vector<int>> seen;
  for (int t = 0; t < o.iterations; ++t) {
    ++out.iterations;
    // The path's best response to the average q, and the lower bound it certifies.
    const Costmap cm = PosteriorRiskCostmap(map, vectors, q, mean, base_cost);
    const PlanResult plan = PlanPath(cm, start, goal);
    out.lower_bound = std::max(out.lower_bound, PathCost(cm, plan.cells));
    const std::vector<double> c = PathCosts(map, vectors, plan.cells, base_cost);
    const double risk = ApplyRisk(cvar, c, posterior);
    if (std::find(seen.begin(), seen.end(), plan.cells) == seen.end()) seen.push_back(plan.cells);
    if (risk < out.cvar) {
      out.cvar = risk;
      out.cells = plan.cells;
      out.mean = ApplyRisk(mean, c, posterior);
    }
    // q's best response to the average path.
    for (std::size_t k = 0; k < c.size(); ++k) c_sum[k] += c[k];
    std::vector<double> c_avg = c_sum;
    for (double& x : c_avg) x /= t + 1;
    const std::vector<double> qt = TailWeights(c_avg, posterior, o.alpha);
    out.mixed_cvar = std::min(out.mixed_cvar, Dot(qt, c_avg));
    for (std::size_t k = 0; k < qt.size(); ++k) q_sum[k] += qt[k];
    for (std::size_t k = 0; k < q.size(); ++k) q[k] = q_sum[k] / (t + 1);
    if (out.cvar - out.lower_bound <= o.tolerance * out.cvar) break;
  }
  // A single path is a randomised path too.
  out.mixed_cvar = std::min(out.mixed_cvar, out.cvar);
  out.distinct_paths = static_cast<int>(seen.size());
  return out;
}

}  // namespace rabrl
