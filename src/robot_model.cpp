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

std::shared_ptr<const GoalOrder> RobotModel::OrderFor(const std::vector<double>& w, int goal_cell,
                                                      double base_cost) const {
  if (options().sweep_order != SweepOrder::kCost) return Order(goal_cell);
  double kappa;
  return MakeGoalOrder(graph_, node(goal_cell), solver_.RowCosts(w, &kappa, base_cost));
}

SoftValues RobotModel::Solve(const std::vector<double>& w, int goal_cell) const {
  SoftValues v;
  solver_.Solve(OrderFor(w, goal_cell), w, &v);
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

// Into a table reused per thread: a fresh one (12 bytes x 8 slots per position, 77 MB at
// 1024^2) cost its page faults on every call.
void MakeInflowTable(const SoftValues& sv, ForkJoin& pool, InflowTable& in) {
  const GoalOrder& o = *sv.order;
  const int n = o.size();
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

// kEarlierMask[e][k]: 1 for the slots k < e, else 0. A multiply, not a branch per slot: the
// number of earlier slots varies from cell to cell, and the branches mispredicted.
constexpr auto kEarlierMask = [] {
  std::array<std::array<double, InflowTable::kSlots>, InflowTable::kSlots + 1> m{};
  for (int e = 0; e <= InflowTable::kSlots; ++e)
    for (int k = 0; k < e; ++k) m[e][k] = 1.0;
  return m;
}();

// kOneRange: the range owns every position (no neighbour is read from the copy), which drops
// the per-slot ownership test: the same arithmetic, 8 compares and selects fewer per cell.
template <bool kOneRange>
void SweepFlowImpl(const InflowTable& in, int n, FlowRange r, int start, bool backward,
                   double scale, double* d, double* res, double* dmax) {
  double rmax = 0.0, m = 0.0;
  const auto own_lo = static_cast<unsigned>(r.own_lo);
  const auto own_size = static_cast<unsigned>(r.own_hi - r.own_lo);
  auto update = [&](int p) {
    const std::size_t at = static_cast<std::size_t>(p) * InflowTable::kSlots;
    const double* mask = kEarlierMask[in.earlier[p]].data();
    double v[InflowTable::kSlots], not_updated[InflowTable::kSlots];
    for (int k = 0; k < InflowTable::kSlots; ++k) {
      const int t = in.neighbour[at + k];
      if constexpr (kOneRange) {
        v[k] = d[t] * in.probability[at + k];
        not_updated[k] = v[k] * mask[k];  // read only where scale > 0
      } else {
        const bool other = static_cast<unsigned>(t) - own_lo >= own_size;
        v[k] = d[t + (other ? n : 0)] * in.probability[at + k];
        not_updated[k] = other ? v[k] : v[k] * mask[k];
      }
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

void SweepFlow(const InflowTable& in, int n, FlowRange r, int start, bool backward, double scale,
               double* d, double* res, double* dmax) {
  if (r.own_lo == 0 && r.own_hi == n)
    SweepFlowImpl<true>(in, n, r, start, backward, scale, d, res, dmax);
  else
    SweepFlowImpl<false>(in, n, r, start, backward, scale, d, res, dmax);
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
  // This thread's table, by a reference that the pool's threads share (the name of a
  // thread_local would be their own).
  thread_local InflowTable table;
  InflowTable& in = table;
  MakeInflowTable(sv, pool, in);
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

}  // namespace rabrl
