// EvaluateBatch (robot_model.h): the posterior's workload of (vector, goal) solves, batched in
// lanes, spread over threads and, with Shards, over processes.
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>

#include "rabrl/error.h"
#include "rabrl/robot_model.h"
#include "rabrl/shards.h"

namespace rabrl {
namespace {
// EvaluateBatch in stages (Run): demonstrations grouped by goal, one representative per distinct
// cost field, the representatives grouped into order clusters (SweepOrder), then per unit (goal,
// cluster) its order and tasks (unit, group of vectors) run in parallel: the first goal's units,
// then the other goals' units with vectors ordered by the sweeps each took at the first; last, the
// results copied to the vectors that share a cost field. A unit's order is built by the first
// task that needs it (the build of the next unit's order is a task of its own ahead of this
// unit's groups, so a thread builds it while the others solve) and dropped when the unit's last
// group is done: at most a few orders are alive at once, whatever the number of goals.
// With Shards, each phase's (unit, representative) solves are dealt over the ranks (Deal) and
// their results exchanged after it (Exchange): every rank ends with every result, bit for bit
// those of one process, since a lane's result does not depend on its group.
class BatchEvaluator {
 public:
  BatchEvaluator(const RobotModel& model, const std::vector<std::vector<double>>& ws,
                 const std::vector<Demonstration>& demos, BatchQuantity quantity, int threads,
                 const std::function<void(std::size_t, std::size_t)>& progress,
                 const std::vector<double>& base_costs, const Shards* shards)
      : model_(model),
        ws_(ws),
        demos_(demos),
        expected_counts_(quantity == BatchQuantity::kExpectedCounts),
        bound_(quantity == BatchQuantity::kLogLikelihoodBound),
        // The likelihood bounds' monotone passes keep cost orders: a soft order costs more to
        // build and left the same classes bounded (docs/scale.md).
        soft_(model.options().sweep_order == SweepOrder::kSoft && !bound_),
        threads_(threads <= 0 ? omp_get_max_threads() : threads),
        progress_(progress),
        base_costs_(base_costs),
        shards_(shards != nullptr && shards->size() > 1 ? shards : nullptr) {
    if (!base_costs.empty() && base_costs.size() != ws.size())
      throw Error("EvaluateBatch: one base cost per vector expected");
  }
  BatchEvaluation Run();

 private:
  // A cluster of representatives swept in one order: its mean normalised row costs (empty: the
  // geometric order) and its members.
  // A corridor cluster: representatives with the same costs up to a factor (one terrain ranking
  // at several rationalities) swept in the corridor of the widest (MakeCorridorOrder), whose
  // costs are row_cost and which is held to cover each member's reach.
  struct Cluster {
    std::vector<double> row_cost;
    std::vector<std::size_t> members;
    bool corridor = false;
    CorridorReach reach;  // corridor clusters: the largest of the members' reaches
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
  // One (unit, representative) solve, as dealt to a rank.
  struct Item {
    std::size_t unit, rep;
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
  void ClusterShared(const std::vector<std::size_t>& reps);
  void SplitByShape(std::vector<std::vector<std::size_t>>* groups, std::size_t max_orders) const;
  bool InCorridor(std::size_t k) const;
  void MakeUnits();
  Unit& EnsureOrder(std::size_t u);
  void SolveGroup(const Task& task, Buffers* b);
  void RunTasks(const std::vector<Task>& tasks);
  std::vector<Task> GroupsOf(std::size_t u, const std::vector<std::size_t>& order) const;
  std::vector<Task> TasksOfGoal(std::size_t gi);
  int rank() const { return shards_ ? shards_->rank() : 0; }
  int ranks() const { return shards_ ? shards_->size() : 1; }
  void Deal(std::size_t first_goal, std::size_t end_goal, const std::vector<std::size_t>& order,
            bool by_sweeps);
  void Exchange(bool first_goal);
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
  const bool bound_;  // V0 at the starts instead of V (kLogLikelihoodBound)
  const bool soft_;   // soft orders for the shared clusters (SweepOrder::kSoft)
  const int threads_;
  const std::function<void(std::size_t, std::size_t)>& progress_;
  const std::vector<double>& base_costs_;
  const Shards* shards_;  // null: this process alone
  std::vector<int> goals_;
  std::vector<std::vector<int>> by_goal_;  // demonstrations per goal
  std::vector<std::size_t> reps_, rep_of_;
  std::vector<std::vector<double>> rep_costs_;  // per representative: its row costs
  std::vector<Cluster> clusters_;
  std::vector<std::size_t> cluster_of_;         // per representative
  std::vector<std::unique_ptr<Unit>> units_;    // goal-major: unit goal * clusters + cluster
  std::vector<int> vector_sweeps_;              // per representative, at the first goal
  std::vector<std::vector<Item>> dealt_;        // this phase's solves, per rank, in dealing order
  std::vector<std::vector<std::size_t>> mine_;  // per unit: its representatives on this rank
  long work_ = 0;
  std::atomic<long> done_{0}, sweeps_{0}, corridors_{0};
  std::atomic<long long> swept_{0};          // positions swept, over every solve
  long all_sweeps_ = 0, all_corridors_ = 0;  // every rank's, after an Exchange
  double all_swept_ = 0;
  BatchEvaluation out_;
  std::string error_;
  std::size_t error_goal_ = 0;
  std::mutex error_mutex_;
};

// One solve per (vector, goal).
void BatchEvaluator::GroupByGoal() {
  by_goal_ = DemonstrationsByGoal(demos_);
  for (const auto& group : by_goal_) goals_.push_back(demos_[group[0]].goal());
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

// Representatives whose corridor is narrow enough (SolverOptions::corridor_stretch) are swept
// in corridors (below); the others share orders (ClusterShared). Likelihoods only: expected
// counts need the whole map's solution, and the likelihood bounds' monotone passes cost less
// than the corridors' searches (at 1024^2 2.2 s against 2.9 s: a pass is about one sweep).
bool BatchEvaluator::InCorridor(std::size_t k) const {
  const double limit = model_.options().corridor_stretch;
  return !expected_counts_ && !bound_ && limit > 0.0 && CorridorStretch(rep_costs_[k]) <= limit;
}

void BatchEvaluator::ClusterByCostRanking() {
  cluster_of_.assign(reps_.size(), 0);
  std::vector<std::size_t> shared, alone;
  for (std::size_t k = 0; k < reps_.size(); ++k) (InCorridor(k) ? alone : shared).push_back(k);
  ClusterShared(shared);
  // Corridor clusters by the costs divided by the cheapest (to 1e-9: tau scales them up to
  // rounding), in order of their first member; each swept in the corridor of its member of
  // the largest stretch (lowest rationality), whose corridor holds every member's.
  std::map<std::vector<long long>, std::size_t> by_shape;
  for (std::size_t k : alone) {
    const std::vector<double>& c = rep_costs_[k];
    const double cmin = *std::min_element(c.begin(), c.end());
    std::vector<long long> key;
    for (double x : c) key.push_back(std::llround(x / cmin * 1e9));
    const auto [it, inserted] = by_shape.emplace(key, clusters_.size());
    if (inserted) clusters_.push_back(Cluster{c, {}, true, {}});
    Cluster& cl = clusters_[it->second];
    cl.members.push_back(k);
    cluster_of_[k] = it->second;
    if (CorridorStretch(c) > CorridorStretch(cl.row_cost)) cl.row_cost = c;
  }
  for (Cluster& cl : clusters_) {
    if (!cl.corridor) continue;
    cl.reach = {0.0, 0.0};
    for (std::size_t k : cl.members) {
      const CorridorReach r =
          CorridorReachFor(rep_costs_[k], model_.options().corridor_margin, cl.row_cost);
      cl.reach.stretch = std::max(cl.reach.stretch, r.stretch);
      cl.reach.slack = std::max(cl.reach.slack, r.slack);
    }
  }
}

// Clusters for SweepOrder::kCost: the key of a vector is the ranking of the feature rows by its
// costs (cheapest first, ties by row), cut to the longest prefix that leaves at most max_orders
// keys; past that, the largest max_orders - 1 clusters by the cheapest row and one for the rest.
// A cluster's order uses the mean over its members of each row's cost divided by the member's
// mean row cost (the order is the same for costs scaled alike). kGeometric: one cluster, the
// geometric order. No representatives: no cluster.
void BatchEvaluator::ClusterShared(const std::vector<std::size_t>& reps) {
  const std::size_t n = reps.size();
  if (n == 0) return;
  const std::size_t max_orders = static_cast<std::size_t>(model_.options().max_orders);
  if (model_.options().sweep_order == SweepOrder::kGeometric || max_orders == 1) {
    clusters_.assign(1, Cluster{});
    clusters_[0].members = reps;
    for (std::size_t k : reps) cluster_of_[k] = 0;
    return;
  }
  const std::size_t rows = rep_costs_[reps[0]].size();
  std::vector<std::vector<int>> ranking(n);
  for (std::size_t q = 0; q < n; ++q) {
    ranking[q].resize(rows);
    for (std::size_t r = 0; r < rows; ++r) ranking[q][r] = static_cast<int>(r);
    const auto& c = rep_costs_[reps[q]];
    std::stable_sort(ranking[q].begin(), ranking[q].end(),
                     [&](int a, int b) { return c[a] < c[b]; });
  }
  std::map<std::vector<int>, std::vector<std::size_t>> by_key;
  for (std::size_t prefix = rows; prefix >= 1; --prefix) {
    by_key.clear();
    for (std::size_t q = 0; q < n; ++q)
      by_key[std::vector<int>(ranking[q].begin(), ranking[q].begin() + prefix)].push_back(reps[q]);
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
  // Soft orders only: a soft order fits costs near its own (kCost keeps the rankings' clusters:
  // splitting them by shape cut the sweeps by a fifth but cost more in orders than it saved,
  // docs/benchmarks.md).
  if (soft_) SplitByShape(&groups, max_orders);
  // Clusters in order of their first member, members ascending: independent of std::map's
  // key order and of the thread count.
  for (auto& g : groups) std::sort(g.begin(), g.end());
  std::sort(groups.begin(), groups.end(),
            [](const auto& a, const auto& b) { return a.front() < b.front(); });
  for (auto& g : groups) {
    Cluster c;
    c.row_cost.assign(rows, 0.0);
    for (std::size_t k : g) {
      const std::vector<double>& cost = rep_costs_[k];
      if (soft_) {
        // The geometric mean of the costs themselves: a soft order depends on their scale.
        for (std::size_t r = 0; r < rows; ++r) c.row_cost[r] += std::log(cost[r]);
      } else {
        double mean = 0.0;
        for (double x : cost) mean += x;
        mean /= static_cast<double>(rows);
        for (std::size_t r = 0; r < rows; ++r) c.row_cost[r] += cost[r] / mean;
      }
      cluster_of_[k] = clusters_.size();
    }
    for (double& x : c.row_cost) x /= static_cast<double>(g.size());
    if (soft_)
      for (double& x : c.row_cost) x = std::exp(x);
    c.members = std::move(g);
    clusters_.push_back(std::move(c));
  }
}

// Soft orders: where the rankings leave fewer than max_orders clusters, the orders left are
// spent on the vectors whose costs (ln of each row's cost: a soft order depends on the costs'
// scale, the rationality, not only their ratios) are farthest from their cluster's centre.
// Vectors that rank the terrain alike can still weigh it so unlike that one's soft-optimal
// paths run long stretches against the other's order (at 2048^2, tau = 4.76: 5-7 sweeps for
// (0, -1, 1), 22-39 for (-1, -2, 1) in one cost order). Each split seeds a new cluster with the
// farthest vector and moves to it the members nearer to it; nothing is split below
// kMinShapeDistance.
void BatchEvaluator::SplitByShape(std::vector<std::vector<std::size_t>>* groups,
                                  std::size_t max_orders) const {
  constexpr double kMinShapeDistance = 0.05;
  std::vector<std::vector<double>> log_cost(rep_costs_.size());  // per representative, once
  for (const auto& g : *groups)
    for (std::size_t k : g)
      for (double x : rep_costs_[k]) log_cost[k].push_back(std::log(x));
  auto distance = [](const std::vector<double>& a, const std::vector<double>& b) {
    double d = 0.0;
    for (std::size_t r = 0; r < a.size(); ++r) d = std::max(d, std::abs(a[r] - b[r]));
    return d;
  };
  auto centre = [&](const std::vector<std::size_t>& g) {
    std::vector<double> m = log_cost[g[0]];
    for (std::size_t q = 1; q < g.size(); ++q) {
      const std::vector<double>& s = log_cost[g[q]];
      for (std::size_t r = 0; r < m.size(); ++r) m[r] += s[r];
    }
    for (double& x : m) x /= static_cast<double>(g.size());
    return m;
  };
  while (groups->size() < max_orders) {
    double worst = kMinShapeDistance;
    std::size_t wg = 0, wq = 0;
    bool found = false;
    for (std::size_t g = 0; g < groups->size(); ++g) {
      const std::vector<double> m = centre((*groups)[g]);
      for (std::size_t q = 0; q < (*groups)[g].size(); ++q) {
        const double d = distance(log_cost[(*groups)[g][q]], m);
        if ((*groups)[g].size() > 1 && d > worst) {
          worst = d;
          wg = g;
          wq = q;
          found = true;
        }
      }
    }
    if (!found) break;
    std::vector<std::size_t>& from = (*groups)[wg];
    const std::vector<double>& seed = log_cost[from[wq]];
    const std::vector<double> rest = centre(from);
    std::vector<std::size_t> kept, moved;
    for (std::size_t k : from)
      (distance(log_cost[k], seed) < distance(log_cost[k], rest) || k == from[wq] ? moved : kept)
          .push_back(k);
    if (kept.empty()) break;
    from = std::move(kept);
    groups->push_back(std::move(moved));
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
    const Cluster& cluster = clusters_[u.cluster];
    const std::vector<double>& cost = cluster.row_cost;
    const int goal = model_.node(goals_[u.goal]);
    if (cluster.corridor) {
      std::vector<int> starts;
      for (int j : by_goal_[u.goal]) starts.push_back(model_.node(demos_[j].start()));
      u.order = MakeCorridorOrder(model_.graph(), goal, starts, cost, cluster.reach);
    } else {
      if (cost.empty() && model_.options().keep_goal_orders)
        u.order = model_.Order(goals_[u.goal]);
      else if (!cost.empty() && soft_)
        u.order = MakeSoftGoalOrder(model_.graph(), goal, cost);
      else
        u.order = MakeGoalOrder(model_.graph(), goal, cost);
    }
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
  if (at_targets && bound_)
    model_.solver().MonotoneValuesAtTargets(unit.order, b->ws, targets, &b->tvs, &b->bases);
  else if (at_targets)
    model_.solver().SolveBatchAtTargets(unit.order, b->ws, targets, &b->tvs, &b->bases);
  else
    model_.solver().SolveBatch(unit.order, b->ws, &b->svs, targets.empty() ? nullptr : &targets,
                               &b->bases);
  for (std::size_t c = 0; c < group.size(); ++c) {
    const std::size_t i = reps_[group[c]];
    const SolveSummary& summary = at_targets ? b->tvs[c].summary : b->svs[c].summary;
    sweeps_ += summary.sweeps;
    swept_ += static_cast<long long>(summary.sweeps) * unit.order->size();
    if (clusters_[unit.cluster].corridor) ++corridors_;
    // The work of the solve in sweeps of the whole map (a corridor's are a fraction of one).
    if (gi == 0)
      vector_sweeps_[group[c]] = std::max<int>(
          summary.sweeps > 0,
          static_cast<int>(std::lround(static_cast<double>(summary.sweeps) * unit.order->size() /
                                       model_.graph().num_nodes())));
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
    }
    if (expected_counts_) {  // the goal's starts together (their flows share the solution)
      std::vector<int> starts;
      for (int j : by_goal_[gi]) starts.push_back(demos_[j].start());
      std::vector<Visitation> flows = model_.ExpectedVisits(b->svs[c], starts, 1e-11, false);
      for (std::size_t k = 0; k < by_goal_[gi].size(); ++k)
        out_.expected_features[i][by_goal_[gi][k]] = std::move(flows[k].expected_features);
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
      // Sharded, this rank's share stands for the whole (the deal balances them).
      if (progress_ && omp_get_thread_num() == 0)
        progress_(std::min<long>(work_, d * ranks()), work_);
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
// or the next goal's first), then this unit's groups, its vectors in the order dealt. Sharded,
// a rank builds the orders of its own units only (the next goal's are dealt later: one built
// ahead in vain is dropped by Deal).
std::vector<BatchEvaluator::Task> BatchEvaluator::TasksOfGoal(std::size_t gi) {
  std::vector<Task> tasks;
  const std::size_t nc = clusters_.size();
  for (std::size_t c = 0; c < nc; ++c) {
    const std::size_t u = gi * nc + c;
    if (gi == 0 && c == 0 && !mine_[u].empty()) tasks.push_back({u, {}});
    const std::size_t next = u + 1;
    if (next < units_.size() && (units_[next]->goal != gi || !mine_[next].empty()))
      tasks.push_back({next, {}});
    if (mine_[u].empty()) continue;
    std::vector<Task> groups = GroupsOf(u, mine_[u]);
    units_[u]->pending = static_cast<int>(groups.size());
    for (auto& t : groups) tasks.push_back(std::move(t));
  }
  return tasks;
}

// The solves of goals [first_goal, end_goal) dealt over the ranks, the same deal on every rank.
// Each unit's representatives, in the given order, are cut into chunks of 4 x lanes (so that a
// rank's lanes stay full, as GroupsOf's groups keep them); the chunks, dearest first, go each to
// the rank with the least work so far (ties to the lowest rank). A chunk's work: the sweeps its
// vectors took at the first goal with `by_sweeps`, else its size. Alone, every solve is this
// process's.
void BatchEvaluator::Deal(std::size_t first_goal, std::size_t end_goal,
                          const std::vector<std::size_t>& order, bool by_sweeps) {
  struct Chunk {
    std::size_t unit;
    std::vector<std::size_t> reps;
    double work = 0;
    int rank = 0;
  };
  const std::size_t nc = clusters_.size(), size = 4 * SoftValueSolver::kBatchLanes;
  std::vector<Chunk> chunks;
  for (std::size_t gi = first_goal; gi < end_goal; ++gi)
    for (std::size_t c = 0; c < nc; ++c) {
      const std::size_t u = gi * nc + c;
      std::size_t in_chunk = size;
      for (std::size_t k : order) {
        if (cluster_of_[k] != c) continue;
        if (in_chunk == size) {
          chunks.push_back({u, {}, 0.0, 0});
          in_chunk = 0;
        }
        chunks.back().reps.push_back(k);
        chunks.back().work += by_sweeps ? std::max(1, vector_sweeps_[k]) : 1.0;
        ++in_chunk;
      }
    }
  std::vector<std::size_t> dearest(chunks.size());
  for (std::size_t q = 0; q < dearest.size(); ++q) dearest[q] = q;
  std::stable_sort(dearest.begin(), dearest.end(),
                   [&](std::size_t a, std::size_t b) { return chunks[a].work > chunks[b].work; });
  std::vector<double> load(ranks(), 0.0);
  for (std::size_t q : dearest) {
    const auto r = std::min_element(load.begin(), load.end()) - load.begin();
    load[r] += chunks[q].work;
    chunks[q].rank = static_cast<int>(r);
  }
  // This rank's representatives per unit; sharded, every rank's solves in unit order, as the
  // chunks were cut (what Exchange sends and reads).
  dealt_.assign(shards_ ? ranks() : 0, {});
  mine_.assign(units_.size(), {});
  for (const Chunk& ch : chunks)
    for (std::size_t k : ch.reps) {
      if (shards_) dealt_[ch.rank].push_back({ch.unit, k});
      if (ch.rank == rank()) mine_[ch.unit].push_back(k);
    }
  // An order built ahead for a unit that is not this rank's goes now.
  for (std::size_t u = first_goal * nc; u < end_goal * nc; ++u)
    if (mine_[u].empty()) units_[u]->order.reset();
}

// After a phase, every rank's results to every rank: ahead of them the rank's first failing goal
// (+1; 0: none) and its sweeps so far, then per solve dealt to it its demonstrations' log
// likelihoods (and expected counts), at the first goal its sweeps too. Errors then agree: the
// first failing goal of any rank is every rank's, and ThrowFirstError names the same vector.
void BatchEvaluator::Exchange(bool first_goal) {
  const std::size_t D = static_cast<std::size_t>(model_.map().num_features());
  auto pack = [&](const Item& item, std::vector<double>* v) {
    const std::size_t i = reps_[item.rep];
    if (first_goal) v->push_back(vector_sweeps_[item.rep]);
    for (int j : by_goal_[units_[item.unit]->goal]) {
      v->push_back(out_.log_likelihood[i][j]);
      if (!expected_counts_) continue;
      std::vector<double> mu = out_.expected_features[i][j];
      mu.resize(D, NAN);  // a failed solve's: the error below makes them unused
      v->insert(v->end(), mu.begin(), mu.end());
    }
  };
  std::vector<double> mine = {error_.empty() ? 0.0 : static_cast<double>(error_goal_) + 1.0,
                              static_cast<double>(sweeps_), static_cast<double>(swept_),
                              static_cast<double>(corridors_)};
  for (const Item& item : dealt_[rank()]) pack(item, &mine);
  const std::vector<std::vector<double>> all = shards_->AllGather(mine);
  all_sweeps_ = 0;
  all_swept_ = 0;
  all_corridors_ = 0;
  for (int r = 0; r < ranks(); ++r) {
    const std::vector<double>& v = all[r];
    if (v.size() < 4) throw Error("EvaluateBatch: rank " + std::to_string(r) + " sent no results");
    if (v[0] > 0) {
      const auto goal = static_cast<std::size_t>(v[0]) - 1;
      if (error_.empty() || goal < error_goal_) {
        error_goal_ = goal;
        error_ = "a solve on rank " + std::to_string(r) + " failed";  // ThrowFirstError's fallback
      }
    }
    all_sweeps_ += static_cast<long>(v[1]);
    all_swept_ += v[2];
    all_corridors_ += static_cast<long>(v[3]);
    if (r == rank()) continue;
    std::size_t p = 4;
    for (const Item& item : dealt_[r]) {
      const std::size_t i = reps_[item.rep];
      if (first_goal) vector_sweeps_[item.rep] = static_cast<int>(v.at(p++));
      for (int j : by_goal_[units_[item.unit]->goal]) {
        out_.log_likelihood[i][j] = v.at(p++);
        if (!expected_counts_) continue;
        out_.expected_features[i][j].assign(v.begin() + p, v.begin() + p + D);
        p += D;
      }
    }
    if (p != v.size())
      throw Error("EvaluateBatch: rank " + std::to_string(r) + " sent " + std::to_string(v.size()) +
                  " values, not " + std::to_string(p));
  }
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
  all_sweeps_ = 0;
  if (!goals_.empty()) {
    Deal(0, 1, order, false);
    RunTasks(TasksOfGoal(0));
    if (shards_) Exchange(true);
  }
  if (error_.empty() && goals_.size() > 1) {
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return vector_sweeps_[a] > vector_sweeps_[b];
    });
    Deal(1, goals_.size(), order, true);
    std::vector<Task> rest;
    for (std::size_t gi = 1; gi < goals_.size(); ++gi)
      for (auto& t : TasksOfGoal(gi)) rest.push_back(std::move(t));
    RunTasks(rest);
    if (shards_) Exchange(false);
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
  out_.sweeps = shards_ ? all_sweeps_ : sweeps_.load();
  out_.corridor_solves = shards_ ? all_corridors_ : corridors_.load();
  out_.swept_cells = shards_ ? all_swept_ : static_cast<double>(swept_.load());
  out_.orders = static_cast<long>(units_.size());
  return std::move(out_);
}
}  // namespace

BatchEvaluation EvaluateBatch(const RobotModel& model, const std::vector<std::vector<double>>& ws,
                              const std::vector<Demonstration>& demos, BatchQuantity quantity,
                              int threads,
                              const std::function<void(std::size_t, std::size_t)>& progress,
                              const std::vector<double>& base_costs, const Shards* shards) {
  return BatchEvaluator(model, ws, demos, quantity, threads, progress, base_costs, shards).Run();
}

}  // namespace rabrl
