#include "rabrl/robot_model.h"

#include <omp.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <map>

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
// or t is the goal (which absorbs); slots in the order of t, so the first `earlier[p]` have
// t < p. Why a fixed width: a variable-length loop over the moves, with its mispredicted exits,
// took 16.4-18.4 ns per cell and sweep at 256^2, the fixed 8 slots with a tree sum and table
// masks 9.8-12.9 ns (docs/benchmarks.md).
struct InflowTable {
  static constexpr int kSlots = 8;
  std::vector<int> neighbour;
  std::vector<double> probability;
  std::vector<std::uint8_t> earlier;
};

InflowTable MakeInflowTable(const SoftValues& sv) {
  const GoalOrder& o = *sv.order;
  const int n = o.size();
  InflowTable in;
  in.neighbour.assign(static_cast<std::size_t>(n) * InflowTable::kSlots, 0);
  in.probability.assign(static_cast<std::size_t>(n) * InflowTable::kSlots, 0.0);
  in.earlier.assign(n, 0);
  for (int p = 1; p < n; ++p) {
    const std::size_t at = static_cast<std::size_t>(p) * InflowTable::kSlots;
    for (int e = o.offsets[p], k = 0; e < o.offsets[p + 1]; ++e, ++k) {
      const int t = o.targets[e];
      in.neighbour[at + k] = t;
      if (t > 0) in.probability[at + k] = sv.policy(t, o.reverse[e]);
    }
    in.earlier[p] = static_cast<std::uint8_t>(o.first_later[p] - o.offsets[p]);
  }
  return in;
}

// kSlotMask[c][k] = 1 for the first c slots: the moves from earlier positions.
constexpr auto MakeSlotMask() {
  std::array<std::array<double, InflowTable::kSlots>, InflowTable::kSlots + 1> m{};
  for (int c = 0; c <= InflowTable::kSlots; ++c)
    for (int k = 0; k < InflowTable::kSlots; ++k) m[c][k] = k < c ? 1.0 : 0.0;
  return m;
}
constexpr auto kSlotMask = MakeSlotMask();

double SlotSum(const double* v) {
  return ((v[0] + v[1]) + (v[2] + v[3])) + ((v[4] + v[5]) + (v[6] + v[7]));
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
  // The update gathers: D(p) = [p = s] + sum_t D(t) pi(t -> p).
  const InflowTable in = MakeInflowTable(sv);
  Visitation vis;
  auto& d = vis.visits;
  d.assign(n, 0.0);
  double r1 = std::numeric_limits<double>::infinity(), r2 = r1;
  const int max_sweeps = solver_.options().max_sweeps;
  bool converged = false;
  // With SolverOptions::adaptive_relaxation (the default) the flow gets the value sweep's
  // over-relaxation (its math at SweepRange in soft_value_iteration.cpp: x is the share of the
  // cell's sum from cells not yet updated in this sweep), with the same stall cut, and every
  // sweep runs backward, the way the flow runs (toward the goal, toward lower positions):
  // 238 -> 71 sweeps for a 512^2 start-to-centre flow, 1.8x faster (BM_ExpectedVisits), and
  // the paper likelihood's expected counts agree within 7e-12 relative. Without it, plain
  // Gauss-Seidel alternating backward and forward, as before.
  const bool relaxed = solver_.options().adaptive_relaxation;
  double scale = relaxed ? 1.0 : 0.0, best = std::numeric_limits<double>::infinity();
  int since_best = 0;
  for (int sweep = 1; sweep <= max_sweeps && !converged; ++sweep) {
    double res = 0.0, dmax = 0.0;
    const bool backward = relaxed || sweep % 2 == 1;
    // Branch-free, cells whose D is still 0 included: branches mispredict along the wavefront.
    auto update = [&](int p) {
      const std::size_t at = static_cast<std::size_t>(p) * InflowTable::kSlots;
      const double* earlier = kSlotMask[in.earlier[p]].data();
      double v[InflowTable::kSlots], not_updated[InflowTable::kSlots];
      for (int k = 0; k < InflowTable::kSlots; ++k) {
        v[k] = d[in.neighbour[at + k]] * in.probability[at + k];
        // From cells not yet updated in this sweep: the earlier ones when going backward.
        not_updated[k] = v[k] * (backward ? earlier[k] : 1.0 - earlier[k]);
      }
      double s = (p == sp ? 1.0 : 0.0) + SlotSum(v);
      const double old = d[p];
      // x is huge where old is 0 (or below 1e-300), which gives f = 0: no relaxation there.
      const double x = SlotSum(not_updated) / std::max(old, 1e-300);
      const double f = scale * std::max(0.0, std::min(x * (1 + x * (1 + x)), 0.75 * (1 - x)));
      s = std::max(0.5 * s, s + f * (s - old));
      res = std::max(res, std::abs(s - old));
      dmax = std::max(dmax, s);
      d[p] = s;
    };
    if (backward)
      for (int p = n - 1; p >= 1; --p) update(p);
    else
      for (int p = 1; p < n; ++p) update(p);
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
  const int D = graph_.num_features;
  vis.expected_features.assign(D, 0.0);
  for (int e = o.offsets[0]; e < o.offsets[1]; ++e)
    vis.arrival += d[o.targets[e]] * sv.policy(o.targets[e], o.reverse[e]);
  for (int p = 1; p < n; ++p) {
    if (d[p] == 0.0) continue;
    for (int e = o.offsets[p]; e < o.offsets[p + 1]; ++e) {
      const double flow = d[p] * sv.policy(p, e) * (o.diagonal[e] ? kSqrt2 : 1.0);
      vis.expected_length += flow;
      const double* phi =
          &graph_.features[static_cast<std::size_t>(o.node_of_pos[o.targets[e]]) * D];
      for (int k = 0; k < D; ++k) vis.expected_features[k] += flow * phi[k];
    }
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
// EvaluateBatch in stages (Run): demonstrations grouped by goal, the first goals' distance
// orders, one representative per distinct cost field, then tasks (goal, group of vectors) run
// in parallel: the first goal's groups (with the other goals' orders as tasks behind them),
// then the other goals' groups ordered by the sweeps each vector took at the first; last, the
// results copied to the vectors that share a cost field.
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
  struct Task {
    std::size_t goal;
    std::vector<std::size_t> vectors;  // indices into reps_; none: build the goal's order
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
  void BuildOrder(std::size_t gi);
  void BuildEarlyOrders();
  void FindDistinctCostFields();
  void SolveGroup(const Task& task, Buffers* b);
  void RunTasks(const std::vector<Task>& tasks);
  std::vector<Task> GroupsOf(std::size_t gi, const std::vector<std::size_t>& order) const;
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
  std::vector<std::shared_ptr<const GoalOrder>> orders_;
  // Per goal: the positions of its demonstrations' starts, and per demonstration its index
  // there (-1: the goal is unreachable from the start).
  std::vector<std::vector<int>> starts_, start_index_;
  std::size_t early_ = 0;  // goals whose orders are built before any solve
  std::vector<std::size_t> reps_, rep_of_;
  std::vector<int> vector_sweeps_;  // per representative, at the first goal
  long units_ = 0;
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
  orders_.resize(goals_.size());
  starts_.resize(goals_.size());
  start_index_.resize(goals_.size());
}

// The maxent likelihood needs V at the demonstrations' starts only (positions per goal);
// expected counts need the policy everywhere, hence full solves (no targets).
void BatchEvaluator::BuildOrder(std::size_t gi) {
  orders_[gi] = model_.Order(goals_[gi]);
  if (!expected_counts_)
    for (int j : by_goal_[gi]) {
      const int p = orders_[gi]->pos_of_node[model_.node(demos_[j].start())];
      start_index_[gi].push_back(p >= 0 ? static_cast<int>(starts_[gi].size()) : -1);
      if (p >= 0) starts_[gi].push_back(p);
    }
}

// One distance order per goal (~0.1 s each at 512^2). The first two are built in parallel
// before any solve; the others run as tasks behind the first goal's solves, where a thread would
// otherwise wait for the last of those.
void BatchEvaluator::BuildEarlyOrders() {
  early_ = std::min<std::size_t>(goals_.size(), 2);
  const std::size_t early = early_;
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads_)
  for (std::size_t gi = 0; gi < early; ++gi) {
    try {
      BuildOrder(gi);
    } catch (const std::exception& e) {
      Record(e, gi);
    }
  }
  if (!error_.empty()) ThrowFirstError();
}

// The cost field of w is fixed by the costs of the distinct feature rows (the solver's own
// RowCosts), so equal keys mean bit-identical solves.
void BatchEvaluator::FindDistinctCostFields() {
  std::map<std::vector<double>, std::size_t> first_with_key;
  rep_of_.resize(ws_.size());
  for (std::size_t i = 0; i < ws_.size(); ++i) {
    double kappa;
    std::vector<double> key = model_.solver().RowCosts(ws_[i], &kappa, BaseOf(i));
    const auto [it, inserted] = first_with_key.emplace(std::move(key), i);
    if (inserted) reps_.push_back(i);
    rep_of_[i] = it->second;
  }
  vector_sweeps_.assign(reps_.size(), 0);
  units_ = static_cast<long>(reps_.size() * goals_.size());
}

// One group of vectors toward one goal: a lane-batched solve, then each demonstration's
// log-likelihood (and expected counts) toward that goal.
void BatchEvaluator::SolveGroup(const Task& task, Buffers* b) {
  const std::size_t gi = task.goal;
  const std::vector<std::size_t>& group = task.vectors;
  b->ws.clear();
  b->bases.clear();
  for (std::size_t k : group) {
    b->ws.push_back(ws_[reps_[k]]);
    b->bases.push_back(BaseOf(reps_[k]));
  }
  const std::vector<int>& targets = starts_[gi];
  // The likelihood needs V at the starts only; expected counts need full solves.
  const bool at_targets = !expected_counts_ && !targets.empty();
  if (at_targets)
    model_.solver().SolveBatchAtTargets(orders_[gi], b->ws, targets, &b->tvs, &b->bases);
  else
    model_.solver().SolveBatch(orders_[gi], b->ws, &b->svs, targets.empty() ? nullptr : &targets,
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
        const int s = start_index_[gi][k];
        out_.log_likelihood[i][j] = model_.LogLikelihood(
            b->tvs[c].weights, b->tvs[c].kappa,
            s >= 0 ? b->tvs[c].values[s] : std::numeric_limits<double>::infinity(), demos_[j]);
      }
      if (expected_counts_)
        out_.expected_features[i][j] =
            model_.ExpectedVisits(b->svs[c], demos_[j].start()).expected_features;
    }
  }
}

void BatchEvaluator::RunTasks(const std::vector<Task>& tasks) {
#pragma omp parallel num_threads(threads_)
  {
    Buffers buffers;
#pragma omp for schedule(dynamic, 1)
    for (std::size_t t = 0; t < tasks.size(); ++t) {
      if (tasks[t].vectors.empty()) {
        try {
          BuildOrder(tasks[t].goal);
        } catch (const std::exception& e) {
          Record(e, tasks[t].goal);
        }
        continue;
      }
      try {
        SolveGroup(tasks[t], &buffers);
      } catch (const std::exception& e) {
        Record(e, tasks[t].goal);
      }
      const long d = (done_ += static_cast<long>(tasks[t].vectors.size()));
      if (progress_ && omp_get_thread_num() == 0) progress_(d, units_);
    }
  }
}

// Tasks: (goal, group of distinct vectors), each one lane-batched solve (SolveBatch), in which a
// lane takes the group's next vector as soon as its own has converged: `threads` groups per
// goal (more for more than 64 vectors each), so that every thread has one. The longest solves
// should start first, so that the group's end is not one slow vector alone in its lanes. The
// first goal's groups deal the vectors in enumeration order; the sweeps each vector took there
// (they correlate 0.7-0.8 across goals on the 512^2 workload) order and deal them for the
// other goals. Every lane's result is its own single solve's, bit for bit, so the grouping
// changes no output. At most 64 vectors per group, so that the progress callback (called per
// group) still moves on large spaces.
std::vector<BatchEvaluator::Task> BatchEvaluator::GroupsOf(
    std::size_t gi, const std::vector<std::size_t>& order) const {
  constexpr std::size_t kMaxGroup = 64;
  const std::size_t lanes = SoftValueSolver::kBatchLanes;
  const std::size_t groups =
      std::max<std::size_t>({1, std::min<std::size_t>(threads_, (order.size() + lanes - 1) / lanes),
                             (order.size() + kMaxGroup - 1) / kMaxGroup});
  std::vector<Task> tasks(groups, Task{gi, {}});
  for (std::size_t k = 0; k < order.size(); ++k) tasks[k % groups].vectors.push_back(order[k]);
  return tasks;
}

// Which vector a failing group names depends on how the vectors were dealt into groups, and so
// on the thread count. The first failing goal (the same whatever the threads) is solved again
// as one group in enumeration order, on this thread: its first failure is the message, the same
// for every thread count.
void BatchEvaluator::ThrowFirstError() {
  const std::size_t gi = error_goal_;
  if (reps_.empty() || out_.log_likelihood.empty()) throw Error(error_);  // an order failed
  std::vector<std::size_t> all(reps_.size());
  for (std::size_t k = 0; k < all.size(); ++k) all[k] = k;
  try {
    if (!orders_[gi]) BuildOrder(gi);
    Buffers b;
    SolveGroup(Task{gi, all}, &b);
  } catch (const std::exception& e) {
    throw Error(e.what());
  }
  throw Error(error_);
}

BatchEvaluation BatchEvaluator::Run() {
  GroupByGoal();
  BuildEarlyOrders();
  FindDistinctCostFields();
  out_.distinct_vectors = static_cast<long>(reps_.size());
  out_.log_likelihood.assign(ws_.size(), std::vector<double>(demos_.size(), 0.0));
  if (expected_counts_)
    out_.expected_features.assign(ws_.size(), std::vector<std::vector<double>>(demos_.size()));
  std::vector<std::size_t> order(reps_.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  if (!goals_.empty()) {
    std::vector<Task> first = GroupsOf(0, order);
    for (std::size_t gi = early_; gi < goals_.size(); ++gi) first.push_back({gi, {}});
    RunTasks(first);
  }
  if (error_.empty() && goals_.size() > 1) {
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return vector_sweeps_[a] > vector_sweeps_[b];
    });
    std::vector<Task> rest;
    for (std::size_t gi = 1; gi < goals_.size(); ++gi)
      for (auto& t : GroupsOf(gi, order)) rest.push_back(std::move(t));
    RunTasks(rest);
  }
  if (!error_.empty()) ThrowFirstError();
  // Vectors that share a cost field share its results.
  for (std::size_t i = 0; i < ws_.size(); ++i)
    if (rep_of_[i] != i) {
      out_.log_likelihood[i] = out_.log_likelihood[rep_of_[i]];
      if (expected_counts_) out_.expected_features[i] = out_.expected_features[rep_of_[i]];
    }
  if (progress_) progress_(units_, units_);
  out_.solves = units_;
  out_.sweeps = sweeps_;
  return std::move(out_);
}
}  // namespace

BatchEvaluation EvaluateBatch(const RobotModel& model, const std::vector<std::vector<double>>& ws,
                              const std::vector<Demonstration>& demos, bool expected_counts,
                              int threads,
                              const std::function<void(std::size_t, std::size_t)>& progress,
                              const std::vector<double>& base_costs) {
  return BatchEvaluator(model, ws, demos, expected_counts, threads, progress, base_costs).Run();
}

}  // namespace rabrl
