#include "rabrl/robot_model.h"

#include <omp.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>

#include "fork_join.h"
#include "rabrl/error.h"

namespace rabrl {
namespace {
const double kSqrt2 = std::sqrt(2.0);  // diagonal edges of the GoalOrder

std::string CellText(const FeatureMap& map, int cell) { return CellName(map, map.cell(cell)); }
}  // namespace

RobotModel::RobotModel(const FeatureMap& map, SolverOptions options)
    : map_(map), graph_(MotionGraph::Build(map)), solver_(graph_, options) {
  if (graph_.num_nodes() == 0) throw Error("the map has no free cell");
}

int RobotModel::node(int cell) const {
  if (cell < 0 || cell >= map_.num_cells()) throw Error("cell index out of range");
  const int n = graph_.node_of_cell[cell];
  if (n < 0) throw Error("cell " + CellText(map_, cell) + " is an obstacle");
  return n;
}

std::shared_ptr<const GoalOrder> RobotModel::Order(int goal_cell) const {
  const int g = node(goal_cell);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = orders_.find(g);
    if (it != orders_.end()) return it->second;
  }
  auto order = MakeGoalOrder(graph_, g);
  std::lock_guard<std::mutex> lock(mutex_);
  return orders_.emplace(g, std::move(order)).first->second;
}

SoftValues RobotModel::Solve(const std::vector<double>& w, int goal_cell) const {
  SoftValues v;
  solver_.Solve(Order(goal_cell), w, &v);
  return v;
}

namespace {
// The inflow of every position p > 0 in 8 slots (a cell has at most 8 moves): slot k holds a
// neighbour t and pi(t -> p), 0 where the slot is empty (its t is then the goal, whose D is 0)
// or t is the goal (which absorbs). Why a fixed width: a variable-length loop over the moves,
// with its mispredicted exits, took 16.4-18.4 ns per cell and sweep at 256^2, the fixed 8
// slots with a tree sum and table masks 9.8-12.9 ns (docs/benchmarks.md).
// Slots are in the order of t, so the first `earlier[p]` have t < p. `reach[p]` is the
// highest position next to any position up to p: with D = 0 above position h, a backward sweep
// can make D non-zero only below reach[h - 1] + 1 (the flow climbs at most one move per
// backward sweep), so it sweeps no further. The cells above would compute exactly 0.
struct InflowTable {
  static constexpr int kSlots = 8;
  std::vector<int> neighbour;
  std::vector<double> probability;
  std::vector<std::uint8_t> earlier;
  std::vector<int> reach;
};

InflowTable MakeInflowTable(const SoftValues& sv, ForkJoin& pool) {
  const GoalOrder& o = *sv.order;
  const int n = o.size();
  InflowTable in;
  in.neighbour.assign(static_cast<std::size_t>(n) * InflowTable::kSlots, 0);
  in.probability.assign(static_cast<std::size_t>(n) * InflowTable::kSlots, 0.0);
  in.earlier.assign(n, 0);
  in.reach.assign(n, 0);
  // Position by position (independent: split over the pool's threads).
  pool.ParallelFor(1, n, [&](int p) {
    const std::size_t at = static_cast<std::size_t>(p) * InflowTable::kSlots;
    for (int e = o.offsets[p], k = 0; e < o.offsets[p + 1]; ++e, ++k) {
      const int t = o.targets[e];
      in.reach[p] = std::max(in.reach[p], t);
      if (t == 0) continue;  // the goal absorbs: probability 0
      in.neighbour[at + k] = t;
      in.probability[at + k] = sv.policy(t, o.reverse[e]);
    }
    in.earlier[p] = static_cast<std::uint8_t>(o.first_later[p] - o.offsets[p]);
  });
  for (int p = 1; p < n; ++p) in.reach[p] = std::max(in.reach[p], in.reach[p - 1]);
  return in;
}

double SlotSum(const double* v) {
  return ((v[0] + v[1]) + (v[2] + v[3])) + ((v[4] + v[5]) + (v[6] + v[7]));
}

// One sweep of positions [lo, hi) of the flow, in a range that owns positions [own_lo,
// own_hi): a neighbour outside it is read as it was at the start of the sweep, from d + n
// (SolverOptions::ranges; with one range every position is owned). The largest |change| and
// D into res, dmax. With SolverOptions::adaptive_relaxation the flow gets the value sweep's
// over-relaxation (its math at SweepRange in soft_value_iteration.cpp: x is the share of the
// cell's sum from cells not yet updated in this sweep: earlier ones in the range, and those of
// other ranges), and every sweep runs backward, the way the flow runs (toward the goal, toward
// lower positions). Without it (scale 0), plain Gauss-Seidel. Branch-free, cells whose D is
// still 0 included: branches mispredict along the wavefront.
struct FlowRange {
  int lo, hi, own_lo, own_hi;
};

void SweepFlow(const InflowTable& in, int n, FlowRange r, int start, bool backward, double scale,
               double* d, double* res, double* dmax) {
  double rmax = 0.0, m = 0.0;
  const auto own_lo = static_cast<unsigned>(r.own_lo);
  const auto own_size = static_cast<unsigned>(r.own_hi - r.own_lo);
  auto update = [&](int p) {
    const std::size_t at = static_cast<std::size_t>(p) * InflowTable::kSlots;
    const int earlier = in.earlier[p];
    double v[InflowTable::kSlots], not_updated[InflowTable::kSlots];
    for (int k = 0; k < InflowTable::kSlots; ++k) {
      const int t = in.neighbour[at + k];
      const bool other = static_cast<unsigned>(t) - own_lo >= own_size;
      v[k] = d[t + (other ? n : 0)] * in.probability[at + k];
      not_updated[k] = (k < earlier || other) ? v[k] : 0.0;  // read only where scale > 0
    }
    double s = (p == start ? 1.0 : 0.0) + SlotSum(v);
    const double old = d[p];
    // x is huge where old is 0 (or below 1e-300), which gives f = 0: no relaxation there.
    const double x = SlotSum(not_updated) / std::max(old, 1e-300);
    const double f = scale * std::max(0.0, std::min(x * (1 + x * (1 + x)), 0.75 * (1 - x)));
    s = std::max(0.5 * s, s + f * (s - old));
    rmax = std::max(rmax, std::abs(s - old));
    m = std::max(m, s);
    d[p] = s;
  };
  if (backward)
    for (int p = r.hi - 1; p >= r.lo; --p) update(p);
  else
    for (int p = r.lo; p < r.hi; ++p) update(p);
  *res = rmax;
  *dmax = m;
}
}  // namespace

Visitation RobotModel::ExpectedVisits(const SoftValues& sv, int start_cell,
                                      double relative_tolerance) const {
  if (sv.summary.targets_only)
    throw Error("expected visits need a full solve (this one stopped at its target cells)");
  const GoalOrder& o = *sv.order;
  const int n = o.size();
  const int sp = o.pos_of_node[node(start_cell)];
  if (sp < 0)
    throw Error("goal " + CellText(map_, graph_.cell_of_node[o.goal_node]) +
                " is unreachable from " + CellText(map_, start_cell));
  // The update gathers: D(p) = [p = s] + sum_t D(t) pi(t -> p). Ranges and threads as the
  // value solver's (SolverOptions::ranges, threads): the bits depend on the ranges only.
  const SolverOptions& so = solver_.options();
  const int ranges = so.RangesFor(n);
  ForkJoin pool(so.TeamFor(n));
  const InflowTable in = MakeInflowTable(sv, pool);
  Visitation vis;
  auto& d = vis.visits;
  d.assign(ranges > 1 ? 2 * static_cast<std::size_t>(n) : n, 0.0);
  std::vector<double> range_res(ranges), range_max(ranges);
  // The ranges of [1, hi): equal parts, the first owning the goal's position and the last
  // everything above hi (where D is 0).
  auto split = [ranges, n](int hi) {
    std::vector<FlowRange> r(ranges);
    for (int k = 0; k < ranges; ++k) {
      r[k].lo = 1 + static_cast<int>((static_cast<long>(hi - 1) * k) / ranges);
      r[k].hi = 1 + static_cast<int>((static_cast<long>(hi - 1) * (k + 1)) / ranges);
      r[k].own_lo = k == 0 ? 0 : r[k].lo;
      r[k].own_hi = k == ranges - 1 ? n : r[k].hi;
    }
    return r;
  };
  int nonzero = sp + 1;  // D = 0 at positions >= nonzero
  double r1 = std::numeric_limits<double>::infinity(), r2 = r1;
  const int max_sweeps = so.max_sweeps;
  bool converged = false;
  // With adaptive relaxation (the default) 238 -> 71 sweeps for a 512^2 start-to-centre flow,
  // 1.8x faster (BM_ExpectedVisits), and the paper likelihood's expected counts agree within
  // 7e-12 relative. Without it, Gauss-Seidel alternating backward and forward.
  const bool relaxed = so.adaptive_relaxation;
  double scale = relaxed ? 1.0 : 0.0, best = std::numeric_limits<double>::infinity();
  int since_best = 0;
  for (int sweep = 1; sweep <= max_sweeps && !converged; ++sweep) {
    const bool backward = relaxed || sweep % 2 == 1;
    // A backward sweep goes no higher than the flow can climb; a forward one carries it
    // any distance.
    nonzero = backward ? std::max(nonzero, std::min(n, in.reach[nonzero - 1] + 1)) : n;
    const std::vector<FlowRange> parts = split(nonzero);
    if (ranges == 1) {
      SweepFlow(in, n, parts[0], sp, backward, scale, d.data(), &range_res[0], &range_max[0]);
    } else {
      // Each range reads the others from a copy taken at the start of the sweep.
      pool.Deal(ranges, [&](int k) {
        std::copy(d.begin() + parts[k].lo, d.begin() + parts[k].hi, d.begin() + n + parts[k].lo);
      });
      pool.Deal(ranges, [&](int k) {
        SweepFlow(in, n, parts[k], sp, backward, scale, d.data(), &range_res[k], &range_max[k]);
      });
    }
    const double res = *std::max_element(range_res.begin(), range_res.end());
    const double dmax = *std::max_element(range_max.begin(), range_max.end());
    vis.sweeps = sweep;
    if (!std::isfinite(res)) throw Error("expected visitation diverged");
    if (res <= relative_tolerance * dmax * 1e-3) converged = true;
    if (sweep >= 3) {
      const double q = std::sqrt(res / r2);
      if (q < 1.0 && res * q / (1.0 - q) <= relative_tolerance * dmax) converged = true;
    }
    r2 = r1;
    r1 = res;
    if (res < 0.5 * best) {
      best = res;
      since_best = 0;
    } else if (++since_best >= 15 && scale > 0.0) {
      scale = scale * 0.7 < 0.2 ? 0.0 : scale * 0.7;  // the value solver's stall cut
      best = res;
      since_best = 0;
    }
  }
  if (!converged) throw Error("expected visitation did not converge");
  d.resize(n);
  const int D = graph_.num_features;
  for (int e = o.offsets[0]; e < o.offsets[1]; ++e)
    vis.arrival += d[o.targets[e]] * sv.policy(o.targets[e], o.reverse[e]);
  // mu and E[L]: per range (D + 1 sums each), added in range order: the bits depend on the
  // ranges, not on the threads.
  std::vector<double> sums(static_cast<std::size_t>(ranges) * (D + 1), 0.0);
  const std::vector<FlowRange> parts = split(n);
  pool.Deal(ranges, [&](int r) {
    double* sum = &sums[static_cast<std::size_t>(r) * (D + 1)];
    for (int p = parts[r].lo; p < parts[r].hi; ++p) {
      if (d[p] == 0.0) continue;
      for (int e = o.offsets[p]; e < o.offsets[p + 1]; ++e) {
        const double flow = d[p] * sv.policy(p, e) * (o.diagonal[e] ? kSqrt2 : 1.0);
        sum[D] += flow;
        const double* phi =
            &graph_.features[static_cast<std::size_t>(o.node_of_pos[o.targets[e]]) * D];
        for (int k = 0; k < D; ++k) sum[k] += flow * phi[k];
      }
    }
  });
  vis.expected_features.assign(D, 0.0);
  for (int r = 0; r < ranges; ++r) {
    const double* sum = &sums[static_cast<std::size_t>(r) * (D + 1)];
    for (int k = 0; k < D; ++k) vis.expected_features[k] += sum[k];
    vis.expected_length += sum[D];
  }
  return vis;
}

std::vector<double> RobotModel::FeatureCounts(const std::vector<int>& cells) const {
  const int D = graph_.num_features;
  std::vector<double> f(D, 0.0);
  for (std::size_t k = 1; k < cells.size(); ++k) {
    const double l = StepLength(map_.cell(cells[k - 1]), map_.cell(cells[k]));
    for (int j = 0; j < D; ++j) f[j] += l * map_.feature(j, cells[k]);
  }
  return f;
}

double RobotModel::PathCost(const std::vector<double>& w, const std::vector<int>& cells) const {
  return PathCost(w, solver_.Kappa(graph_.Rewards(w)), cells);
}

double RobotModel::PathCost(const std::vector<double>& w, double kappa,
                            const std::vector<int>& cells) const {
  // C_w(xi) = sum over moves of l (kappa - r(s')); r only on the path's cells.
  double c = 0.0;
  for (std::size_t k = 1; k < cells.size(); ++k) {
    const double* phi =
        &graph_.features[static_cast<std::size_t>(node(cells[k])) * graph_.num_features];
    double r = 0.0;
    for (int j = 0; j < graph_.num_features; ++j) r += w[j] * phi[j];
    c += StepLength(map_.cell(cells[k - 1]), map_.cell(cells[k])) * (kappa - r);
  }
  return c;
}

double RobotModel::LogLikelihood(const SoftValues& sv, const Demonstration& demo) const {
  if (graph_.cell_of_node[sv.order->goal_node] != demo.goal())
    throw Error("LogLikelihood: solution is for another goal");
  return LogLikelihood(sv.weights, sv.kappa, sv.ValueAtNode(node(demo.start())), demo);
}

double RobotModel::LogLikelihood(const std::vector<double>& w, double kappa, double v_start,
                                 const Demonstration& demo) const {
  if (!IsValidPath(map_, demo.cells))
    throw Error("demonstration '" + demo.name + "' is not a valid 8-connected path");
  if (!std::isfinite(v_start))
    throw Error("demonstration '" + demo.name + "': goal unreachable from its start");
  return -PathCost(w, kappa, demo.cells) + v_start;
}

DemoEvaluation RobotModel::Evaluate(const std::vector<double>& w, const Demonstration& demo) const {
  return Evaluate(Solve(w, demo.goal()), demo);
}

DemoEvaluation RobotModel::Evaluate(const SoftValues& sv, const Demonstration& demo) const {
  DemoEvaluation ev;
  ev.log_likelihood = LogLikelihood(sv, demo);
  ev.log_partition = -sv.ValueAtNode(node(demo.start()));
  ev.cost = PathCost(sv.weights, sv.kappa, demo.cells);
  ev.feature_counts = FeatureCounts(demo.cells);
  ev.length = PathLength(map_, demo.cells) / map_.resolution();
  const Visitation vis = ExpectedVisits(sv, demo.start());
  ev.expected_feature_counts = vis.expected_features;
  ev.expected_length = vis.expected_length;
  // s*: the first free cell of largest reward (kappa's argmax).
  const std::vector<double> r = graph_.Rewards(sv.weights);
  const int star = static_cast<int>(std::max_element(r.begin(), r.end()) - r.begin());
  const int D = graph_.num_features;
  ev.gradient.resize(D);
  for (int k = 0; k < D; ++k)
    ev.gradient[k] =
        ev.feature_counts[k] - ev.expected_feature_counts[k] -
        (ev.length - ev.expected_length) * graph_.features[static_cast<std::size_t>(star) * D + k];
  return ev;
}

std::vector<int> RobotModel::SamplePath(const SoftValues& sv, int start_cell, Rng& rng) const {
  if (sv.summary.targets_only)
    throw Error("path sampling needs a full solve (this one stopped at its target cells)");
  const GoalOrder& o = *sv.order;
  int p = o.pos_of_node[node(start_cell)];
  if (p < 0) throw Error("goal unreachable from " + CellText(map_, start_cell));
  std::vector<int> cells{start_cell};
  const long max_steps = 1000L * o.size() + 1000;
  while (p != 0) {
    if (static_cast<long>(cells.size()) > max_steps) throw Error("path sampling did not terminate");
    const double x = rng.uniform();
    double acc = 0.0;
    int next = o.targets[o.offsets[p + 1] - 1];
    for (int e = o.offsets[p]; e < o.offsets[p + 1]; ++e) {
      acc += sv.policy(p, e);
      if (x < acc) {
        next = o.targets[e];
        break;
      }
    }
    p = next;
    cells.push_back(graph_.cell_of_node[o.node_of_pos[p]]);
  }
  return cells;
}

namespace {
// EvaluateBatch in stages (Run): demonstrations grouped by goal, one representative per distinct
// cost field, the representatives grouped into order clusters (SweepOrder), then per unit (goal,
// cluster) its order and tasks (unit, group of vectors) run in parallel: the first goal's units,
// then the other goals' units with vectors ordered by the sweeps each took at the first; last, the
// results copied to the vectors that share a cost field. A unit's order is built by the first
// task that needs it (the build of the next unit's order is a task of its own ahead of this
// unit's groups, so a thread builds it while the others solve) and dropped when the unit's last
// group is done: at most a few orders are alive at once, whatever the number of goals.
class BatchEvaluator {
 public:
  BatchEvaluator(const RobotModel& model, const std::vector<std::vector<double>>& ws,
                 const std::vector<Demonstration>& demos, bool expected_counts, int threads,
                 const std::function<void(std::size_t, std::size_t)>& progress,
                 const std::vector<double>& base_costs)
      : model_(model),
        ws_(ws),
        demos_(demos),
        expected_counts_(expected_counts),
        threads_(threads <= 0 ? omp_get_max_threads() : threads),
        progress_(progress),
        base_costs_(base_costs) {
    if (!base_costs.empty() && base_costs.size() != ws.size())
      throw Error("EvaluateBatch: one base cost per vector expected");
  }
  BatchEvaluation Run();

 private:
  // A cluster of representatives swept in one order: its mean normalised row costs (empty: the
  // geometric order) and its members.
  struct Cluster {
    std::vector<double> row_cost;
    std::vector<std::size_t> members;
  };
  // One goal and one cluster: the order (built once, dropped when `pending` groups are done),
  // and the positions of the goal's demonstration starts in it (start_index: per demonstration
  // of the goal, its index in starts, -1 where the goal is unreachable from the start).
  struct Unit {
    std::size_t goal = 0, cluster = 0;
    std::once_flag built;
    std::shared_ptr<const GoalOrder> order;
    std::vector<int> starts, start_index;
    std::atomic<int> pending{0};
  };
  struct Task {
    std::size_t unit;
    std::vector<std::size_t> vectors;  // indices into reps_; none: build the unit's order
  };
  // Per thread, reused across its tasks.
  struct Buffers {
    std::vector<SoftValues> svs;
    std::vector<TargetValues> tvs;
    std::vector<std::vector<double>> ws;
    std::vector<double> bases;
  };

  double BaseOf(std::size_t i) const {
    return base_costs_.empty() ? model_.options().base_cost : base_costs_[i];
  }
  void GroupByGoal();
  void FindDistinctCostFields();
  void ClusterByCostRanking();
  void MakeUnits();
  Unit& EnsureOrder(std::size_t u);
  void SolveGroup(const Task& task, Buffers* b);
  void RunTasks(const std::vector<Task>& tasks);
  std::vector<Task> GroupsOf(std::size_t u, const std::vector<std::size_t>& order) const;
  std::vector<Task> TasksOfGoal(std::size_t gi, const std::vector<std::size_t>& order);
  // A failure, with the goal it came from; ThrowFirstError reports the first failing goal's.
  void Record(const std::exception& e, std::size_t goal) {
    std::lock_guard<std::mutex> lock(error_mutex_);
    if (error_.empty() || goal < error_goal_) {
      error_ = e.what();
      error_goal_ = goal;
    }
  }
  [[noreturn]] void ThrowFirstError();

  const RobotModel& model_;
  const std::vector<std::vector<double>>& ws_;
  const std::vector<Demonstration>& demos_;
  const bool expected_counts_;
  const int threads_;
  const std::function<void(std::size_t, std::size_t)>& progress_;
  const std::vector<double>& base_costs_;
  std::vector<int> goals_;
  std::vector<std::vector<int>> by_goal_;  // demonstrations per goal
  std::vector<std::size_t> reps_, rep_of_;
  std::vector<std::vector<double>> rep_costs_;  // per representative: its row costs
  std::vector<Cluster> clusters_;
  std::vector<std::size_t> cluster_of_;       // per representative
  std::vector<std::unique_ptr<Unit>> units_;  // goal-major: unit goal * clusters + cluster
  std::vector<int> vector_sweeps_;            // per representative, at the first goal
  long work_ = 0;
  std::atomic<long> done_{0}, sweeps_{0};
  BatchEvaluation out_;
  std::string error_;
  std::size_t error_goal_ = 0;
  std::mutex error_mutex_;
};

// One solve per (vector, goal).
void BatchEvaluator::GroupByGoal() {
  for (std::size_t j = 0; j < demos_.size(); ++j) {
    auto it = std::find(goals_.begin(), goals_.end(), demos_[j].goal());
    if (it == goals_.end()) {
      goals_.push_back(demos_[j].goal());
      by_goal_.emplace_back();
      it = goals_.end() - 1;
    }
    by_goal_[it - goals_.begin()].push_back(static_cast<int>(j));
  }
  for (int g : goals_) model_.node(g);  // an obstacle goal fails here, before any solve
}

// The cost field of w is fixed by the costs of the distinct feature rows (the solver's own
// RowCosts), so equal keys mean bit-identical solves.
void BatchEvaluator::FindDistinctCostFields() {
  std::map<std::vector<double>, std::size_t> first_with_key;
  rep_of_.resize(ws_.size());
  for (std::size_t i = 0; i < ws_.size(); ++i) {
    double kappa;
    std::vector<double> key = model_.solver().RowCosts(ws_[i], &kappa, BaseOf(i));
    const auto [it, inserted] = first_with_key.emplace(key, i);
    if (inserted) {
      reps_.push_back(i);
      rep_costs_.push_back(std::move(key));
    }
    rep_of_[i] = it->second;
  }
  vector_sweeps_.assign(reps_.size(), 0);
  work_ = static_cast<long>(reps_.size() * goals_.size());
}

// Clusters for SweepOrder::kCost: the key of a vector is the ranking of the feature rows by its
// costs (cheapest first, ties by row), cut to the longest prefix that leaves at most max_orders
// keys; past that, the largest max_orders - 1 clusters by the cheapest row and one for the rest.
// A cluster's order uses the mean over its members of each row's cost divided by the member's
// mean row cost (the order is the same for costs scaled alike). kGeometric: one cluster, the
// geometric order.
void BatchEvaluator::ClusterByCostRanking() {
  const std::size_t n = reps_.size();
  cluster_of_.assign(n, 0);
  const std::size_t max_orders = static_cast<std::size_t>(model_.options().max_orders);
  if (model_.options().sweep_order == SweepOrder::kGeometric || n == 0 || max_orders == 1) {
    clusters_.assign(1, Cluster{});
    for (std::size_t k = 0; k < n; ++k) clusters_[0].members.push_back(k);
    return;
  }
  const std::size_t rows = rep_costs_[0].size();
  std::vector<std::vector<int>> ranking(n);
  for (std::size_t k = 0; k < n; ++k) {
    ranking[k].resize(rows);
    for (std::size_t r = 0; r < rows; ++r) ranking[k][r] = static_cast<int>(r);
    const auto& c = rep_costs_[k];
    std::stable_sort(ranking[k].begin(), ranking[k].end(),
                     [&](int a, int b) { return c[a] < c[b]; });
  }
  std::map<std::vector<int>, std::vector<std::size_t>> by_key;
  for (std::size_t prefix = rows; prefix >= 1; --prefix) {
    by_key.clear();
    for (std::size_t k = 0; k < n; ++k)
      by_key[std::vector<int>(ranking[k].begin(), ranking[k].begin() + prefix)].push_back(k);
    if (by_key.size() <= max_orders || prefix == 1) break;
  }
  std::vector<std::vector<std::size_t>> groups;
  for (auto& [key, members] : by_key) groups.push_back(std::move(members));
  if (groups.size() > max_orders) {
    // Largest first (ties: the first member), the tail merged into one.
    std::stable_sort(groups.begin(), groups.end(),
                     [](const auto& a, const auto& b) { return a.size() > b.size(); });
    for (std::size_t g = max_orders; g < groups.size(); ++g)
      groups[max_orders - 1].insert(groups[max_orders - 1].end(), groups[g].begin(),
                                    groups[g].end());
    groups.resize(max_orders);
  }
  // Clusters in order of their first member, members ascending: independent of std::map's
  // key order and of the thread count.
  for (auto& g : groups) std::sort(g.begin(), g.end());
  std::sort(groups.begin(), groups.end(),
            [](const auto& a, const auto& b) { return a.front() < b.front(); });
  for (auto& g : groups) {
    Cluster c;
    c.row_cost.assign(rows, 0.0);
    for (std::size_t k : g) {
      double mean = 0.0;
      for (double x : rep_costs_[k]) mean += x;
      mean /= static_cast<double>(rows);
      for (std::size_t r = 0; r < rows; ++r) c.row_cost[r] += rep_costs_[k][r] / mean;
      cluster_of_[k] = clusters_.size();
    }
    for (double& x : c.row_cost) x /= static_cast<double>(g.size());
    c.members = std::move(g);
    clusters_.push_back(std::move(c));
  }
}

void BatchEvaluator::MakeUnits() {
  for (std::size_t gi = 0; gi < goals_.size(); ++gi)
    for (std::size_t c = 0; c < clusters_.size(); ++c) {
      auto u = std::make_unique<Unit>();
      u->goal = gi;
      u->cluster = c;
      units_.push_back(std::move(u));
    }
}

// The unit's order and its demonstration starts, built by the first caller (the others wait).
// The maxent likelihood needs V at the starts only; expected counts need full solves.
BatchEvaluator::Unit& BatchEvaluator::EnsureOrder(std::size_t ui) {
  Unit& u = *units_[ui];
  std::call_once(u.built, [&] {
    const std::vector<double>& cost = clusters_[u.cluster].row_cost;
    u.order = cost.empty() && model_.options().keep_goal_orders
                  ? model_.Order(goals_[u.goal])
                  : MakeGoalOrder(model_.graph(), model_.node(goals_[u.goal]), cost);
    if (!expected_counts_)
      for (int j : by_goal_[u.goal]) {
        const int p = u.order->pos_of_node[model_.node(demos_[j].start())];
        u.start_index.push_back(p >= 0 ? static_cast<int>(u.starts.size()) : -1);
        if (p >= 0) u.starts.push_back(p);
      }
  });
  return u;
}

// One group of vectors toward one goal: a lane-batched solve, then each demonstration's
// log-likelihood (and expected counts) toward that goal.
void BatchEvaluator::SolveGroup(const Task& task, Buffers* b) {
  Unit& unit = EnsureOrder(task.unit);
  const std::size_t gi = unit.goal;
  const std::vector<std::size_t>& group = task.vectors;
  b->ws.clear();
  b->bases.clear();
  for (std::size_t k : group) {
    b->ws.push_back(ws_[reps_[k]]);
    b->bases.push_back(BaseOf(reps_[k]));
  }
  const std::vector<int>& targets = unit.starts;
  // The likelihood needs V at the starts only; expected counts need full solves.
  const bool at_targets = !expected_counts_ && !targets.empty();
  if (at_targets)
    model_.solver().SolveBatchAtTargets(unit.order, b->ws, targets, &b->tvs, &b->bases);
  else
    model_.solver().SolveBatch(unit.order, b->ws, &b->svs, targets.empty() ? nullptr : &targets,
                               &b->bases);
  for (std::size_t c = 0; c < group.size(); ++c) {
    const std::size_t i = reps_[group[c]];
    const SolveSummary& summary = at_targets ? b->tvs[c].summary : b->svs[c].summary;
    sweeps_ += summary.sweeps;
    if (gi == 0) vector_sweeps_[group[c]] = summary.sweeps;
    for (std::size_t k = 0; k < by_goal_[gi].size(); ++k) {
      const int j = by_goal_[gi][k];
      if (!at_targets) {
        out_.log_likelihood[i][j] = model_.LogLikelihood(b->svs[c], demos_[j]);
      } else {
        const int s = unit.start_index[k];
        out_.log_likelihood[i][j] = model_.LogLikelihood(
            b->tvs[c].weights, b->tvs[c].kappa,
            s >= 0 ? b->tvs[c].values[s] : std::numeric_limits<double>::infinity(), demos_[j]);
      }
      if (expected_counts_)
        out_.expected_features[i][j] =
            model_.ExpectedVisits(b->svs[c], demos_[j].start()).expected_features;
    }
  }
  // The buffers keep their arrays for the next group, not the order.
  for (auto& sv : b->svs) sv.order.reset();
}

void BatchEvaluator::RunTasks(const std::vector<Task>& tasks) {
#pragma omp parallel num_threads(threads_)
  {
    Buffers buffers;
#pragma omp for schedule(dynamic, 1)
    for (std::size_t t = 0; t < tasks.size(); ++t) {
      Unit& unit = *units_[tasks[t].unit];
      if (tasks[t].vectors.empty()) {
        try {
          EnsureOrder(tasks[t].unit);
        } catch (const std::exception& e) {
          Record(e, unit.goal);
        }
        continue;
      }
      try {
        SolveGroup(tasks[t], &buffers);
      } catch (const std::exception& e) {
        Record(e, unit.goal);
      }
      if (--unit.pending == 0) unit.order.reset();  // its last group: the order goes
      const long d = (done_ += static_cast<long>(tasks[t].vectors.size()));
      if (progress_ && omp_get_thread_num() == 0) progress_(d, work_);
    }
  }
}

// Tasks: (unit, group of distinct vectors), each one lane-batched solve (SolveBatch), in which a
// lane takes the group's next vector as soon as its own has converged: `threads` groups per
// unit (more for more than 64 vectors each), so that every thread has one. The longest solves
// should start first, so that the group's end is not one slow vector alone in its lanes. The
// first goal's groups deal the vectors in enumeration order; the sweeps each vector took there
// (they correlate 0.7-0.8 across goals on the 512^2 workload) order and deal them for the
// other goals. Every lane's result is its own single solve's, bit for bit, so the grouping
// changes no output. At most 64 vectors per group, so that the progress callback (called per
// group) still moves on large spaces.
std::vector<BatchEvaluator::Task> BatchEvaluator::GroupsOf(
    std::size_t u, const std::vector<std::size_t>& order) const {
  constexpr std::size_t kMaxGroup = 64;
  const std::size_t lanes = SoftValueSolver::kBatchLanes;
  // A unit's vectors are split over threads only where each group keeps its lanes full for a
  // while (4 x lanes vectors); smaller units run side by side with other units instead.
  const std::size_t groups =
      std::max<std::size_t>({1, std::min<std::size_t>(threads_, order.size() / (4 * lanes)),
                             (order.size() + kMaxGroup - 1) / kMaxGroup});
  std::vector<Task> tasks(groups, Task{u, {}});
  for (std::size_t k = 0; k < order.size(); ++k) tasks[k % groups].vectors.push_back(order[k]);
  return tasks;
}

// A goal's tasks, cluster by cluster: the build of the next unit's order (the next cluster's,
// or the next goal's first), then this unit's groups, its vectors in the given order.
std::vector<BatchEvaluator::Task> BatchEvaluator::TasksOfGoal(
    std::size_t gi, const std::vector<std::size_t>& order) {
  std::vector<Task> tasks;
  const std::size_t nc = clusters_.size();
  for (std::size_t c = 0; c < nc; ++c) {
    const std::size_t u = gi * nc + c;
    if (gi == 0 && c == 0) tasks.push_back({u, {}});
    if (u + 1 < units_.size()) tasks.push_back({u + 1, {}});
    std::vector<std::size_t> members;
    for (std::size_t k : order)
      if (cluster_of_[k] == c) members.push_back(k);
    if (members.empty()) continue;
    std::vector<Task> groups = GroupsOf(u, members);
    units_[u]->pending = static_cast<int>(groups.size());
    for (auto& t : groups) tasks.push_back(std::move(t));
  }
  return tasks;
}

// Which vector a failing group names depends on how the vectors were dealt into groups, and so
// on the thread count. The first failing goal (the same whatever the threads) is solved again
// as one group in enumeration order, in the geometric order, on this thread: its first failure
// is the message, the same for every thread count.
void BatchEvaluator::ThrowFirstError() {
  const std::size_t gi = error_goal_;
  if (reps_.empty() || out_.log_likelihood.empty()) throw Error(error_);  // an order failed
  std::vector<std::size_t> all(reps_.size());
  for (std::size_t k = 0; k < all.size(); ++k) all[k] = k;
  try {
    clusters_.assign(1, Cluster{});
    units_.clear();
    auto u = std::make_unique<Unit>();
    u->goal = gi;
    units_.push_back(std::move(u));
    Buffers b;
    SolveGroup(Task{0, all}, &b);
  } catch (const std::exception& e) {
    throw Error(e.what());
  }
  throw Error(error_);
}

BatchEvaluation BatchEvaluator::Run() {
  GroupByGoal();
  FindDistinctCostFields();
  ClusterByCostRanking();
  MakeUnits();
  out_.distinct_vectors = static_cast<long>(reps_.size());
  out_.log_likelihood.assign(ws_.size(), std::vector<double>(demos_.size(), 0.0));
  if (expected_counts_)
    out_.expected_features.assign(ws_.size(), std::vector<std::vector<double>>(demos_.size()));
  std::vector<std::size_t> order(reps_.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  if (!goals_.empty()) RunTasks(TasksOfGoal(0, order));
  if (error_.empty() && goals_.size() > 1) {
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return vector_sweeps_[a] > vector_sweeps_[b];
    });
    std::vector<Task> rest;
    for (std::size_t gi = 1; gi < goals_.size(); ++gi)
      for (auto& t : TasksOfGoal(gi, order)) rest.push_back(std::move(t));
    RunTasks(rest);
  }
  if (!error_.empty()) ThrowFirstError();
  // Vectors that share a cost field share its results.
  for (std::size_t i = 0; i < ws_.size(); ++i)
    if (rep_of_[i] != i) {
      out_.log_likelihood[i] = out_.log_likelihood[rep_of_[i]];
      if (expected_counts_) out_.expected_features[i] = out_.expected_features[rep_of_[i]];
    }
  if (progress_) progress_(work_, work_);
  out_.solves = work_;
  out_.sweeps = sweeps_;
  out_.orders = static_cast<long>(units_.size());
  return std::move(out_);
}
}  // namespace

std::string MemoryEstimate::Report() const {
  // GiB, or MiB below one GiB.
  const bool gib = total() >= 1024.0 * 1024.0 * 1024.0;
  const double unit = gib ? 1024.0 * 1024.0 * 1024.0 : 1024.0 * 1024.0;
  char buf[240];
  std::snprintf(buf, sizeof buf,
                "%.2f %s (map %.2f, motion graph %.2f, goal orders %.2f, solver %.2f, values %.2f)",
                total() / unit, gib ? "GiB" : "MiB", map / unit, graph / unit, orders / unit,
                solver / unit, values / unit);
  return buf;
}

MemoryEstimate EstimateMemory(const FeatureMap& map, const MotionGraphSize& size, long vectors,
                              int goals, bool full_solves, bool keep_all_orders, int threads) {
  const double C = map.num_cells(), N = static_cast<double>(size.nodes),
               E = static_cast<double>(size.edges), D = map.num_features();
  const double t = std::max(1, threads);
  MemoryEstimate m;
  m.map = C * (4 * D + 5);
  m.graph = 4 * C + N * (12 + 8 * D) + 5 * E;
  const double k = keep_all_orders ? goals : std::min<double>(goals, t + 1);
  m.orders = k * (16 * N + 13 * E) + 12 * N + 8 * E;
  const double lanes = vectors > 1 ? SoftValueSolver::kBatchLanes : 1;
  m.solver = t * lanes * 32 * N;
  if (full_solves) {
    // A thread's group: up to 64 vectors (EvaluateBatch), its share of them.
    const double g = std::min<double>(64, std::ceil(static_cast<double>(vectors) / t));
    m.values = t * g * (24 * N + 8 * E) + t * 105 * N;
  }
  return m;
}

BatchEvaluation EvaluateBatch(const RobotModel& model, const std::vector<std::vector<double>>& ws,
                              const std::vector<Demonstration>& demos, bool expected_counts,
                              int threads,
                              const std::function<void(std::size_t, std::size_t)>& progress,
                              const std::vector<double>& base_costs) {
  return BatchEvaluator(model, ws, demos, expected_counts, threads, progress, base_costs).Run();
}

}  // namespace rabrl
