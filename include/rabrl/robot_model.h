#pragma once
// The Maximum-Entropy robot model (Ziebart 2008; paper Eqs. 7-9; docs/model.md):
//   P(xi | w) = exp(-C_w(xi)) / Z_w(start, goal),
// over all 8-connected paths that leave the start and stop when they first reach the goal.
// Feature counts are length-weighted over entered cells, f(xi) = sum_moves l * phi(s'); the
// expected counts mu_w = E[f] come from exact expected visitation counts, and
//   d log P(xi | w) / dw = (f(xi) - mu_w) - (L(xi) - E[L]) phi(s*),
// with L the path length in cells and s* the free cell of largest reward (kappa_w moves with w).
// The demonstrator's rationality tau (rationality.h), P(xi | w, tau) ~ exp(-tau C_w(xi)), is the
// same model for the weights tau w with base cost tau b: pass those (EvaluateBatch takes a base
// cost per vector).
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <vector>

#include "rabrl/demonstration.h"
#include "rabrl/feature_map.h"
#include "rabrl/motion_graph.h"
#include "rabrl/random.h"
#include "rabrl/shards.h"
#include "rabrl/soft_value_iteration.h"

namespace rabrl {

// Expected visits D(s) of the policy pi_w from a start, by Gauss-Seidel on
// D(s') = [s' = start] + sum_{s != goal} D(s) pi(s -> s'), to a relative tolerance.
struct Visitation {
  std::vector<double> visits;             // per GoalOrder position
  double arrival = 0.0;                   // probability of reaching the goal (= 1 to tolerance)
  double expected_length = 0.0;           // E[L] in cells
  std::vector<double> expected_features;  // mu_w
  int sweeps = 0;
  int lanes = 1;  // starts whose flows were swept together with this one, itself included
};

struct DemoEvaluation {
  double log_likelihood = 0.0;  // log P(xi | w) (beta not applied)
  double log_partition = 0.0;   // log Z_w(start, goal) = -V(start)
  double cost = 0.0;            // C_w(xi)
  double length = 0.0;          // L(xi) in cells
  double expected_length = 0.0;
  std::vector<double> feature_counts, expected_feature_counts, gradient;
};

class RobotModel {
 public:
  RobotModel(const FeatureMap& map, SolverOptions options);
  const FeatureMap& map() const { return map_; }
  const MotionGraph& graph() const { return graph_; }
  const SolverOptions& options() const { return solver_.options(); }
  const SoftValueSolver& solver() const { return solver_; }

  // Node of a free map cell; throws Error for an obstacle.
  int node(int cell) const;
  // The goal ordering of a goal cell, cached (thread-safe).
  std::shared_ptr<const GoalOrder> Order(int goal_cell) const;
  // The order a single solve of w sweeps (SolverOptions::sweep_order): with kCost the goal's
  // cost-to-go order under w's own costs (base_cost > 0 replaces the options' b, as for a
  // rationality tau), built per call (in `recycle`'s buffers, as MakeGoalOrder); with
  // kGeometric Order(goal_cell).
  std::shared_ptr<const GoalOrder> OrderFor(
      const std::vector<double>& w, int goal_cell, double base_cost = 0.0,
      std::shared_ptr<const GoalOrder> recycle = nullptr) const;
  SoftValues Solve(const std::vector<double>& w, int goal_cell) const;
  // The expected visits D of the soft-optimal policy from start_cell, and mu_w and E[L] from
  // them, to relative_tolerance. Swept over the flow's corridor only (positions reached with at
  // least 1e-20 visits; the rest stay 0: docs/model.md), on one thread.
  Visitation ExpectedVisits(const SoftValues& values, int start_cell,
                            double relative_tolerance = 1e-11) const;
  // The same from several starts under one solution (drives sharing a goal), one Visitation
  // per start in their order (visits left empty without keep_visits). Starts whose corridors
  // mostly coincide (judged by the bands of their most likely paths: docs/model.md) sweep their
  // flows together, in lanes of up to 8 that read the policy once for all; a repeated start is
  // swept once. Each start's counts are within the tolerance of its own flow's, and depend on
  // the solution and the starts given only.
  std::vector<Visitation> ExpectedVisits(const SoftValues& values,
                                         const std::vector<int>& start_cells,
                                         double relative_tolerance = 1e-11,
                                         bool keep_visits = true) const;

  // f(xi), C_w(xi) and L(xi) of a cell path.
  std::vector<double> FeatureCounts(const std::vector<int>& cells) const;
  double PathCost(const std::vector<double>& w, const std::vector<int>& cells) const;
  // The same with kappa_w already known (from a SoftValues of the same w).
  double PathCost(const std::vector<double>& w, double kappa, const std::vector<int>& cells) const;
  // Full evaluation of one demonstration (likelihood, counts, gradient).
  DemoEvaluation Evaluate(const std::vector<double>& w, const Demonstration& demo) const;
  DemoEvaluation Evaluate(const SoftValues& values, const Demonstration& demo) const;
  // The same for several demonstrations toward the solution's goal, their flows swept together
  // (ExpectedVisits from several starts).
  std::vector<DemoEvaluation> Evaluate(const SoftValues& values,
                                       const std::vector<const Demonstration*>& demos) const;
  // log P(xi | w) from a solution toward the demonstration's goal (no visitation needed).
  double LogLikelihood(const SoftValues& values, const Demonstration& demo) const;
  // The same from V at the demonstration's start, toward its goal, for w (kappa_w known).
  double LogLikelihood(const std::vector<double>& w, double kappa, double v_start,
                       const Demonstration& demo) const;
  // A path sampled from pi_w, start cell to the goal of `values`.
  std::vector<int> SamplePath(const SoftValues& values, int start_cell, Rng& rng) const;

 private:
  const FeatureMap& map_;
  MotionGraph graph_;
  SoftValueSolver solver_;
  mutable std::mutex mutex_;
  mutable std::map<int, std::shared_ptr<const GoalOrder>> orders_;
};

// What EvaluateBatch computes per (vector, demonstration).
enum class BatchQuantity {
  kLogLikelihood,   // log P(xi_j | w_i): V at the starts
  kExpectedCounts,  // the same and mu_w(start_j, goal_j) (for the paper's Eq. 10): full solves
  // An upper bound of log P(xi_j | w_i) without a sweep: V0 - C(xi_j), V0 >= V the soft value
  // over paths monotone in the goal's order (SoftValueSolver::MonotoneValuesAtTargets).
  kLogLikelihoodBound,
};

// The posterior's workload: every demonstration under every reward vector, solving once per
// (vector, distinct goal), vectors spread over threads: log_likelihood[i][j] and, with
// kExpectedCounts, expected_features[i][j] (BatchQuantity). base_costs, when
// given, are one b per vector (the cost field tau (kappa_w - r_w) is ws[i] = tau w with base
// tau b; rationality.h).
//
// With `shards` (shards.h; every rank calls it with the same arguments), the (distinct vector,
// goal) solves are dealt over the ranks, balanced by the sweeps each vector took at the first
// goal, and every rank returns the whole result, bit for bit the single process's.
//
// Vectors whose move costs agree bit for bit on every cell (on a label map: vectors equal up to
// a common shift, or differing only in a feature without cells) have identical soft values,
// likelihoods and expected counts; they are solved once (`distinct_vectors`).
struct BatchEvaluation {
  std::vector<std::vector<double>> log_likelihood;
  std::vector<std::vector<std::vector<double>>> expected_features;
  long distinct_vectors = 0;
  long solves = 0;
  long sweeps = 0;
  long orders = 0;  // goal orders used, one per goal and cluster (SolverOptions::sweep_order)
  long corridor_solves = 0;  // solves swept in their own corridor (SolverOptions::corridor_stretch)
  double swept_cells = 0;    // positions swept over all solves (a corridor's sweep is its size)
};
// The peak memory of EvaluateBatch (and of MaxEnt IRL's solves), from the map and the job's
// shape, before any of it is allocated: the CLI refuses a job that will not fit (docs/scale.md has
// the formula and its check against measured peaks). Per free cell N, edge E (moves, ~7.5 N),
// cell C and feature D, in bytes:
//   map      C (4 D + 5)                        the feature layers, labels and obstacle mask
//   graph    4 C + N (12 + 8 D) + 5 E           the motion graph
//   orders   k (16 N + 8 E) + 12 N + 8 E        k goal orders alive at once, one being built
//   solver   t 192 N                            8 lanes x (u, J, and the next lanes' u, J)
//            + t (25 N + 8 E)                   the posterior's corridors: the search, and one
//                                               lane's solver buffers (a corridor <= the map)
//   values   t g (24 N + 8 E)                   full solves only (expected counts, MaxEnt):
//            + t (119 + 8 l) N                  each of the g vectors of a thread's group keeps
//                                               V, its move weights; the visitation table, with
//                                               l flow lanes (the most starts per goal, <= 8)
// with t threads and k = min(goals, t + 1) (EvaluateBatch drops a goal's order after its last
// group and builds the next one ahead; MaxEnt IRL keeps every goal's order: k = goals).
struct MemoryEstimate {
  double map = 0, graph = 0, orders = 0, solver = 0, values = 0;
  double total() const { return map + graph + orders + solver + values; }
  // "2.31 GiB (map 0.10, graph 0.40, goal orders 1.10, solver 0.60, values 0.11)"
  std::string Report() const;
};
// vectors: how many reward vectors the batch solves per goal (MaxEnt IRL: 1); goals: distinct
// demonstration goals; full_solves: expected counts or MaxEnt (every goal's order kept).
// Needs the map and its graph's size only (MotionGraph::SizeOf, counted once for several
// estimates), so it can run before the model is built.
// flow_lanes: the most drives sharing a goal (their flows are swept together, up to 8 lanes).
MemoryEstimate EstimateMemory(const FeatureMap& map, const MotionGraphSize& size, long vectors,
                              int goals, bool full_solves, bool keep_all_orders, int threads,
                              int flow_lanes = 1);

BatchEvaluation EvaluateBatch(const RobotModel& model, const std::vector<std::vector<double>>& ws,
                              const std::vector<Demonstration>& demos, BatchQuantity quantity,
                              int threads,
                              const std::function<void(std::size_t, std::size_t)>& progress = {},
                              const std::vector<double>& base_costs = {},
                              const Shards* shards = nullptr);

}  // namespace rabrl
