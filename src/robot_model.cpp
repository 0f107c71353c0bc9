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

std::string CellText(const FeatureMap& map, int cell) {
  const Cell c = map.cell(cell);
  return "(col " + std::to_string(c.col) + ", row " + std::to_string(c.row) + ")";
}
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

BatchEvaluation EvaluateBatch(const RobotModel& model, const std::vector<std::vector<double>>& ws,
                              const std::vector<Demonstration>& demos, bool expected_counts,
                              int threads,
                              const std::function<void(std::size_t, std::size_t)>& progress,
                              const std::vector<double>& base_costs) {
  if (!base_costs.empty() && base_costs.size() != ws.size())
    throw Error("EvaluateBatch: one base cost per vector expected");
  auto base_of = [&](std::size_t i) {
    return base_costs.empty() ? model.options().base_cost : base_costs[i];
  };
  // Group demonstrations by goal: one solve per (vector, goal).
  std::vector<int> goals;
  std::vector<std::vector<int>> by_goal;
  for (std::size_t j = 0; j < demos.size(); ++j) {
    auto it = std::find(goals.begin(), goals.end(), demos[j].goal());
    if (it == goals.end()) {
      goals.push_back(demos[j].goal());
      by_goal.emplace_back();
      it = goals.end() - 1;
    }
    by_goal[it - goals.begin()].push_back(static_cast<int>(j));
  }
  // One distance order per goal (~0.1 s each at 512^2). The first two are built in parallel
  // before any solve; the others run as tasks behind the first goal's solves (below), where a
  // thread would otherwise wait for the last of those. The maxent likelihood needs V at the
  // demonstrations' starts only (positions per goal); expected counts need the policy
  // everywhere, hence full solves (no targets).
  if (threads <= 0) threads = omp_get_max_threads();
  std::vector<std::shared_ptr<const GoalOrder>> orders(goals.size());
  std::vector<std::vector<int>> starts(goals.size()), start_index(goals.size());
  auto build_order = [&](std::size_t gi) {
    orders[gi] = model.Order(goals[gi]);
    if (!expected_counts)
      for (int j : by_goal[gi]) {
        const int p = orders[gi]->pos_of_node[model.node(demos[j].start())];
        start_index[gi].push_back(p >= 0 ? static_cast<int>(starts[gi].size()) : -1);
        if (p >= 0) starts[gi].push_back(p);
      }
  };
  std::string error;
  std::mutex error_mutex;
  auto record = [&](const std::exception& e) {
    std::lock_guard<std::mutex> lock(error_mutex);
    if (error.empty()) error = e.what();
  };
  const std::size_t early = std::min<std::size_t>(goals.size(), 2);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (std::size_t gi = 0; gi < early; ++gi) {
    try {
      build_order(gi);
    } catch (const std::exception& e) {
      record(e);
    }
  }
  if (!error.empty()) throw Error(error);

  // The cost field of w is fixed by the costs of the distinct feature rows (the solver's own
  // RowCosts), so equal keys mean bit-identical solves.
  std::map<std::vector<double>, std::size_t> first_with_key;
  std::vector<std::size_t> reps, rep_of(ws.size());
  for (std::size_t i = 0; i < ws.size(); ++i) {
    double kappa;
    std::vector<double> key = model.solver().RowCosts(ws[i], &kappa, base_of(i));
    const auto [it, inserted] = first_with_key.emplace(std::move(key), i);
    if (inserted) reps.push_back(i);
    rep_of[i] = it->second;
  }
  BatchEvaluation out;
  out.distinct_vectors = static_cast<long>(reps.size());
  out.log_likelihood.assign(ws.size(), std::vector<double>(demos.size(), 0.0));
  if (expected_counts)
    out.expected_features.assign(ws.size(), std::vector<std::vector<double>>(demos.size()));
  // Tasks: (goal, group of distinct vectors), each one lane-batched solve (SolveBatch), in
  // which a lane takes the group's next vector as soon as its own has converged: `threads`
  // groups per goal (more for more than 64 vectors each), so that every thread has one. The longest
  // solves should start first, so that the group's end is not one slow vector alone in its lanes.
  // The first goal's groups deal the vectors in enumeration order; the sweeps each vector took
  // there (they correlate 0.7-0.8 across goals on the 512^2 workload) order and deal them for the
  // other goals. Every lane's result is its own single solve's, bit for bit, so the grouping
  // changes no output.
  const std::size_t lanes = SoftValueSolver::kBatchLanes;
  const long units = static_cast<long>(reps.size() * goals.size());
  std::vector<int> vector_sweeps(reps.size(), 0);
  std::atomic<long> done{0}, sweeps{0};
  struct Task {
    std::size_t goal;
    std::vector<std::size_t> vectors;  // indices into reps; none: build the goal's order
  };
  auto run = [&](const std::vector<Task>& tasks) {
#pragma omp parallel num_threads(threads)
    {
      std::vector<SoftValues> svs;
      std::vector<TargetValues> tvs;
      std::vector<std::vector<double>> chunk_ws;
      std::vector<double> chunk_bases;
#pragma omp for schedule(dynamic, 1)
      for (std::size_t t = 0; t < tasks.size(); ++t) {
        const std::size_t gi = tasks[t].goal;
        const std::vector<std::size_t>& chunk = tasks[t].vectors;
        if (chunk.empty()) {
          try {
            build_order(gi);
          } catch (const std::exception& e) {
            record(e);
          }
          continue;
        }
        try {
          chunk_ws.clear();
          chunk_bases.clear();
          for (std::size_t k : chunk) {
            chunk_ws.push_back(ws[reps[k]]);
            chunk_bases.push_back(base_of(reps[k]));
          }
          const std::vector<int>& targets = starts[gi];
          // The likelihood needs V at the starts only; expected counts need full solves.
          const bool at_targets = !expected_counts && !targets.empty();
          if (at_targets)
            model.solver().SolveBatchAtTargets(orders[gi], chunk_ws, targets, &tvs, &chunk_bases);
          else
            model.solver().SolveBatch(orders[gi], chunk_ws, &svs,
                                      targets.empty() ? nullptr : &targets, &chunk_bases);
          for (std::size_t c = 0; c < chunk.size(); ++c) {
            const std::size_t i = reps[chunk[c]];
            const SolveSummary& summary = at_targets ? tvs[c].summary : svs[c].summary;
            sweeps += summary.sweeps;
            if (gi == 0) vector_sweeps[chunk[c]] = summary.sweeps;
            for (std::size_t k = 0; k < by_goal[gi].size(); ++k) {
              const int j = by_goal[gi][k];
              if (!at_targets) {
                out.log_likelihood[i][j] = model.LogLikelihood(svs[c], demos[j]);
              } else {
                const int s = start_index[gi][k];
                out.log_likelihood[i][j] = model.LogLikelihood(
                    tvs[c].weights, tvs[c].kappa,
                    s >= 0 ? tvs[c].values[s] : std::numeric_limits<double>::infinity(), demos[j]);
              }
              if (expected_counts)
                out.expected_features[i][j] =
                    model.ExpectedVisits(svs[c], demos[j].start()).expected_features;
            }
          }
        } catch (const std::exception& e) {
          record(e);
        }
        const long d = (done += static_cast<long>(chunk.size()));
        if (progress && omp_get_thread_num() == 0) progress(d, units);
      }
    }
  };
  auto chunks_of = [&](std::size_t gi, const std::vector<std::size_t>& order) {
    // At least one group per thread (while each fills its lanes), and at most 64 vectors per
    // group, so that the progress callback (called per group) still moves on large spaces.
    constexpr std::size_t kMaxGroup = 64;
    const std::size_t groups = std::max<std::size_t>(
        {1, std::min<std::size_t>(threads, (order.size() + lanes - 1) / lanes),
         (order.size() + kMaxGroup - 1) / kMaxGroup});
    std::vector<Task> tasks(groups, Task{gi, {}});
    for (std::size_t k = 0; k < order.size(); ++k) tasks[k % groups].vectors.push_back(order[k]);
    return tasks;
  };
  std::vector<std::size_t> order(reps.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  if (!goals.empty()) {
    std::vector<Task> first = chunks_of(0, order);
    for (std::size_t gi = early; gi < goals.size(); ++gi) first.push_back({gi, {}});
    run(first);
  }
  if (error.empty() && goals.size() > 1) {
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return vector_sweeps[a] > vector_sweeps[b];
    });
    std::vector<Task> rest;
    for (std::size_t gi = 1; gi < goals.size(); ++gi)
      for (auto& t : chunks_of(gi, order)) rest.push_back(std::move(t));
    run(rest);
  }
  if (!error.empty()) throw Error(error);
  for (std::size_t i = 0; i < ws.size(); ++i)
    if (rep_of[i] != i) {
      out.log_likelihood[i] = out.log_likelihood[rep_of[i]];
      if (expected_counts) out.expected_features[i] = out.expected_features[rep_of[i]];
    }
  if (progress) progress(units, units);
  out.solves = units;
  out.sweeps = sweeps;
  return out;
}

}  // namespace rabrl
