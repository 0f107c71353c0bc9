#include "rabrl/soft_value_iteration.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <queue>
#include <sstream>

#include "rabrl/error.h"
#include "rabrl/vector_math.h"

namespace rabrl {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
const double kSqrt2 = std::sqrt(2.0);
}  // namespace

const char* SweepScheduleToString(SweepSchedule s) {
  switch (s) {
    case SweepSchedule::kAlternating: return "alternating";
    case SweepSchedule::kForward: return "forward";
    case SweepSchedule::kJacobi: return "jacobi";
  }
  return "?";
}

bool StringToSweepSchedule(const std::string& text, SweepSchedule* s) {
  for (auto v : {SweepSchedule::kAlternating, SweepSchedule::kForward, SweepSchedule::kJacobi})
    if (text == SweepScheduleToString(v)) {
      *s = v;
      return true;
    }
  return false;
}

bool SolverOptions::Validate(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (!(base_cost > 0.0) || !std::isfinite(base_cost)) return fail("base_cost must be > 0");
  if (!(tolerance > 0.0) || !std::isfinite(tolerance)) return fail("tolerance must be > 0");
  if (max_sweeps < 1) return fail("max_sweeps must be >= 1");
  return true;
}

std::string SolveSummary::BriefReport() const {
  char buf[200];
  std::snprintf(buf, sizeof buf, "soft VI: %s after %d sweeps, error bound %.2e nats",
                converged ? "converged" : "NOT converged", sweeps, error_bound);
  return buf;
}

std::string SolveSummary::FullReport() const {
  std::ostringstream o;
  o << BriefReport() << "\n"
    << "  last residual   " << residual << " nats\n"
    << "  contraction q   " << contraction << "\n"
    << "  rebases         " << rebases << "\n"
    << "  row-sum bound   " << row_sum_bound << (row_sum_bound < 1 ? " (< 1: convergence guaranteed)" : " (>= 1: convergence not guaranteed a priori)") << "\n";
  return o.str();
}

std::string FormatWeights(const std::vector<std::string>& names, const std::vector<double>& w) {
  std::ostringstream o;
  o << "(";
  for (std::size_t k = 0; k < w.size(); ++k) {
    if (k) o << ", ";
    if (k < names.size()) o << names[k];
    else o << 'w' << k;
    o << '=' << w[k];
  }
  o << ")";
  return o.str();
}

std::shared_ptr<const GoalOrder> MakeGoalOrder(const MotionGraph& g, int goal_node) {
  if (goal_node < 0 || goal_node >= g.num_nodes()) throw Error("goal is not a free cell");
  auto order = std::make_shared<GoalOrder>();
  order->goal_node = goal_node;
  // Dijkstra with unit move lengths (1, sqrt 2): the geometric distance from the goal.
  std::vector<double> dist(g.num_nodes(), kInf);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  dist[goal_node] = 0.0;
  open.push({0.0, goal_node});
  order->pos_of_node.assign(g.num_nodes(), -1);
  while (!open.empty()) {
    const auto [d, n] = open.top();
    open.pop();
    if (d > dist[n] || order->pos_of_node[n] >= 0) continue;
    order->pos_of_node[n] = order->size();
    order->node_of_pos.push_back(n);
    for (int e = g.offsets[n]; e < g.offsets[n + 1]; ++e) {
      const int t = g.targets[e];
      const double nd = d + (g.diagonal[e] ? kSqrt2 : 1.0);
      if (nd < dist[t]) {
        dist[t] = nd;
        open.push({nd, t});
      }
    }
  }
  const int n = order->size();
  order->offsets.reserve(n + 1);
  order->offsets.push_back(0);
  for (int p = 0; p < n; ++p) {
    const int node = order->node_of_pos[p];
    for (int e = g.offsets[node]; e < g.offsets[node + 1]; ++e) {
      order->targets.push_back(order->pos_of_node[g.targets[e]]);
      order->diagonal.push_back(g.diagonal[e]);
    }
    order->offsets.push_back(static_cast<int>(order->targets.size()));
  }
  order->reverse.assign(order->targets.size(), -1);
  for (int p = 0; p < n; ++p)
    for (int e = order->offsets[p]; e < order->offsets[p + 1]; ++e) {
      const int t = order->targets[e];
      for (int f = order->offsets[t]; f < order->offsets[t + 1]; ++f)
        if (order->targets[f] == p) order->reverse[e] = f;
    }
  return order;
}

double SoftValues::value(int pos) const { return reference[pos] - std::log(scale[pos]); }

double SoftValues::ValueAtNode(int node) const {
  const int p = order->pos_of_node[node];
  return p < 0 ? kInf : value(p);
}

SoftValueSolver::SoftValueSolver(const MotionGraph& graph, SolverOptions options)
    : graph_(graph), options_(options) {
  std::string err;
  if (!options_.Validate(&err)) throw Error("solver options: " + err);
}

double SoftValueSolver::Kappa(const std::vector<double>& r) const {
  double m = -kInf;
  for (double v : r) m = std::max(m, v);
  return m + options_.base_cost;
}

void SoftValueSolver::Solve(const std::shared_ptr<const GoalOrder>& order_ptr,
                            const std::vector<double>& weights, SoftValues* out) const {
  const GoalOrder& o = *order_ptr;
  const int n = o.size();
  const int m = static_cast<int>(o.targets.size());
  const std::vector<double> r_node = graph_.Rewards(weights);
  out->order = order_ptr;
  out->weights = weights;
  out->kappa = Kappa(r_node);
  out->summary = SolveSummary{};
  SolveSummary& sum = out->summary;
  const double b = options_.base_cost;
  sum.row_sum_bound = 4.0 * std::exp(-b) + 4.0 * std::exp(-kSqrt2 * b);

  // Cost of entering each position per unit length: kappa - r >= b.
  std::vector<double> unit_cost(n);
  for (int p = 0; p < n; ++p) unit_cost[p] = out->kappa - r_node[o.node_of_pos[p]];

  // V0: one forward pass of the soft Bellman equation restricted to earlier neighbours, i.e.
  // the soft value over paths that approach the goal monotonically in the order. It bounds V
  // from above (fewer paths) and already carries most of the path entropy, so the sweeps start
  // close to the fixed point. Every position > 0 has an earlier neighbour (its Dijkstra parent).
  auto& v0 = out->reference;
  v0.assign(n, 0.0);
  double x[8];
  for (int p = 1; p < n; ++p) {
    double best = kInf;
    int k = 0;
    for (int e = o.offsets[p]; e < o.offsets[p + 1]; ++e) {
      const int t = o.targets[e];
      if (t < p) {
        x[k] = (o.diagonal[e] ? kSqrt2 : 1.0) * unit_cost[t] + v0[t];
        best = std::min(best, x[k++]);
      }
    }
    double z = 0.0;
    for (int j = 0; j < k; ++j) z += std::exp(best - x[j]);
    v0[p] = best - std::log(z);
  }
  auto& g = out->edge_weight;
  g.resize(m);
  auto compute_g = [&] {
    for (int e = o.offsets[0]; e < o.offsets[1]; ++e) g[e] = -1e300;  // goal absorbs
    for (int p = 1; p < n; ++p)
      for (int e = o.offsets[p]; e < o.offsets[p + 1]; ++e) {
        const int t = o.targets[e];
        g[e] = v0[p] - (o.diagonal[e] ? kSqrt2 : 1.0) * unit_cost[t] - v0[t];
      }
    ExpArray(g.data(), g.data(), g.size());
  };
  compute_g();

  auto& u = out->scale;
  u.assign(n, 1.0);
  std::vector<double> u_next;
  if (options_.schedule == SweepSchedule::kJacobi) u_next.assign(n, 1.0);
  double r1 = kInf, r2 = kInf;  // residuals of the previous two sweeps
  int stalled = 0;
  for (int sweep = 1; sweep <= options_.max_sweeps; ++sweep) {
    double res = 0.0, umax = 1.0;
    bool finite = true;
    auto update = [&](int p, const std::vector<double>& src, std::vector<double>& dst) {
      double s = 0.0;
      for (int e = o.offsets[p]; e < o.offsets[p + 1]; ++e) s += g[e] * src[o.targets[e]];
      finite &= std::isfinite(s) && s > 0.0;
      const double d = (s - dst[p]) / dst[p];
      // |log(1 + d)| <= d for d >= 0 and <= -d / (1 + d) for d < 0.
      res = std::max(res, d >= 0 ? d : -d / (1.0 + d));
      umax = std::max(umax, s);
      dst[p] = s;
    };
    if (options_.schedule == SweepSchedule::kJacobi) {
      u_next[0] = 1.0;
      for (int p = 1; p < n; ++p) {
        u_next[p] = u[p];
        update(p, u, u_next);
      }
      u.swap(u_next);
    } else if (options_.schedule == SweepSchedule::kForward || sweep % 2 == 1) {
      for (int p = 1; p < n; ++p) update(p, u, u);
    } else {
      for (int p = n - 1; p >= 1; --p) update(p, u, u);
    }
    sum.sweeps = sweep;
    sum.residual = res;
    if (!finite || !std::isfinite(res) || !std::isfinite(umax))
      throw Error("soft value iteration diverged for w = " +
                  FormatWeights(graph_.feature_names, weights) + " with base cost " +
                  std::to_string(b) + ": the partition function is infinite (raise --base-cost)");
    if (res == 0.0) {
      sum.converged = true;
      sum.error_bound = 0.0;
      break;
    }
    if (sweep >= 3) {
      const double q = std::sqrt(res / r2);
      sum.contraction = q;
      // Trust the geometric estimate only once the updates are small (linear regime).
      if (q < 1.0 && res < 1e-3) {
        sum.error_bound = res * q / (1.0 - q);
        if (sum.error_bound <= options_.tolerance) {
          sum.converged = true;
          break;
        }
      }
      stalled = (q >= 0.9999) ? stalled + 1 : 0;
      if (stalled >= 30 && res > 1e-3)
        throw Error("soft value iteration diverged for w = " +
                    FormatWeights(graph_.feature_names, weights) + " with base cost " +
                    std::to_string(b) + " (residual " + std::to_string(res) +
                    " nats not shrinking after " + std::to_string(sweep) +
                    " sweeps: the partition function is infinite; raise --base-cost)");
    }
    r2 = r1;
    r1 = res;
    if (umax > 1e150) {  // re-base: V0 <- V0 - log u, u <- 1
      for (int p = 1; p < n; ++p) v0[p] -= std::log(u[p]);
      std::fill(u.begin(), u.end(), 1.0);
      if (!u_next.empty()) std::fill(u_next.begin(), u_next.end(), 1.0);
      compute_g();
      ++sum.rebases;
    }
  }
  if (!sum.converged)
    throw Error("soft value iteration did not converge for w = " +
                FormatWeights(graph_.feature_names, weights) + " in " +
                std::to_string(options_.max_sweeps) + " sweeps (residual " +
                std::to_string(sum.residual) + " nats); raise --base-cost");
  auto& norm = out->policy_norm;
  norm.assign(n, 1.0);
  for (int p = 1; p < n; ++p) {
    double z = 0.0;
    for (int e = o.offsets[p]; e < o.offsets[p + 1]; ++e) z += g[e] * u[o.targets[e]];
    norm[p] = z;
  }
}

}  // namespace rabrl
