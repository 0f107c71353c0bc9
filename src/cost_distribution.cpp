#include "rabrl/cost_distribution.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <map>
#include <numeric>

#include "rabrl/demonstration.h"
#include "rabrl/error.h"

namespace rabrl {

bool ParseRiskSpec(const std::string& text, RiskSpec* spec, std::string* error) {
  auto level = [&](const std::string& prefix, RiskMeasure m, bool unit) {
    if (text.rfind(prefix, 0) != 0) return false;
    const std::string v = text.substr(prefix.size());
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    if (v.empty() || *end != '\0' || !std::isfinite(x) || (unit && !(x >= 0.0 && x < 1.0)) ||
        (!unit && x < 0.0))
      return false;
    *spec = {m, x};
    return true;
  };
  if (text == "mean") {
    *spec = {RiskMeasure::kMean, 0.0};
    return true;
  }
  if (text == "worst") {
    *spec = {RiskMeasure::kWorst, 0.0};
    return true;
  }
  if (level("cvar:", RiskMeasure::kCVaR, true) || level("var:", RiskMeasure::kVaR, true) ||
      level("mean-std:", RiskMeasure::kMeanStd, false))
    return true;
  if (error)
    *error = "expected mean, var:A, cvar:A (A in [0, 1)), mean-std:K (K >= 0) or worst, got '" +
             text + "'";
  return false;
}

double ApplyRisk(const RiskSpec& spec, std::vector<double> costs, std::vector<double> p) {
  // Sorted by cost, zero-probability entries dropped.
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < costs.size(); ++i)
    if (p[i] > 0.0) order.push_back(i);
  if (order.empty()) throw Error("risk: no cost with a non-zero probability");
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return costs[a] != costs[b] ? costs[a] < costs[b] : a < b;
  });
  double mean = 0.0, total = 0.0;
  for (std::size_t i : order) {
    mean += p[i] * costs[i];
    total += p[i];
  }
  mean /= total;
  switch (spec.measure) {
    case RiskMeasure::kMean:
      return mean;
    case RiskMeasure::kWorst:
      return costs[order.back()];
    case RiskMeasure::kMeanStd: {
      double var = 0.0;
      for (std::size_t i : order) var += p[i] / total * (costs[i] - mean) * (costs[i] - mean);
      return mean + spec.level * std::sqrt(var);
    }
    case RiskMeasure::kVaR: {
      double cdf = 0.0;
      for (std::size_t i : order) {
        cdf += p[i] / total;
        if (cdf >= spec.level - 1e-15) return costs[i];
      }
      return costs[order.back()];
    }
    case RiskMeasure::kCVaR: {
      // (1 / (1 - a)) times the mass-weighted costs above the a-quantile: each atom contributes
      // the part of its mass that lies in (a, 1].
      const double a = spec.level;
      double cdf = 0.0, tail = 0.0;
      for (std::size_t i : order) {
        const double q = p[i] / total;
        const double above = std::min(q, std::max(0.0, cdf + q - a));
        tail += above * costs[i];
        cdf += q;
      }
      return tail / (1.0 - a);
    }
  }
  return mean;
}

namespace {
// The map's free cells grouped by feature row: costs under a vector depend on the row only.
using FeatureRows = std::map<std::vector<float>, std::vector<int>>;
FeatureRows FreeRows(const FeatureMap& map) {
  FeatureRows rows;
  std::vector<float> row(map.num_features());
  for (int i = 0; i < map.num_cells(); ++i) {
    if (map.is_obstacle(i)) continue;
    for (int k = 0; k < map.num_features(); ++k) row[k] = map.feature(k, i);
    rows[row].push_back(i);
  }
  if (rows.empty()) throw Error("the map has no free cell");
  return rows;
}

double Reward(const std::vector<double>& w, const std::vector<float>& row) {
  double x = 0.0;
  for (std::size_t k = 0; k < row.size(); ++k) x += w[k] * row[k];
  return x;
}

// Per vector, r_max over the map's free cells (a maximum over the distinct rows).
std::vector<double> MaxRewards(const FeatureRows& rows,
                               const std::vector<std::vector<double>>& vectors, int D) {
  std::vector<double> r_max(vectors.size(), -INFINITY);
  for (std::size_t v = 0; v < vectors.size(); ++v) {
    if (static_cast<int>(vectors[v].size()) != D)
      throw Error("risk costmap: a vector has " + std::to_string(vectors[v].size()) +
                  " weights for " + std::to_string(D) + " features");
    for (const auto& [r, cells] : rows) r_max[v] = std::max(r_max[v], Reward(vectors[v], r));
  }
  return r_max;
}
}  // namespace

namespace {

// A costmap whose every free cell holds `reduce` of its cost distribution under the posterior.
Costmap PosteriorCellMap(const FeatureMap& map, const std::vector<std::vector<double>>& vectors,
                         const std::vector<double>& posterior, double base_cost,
                         const std::function<double(const std::vector<double>&)>& reduce) {
  if (vectors.size() != posterior.size() || vectors.empty())
    throw Error("risk costmap: one posterior probability per vector expected");
  const double sum = std::accumulate(posterior.begin(), posterior.end(), 0.0);
  if (!(std::abs(sum - 1.0) <= 1e-9))
    throw Error("risk costmap: the posterior sums to " + std::to_string(sum) + ", not 1");
  const FeatureRows rows = FreeRows(map);
  const std::vector<double> r_max = MaxRewards(rows, vectors, map.num_features());
  Costmap cm{map.width(), map.height(), map.resolution(), map.origin(), {}, base_cost, 0.0};
  cm.cost.assign(map.num_cells(), Costmap::kLethal);
  std::vector<double> costs(vectors.size());
  for (const auto& [r, cells] : rows) {
    for (std::size_t v = 0; v < vectors.size(); ++v)
      costs[v] = r_max[v] - Reward(vectors[v], r) + base_cost;
    const double c = reduce(costs);
    for (int i : cells) cm.cost[i] = c;
  }
  return cm;
}

}  // namespace

Costmap PosteriorRiskCostmap(const FeatureMap& map, const std::vector<std::vector<double>>& vectors,
                             const std::vector<double>& posterior, const RiskSpec& spec,
                             double base_cost) {
  return PosteriorCellMap(map, vectors, posterior, base_cost, [&](const std::vector<double>& c) {
    return ApplyRisk(spec, c, posterior);
  });
}

Costmap PosteriorCostStd(const FeatureMap& map, const std::vector<std::vector<double>>& vectors,
                         const std::vector<double>& posterior, double base_cost) {
  return PosteriorCellMap(map, vectors, posterior, base_cost, [&](const std::vector<double>& c) {
    double mean = 0.0;
    for (std::size_t v = 0; v < c.size(); ++v) mean += posterior[v] * c[v];
    double var = 0.0;  // about the mean: no cancellation of E[C^2] - E[C]^2
    for (std::size_t v = 0; v < c.size(); ++v) var += posterior[v] * (c[v] - mean) * (c[v] - mean);
    return std::sqrt(var);
  });
}

Costmap CellEntropyMap(const FeatureMap& map, const std::vector<double>& entropy) {
  if (static_cast<int>(entropy.size()) != map.num_features())
    throw Error("entropy map: one entropy per map feature expected");
  for (double h : entropy)
    if (!(h >= 0.0 && h <= 1.0 + 1e-12))
      throw Error("entropy map: a normalized entropy is not in [0, 1]");
  Costmap cm{map.width(), map.height(), map.resolution(), map.origin(), {}, 0.0, 0.0};
  cm.cost.assign(map.num_cells(), Costmap::kLethal);
  for (int i = 0; i < map.num_cells(); ++i) {
    if (map.is_obstacle(i)) continue;
    double num = 0.0, den = 0.0;
    for (int f = 0; f < map.num_features(); ++f) {
      num += map.feature(f, i) * entropy[f];
      den += map.feature(f, i);
    }
    cm.cost[i] = den > 0.0 ? num / den : 0.0;
  }
  return cm;
}

std::vector<double> PathCosts(const FeatureMap& map,
                              const std::vector<std::vector<double>>& vectors,
                              const std::vector<int>& cells, double base_cost) {
  // r_max per vector once, then the path's cells only (not a whole costmap per vector).
  const std::vector<double> r_max = MaxRewards(FreeRows(map), vectors, map.num_features());
  const int D = map.num_features();
  std::vector<float> row(D);
  std::vector<double> out(vectors.size(), 0.0);
  for (std::size_t k = 1; k < cells.size(); ++k) {
    const double len = StepLength(map.cell(cells[k - 1]), map.cell(cells[k]));
    for (int f = 0; f < D; ++f) row[f] = map.feature(f, cells[k]);
    for (std::size_t v = 0; v < vectors.size(); ++v)
      out[v] += len * (r_max[v] - Reward(vectors[v], row) + base_cost);
  }
  return out;
}

}  // namespace rabrl
