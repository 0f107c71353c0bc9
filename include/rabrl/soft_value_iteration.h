#pragma once
// Soft value iteration for the Maximum-Entropy robot model (paper Sec. III-C; docs/model.md).
//
// Move cost  c_w(s -> s') = l * (kappa_w - r_w(s')),  kappa_w = max_{free s} r_w(s) + b,
// soft cost-to-go  V(goal) = 0,  V(s) = -log sum_a exp(-c_w(s,a) - V(s')),
// so log Z_w(start, goal) = -V(start) and log P(xi | w) = -C_w(xi) + V(start). A rationality
// tau scales the whole field, tau (kappa_w - r_w): the weights tau w with base cost tau b, given
// per vector to SolveBatch / SolveBatchAtTargets.
//
// Numerics. V reaches thousands of nats, so it is never exponentiated directly. The solver
// carries V = V0 - log u: V0 = J ln 2 is a per-cell reference in log space (one pass of the
// soft-min over earlier neighbours in the order, an upper bound of V, rounded up to a multiple
// of ln 2, later re-based) and u = exp(V0 - V) a bounded correction, updated by
//   u(s) = sum_a g(s,a) u(s'),   g(s,a) = exp(V0(s) - c_w(s,a) - V0(s'))
//                                       = exp(-len (kappa - r(s'))) 2^(J(s) - J(s')),
// which is value iteration z = b + M z in a diagonally rescaled basis: 8 multiply-adds per cell
// per sweep instead of 8 exp and a log. The first factor of g is a small table per vector (by
// the target's feature row and the move's length), the second an exact power of two, so the
// sweep builds g on the fly. When u grows past 1e150 the reference is re-based, exactly
// (V0 <- V0 - e ln 2, u <- u 2^-e).
// Order. Cells are swept in order of geometric (unit-cost) distance from the goal, computed once
// per goal and shared by every reward vector; kForward (default) sweeps that order outward from
// the goal (Gauss-Seidel), kAlternating outward then inward, kJacobi is plain value iteration.
// SolveBatch runs reward vectors 8 at a time in interleaved SIMD lanes (Highway kernels, run-time
// dispatch), a lane taking the next vector as soon as its own has converged;
// SolverOptions::threads splits one solve's positions over threads.
//
// Sweep. Gauss-Seidel with a per-cell over-relaxation from the share of the cell's sum that
// comes from cells not yet updated in the sweep (SolverOptions::adaptive_relaxation; the math
// at SweepRange in soft_value_iteration.cpp, docs/model.md): 67 sweeps instead of 155 at 512^2.
//
// Stopping rule. After each sweep the residual r_k = max_s |Delta V(s)| and the contraction
// estimate q = sqrt(r_k/r_{k-2}) bound the remaining error by r_k q / (1 - q); the solve stops when
// that bound is below `tolerance` (default 1e-6 nats, far inside the 1e-4 absolute guarantee that
// docs/model.md states), q trusted only once r_k < 1e-3 and r_{k-2} < 1 (a q measured from an
// early sweep, while the residual falls by orders of magnitude per sweep, is far too small), or
// q = r_k / r_{k-1} where r_{k-2} is above 1 but r_{k-1} below (at 2048^2 the first sweep's
// residual is often above 1 somewhere far from the cells that matter).
// Divergence (an infinite partition function, spectral radius of M >= 1) shows as q >= 1: a stall
// of the over-relaxed sweep first falls back to plain Gauss-Seidel, and divergence is reported only
// where the row-sum bound does not already prove Z finite; it and a solve that does not converge in
// `max_sweeps` throw Error naming w.
//
// Target cells. Most cells converge long before the slowest (cheap pockets enclosed by costly
// terrain, where MaxEnt paths loop). When only V at some cells is needed, a solve given those
// cells stops when, at each of them, the last change d satisfies d q / (1 - q) <= tol / 10,
// tol = max(tolerance, relative_tolerance |V|) (the accuracy docs/model.md promises),
// q being the map-wide estimate above (which carries the slowest mode), trusted once the
// map-wide residuals it compares are below 1 nat: the same geometric-tail argument applied per
// cell.
#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "rabrl/motion_graph.h"

namespace rabrl {

enum class SweepSchedule { kAlternating, kForward, kJacobi };
const char* SweepScheduleToString(SweepSchedule s);
bool StringToSweepSchedule(const std::string& text, SweepSchedule* s);

// The position order of the posterior's batched solves (EvaluateBatch; GoalOrder has the why).
// kGeometric: one order per goal, by geometric distance. kCost: the reward vectors are grouped
// by how their costs rank the map's feature rows, and each group is swept in the order of the
// cost-to-go under its mean normalised costs, built, used and dropped per (goal, group).
// kSoft: as kCost, but groups are split by the costs themselves (not only their shape), and
// each is swept in the order of its soft cost-to-go (MakeSoftGoalOrder), which follows the
// soft-optimal paths where the cheapest path's order does not: at 2048^2 a full solve at tau
// = 2.83 takes 3 sweeps against 28-32 (docs/scale.md "Sweep order").
enum class SweepOrder { kGeometric, kCost, kSoft };
const char* SweepOrderToString(SweepOrder o);
bool StringToSweepOrder(const std::string& text, SweepOrder* o);
// `learn`'s names: those above, or "auto": kSoft for MaxEnt IRL (`maxent`), whose single solves
// each build their own order, kCost for the posterior, whose batches share orders and lanes
// (docs/scale.md "Sweep order"). False for any other text.
bool StringToSweepOrder(const std::string& text, bool maxent, SweepOrder* o);

struct SolverOptions {
  double base_cost = 2.0;   // b: the most preferred terrain costs b per cell length
  double tolerance = 1e-6;  // error bound on V at every cell, in nats
  // Target-cell solves (Solve with target_positions) are held to max(tolerance,
  // relative_tolerance |V|) at the targets: the guarantee docs/model.md states. Small, because
  // the likelihood is a difference, log P = -tau C(xi) + V(start), of two numbers of up to 1e5
  // nats whose difference is tens: at 1e-6 the noise (0.06 nats at |V| = 6e4) swamped the
  // tau quadrature's 1e-3; 1e-10 costs ~5% more sweeps on the 512^2 workload.
  double relative_tolerance = 1e-10;
  int max_sweeps = 20000;
  // kForward: measured 1.3-1.5x fewer sweeps than kAlternating on random terrain
  // (docs/benchmarks.md).
  SweepSchedule schedule = SweepSchedule::kForward;
  // Gauss-Seidel with a per-cell over-relaxation that expects the not-yet-updated neighbours
  // to move by the same ratio as the cell (soft_value_iteration.cpp, docs/model.md): 512^2
  // needs 64 sweeps instead of 155. false: plain Gauss-Seidel. Jacobi ignores it.
  bool adaptive_relaxation = true;
  // When the correction u passes this, the reference is re-based (exactly: u = m 2^e, m in
  // [1, 2), becomes m and V0 drops by e ln 2).
  // Any value in [1e3, 1e300] gives the same V to the tolerance; exposed so tests can force it.
  double rebase_threshold = 1e150;
  // Threads for one solve: each sweeps a contiguous range of positions in place and reads the
  // other ranges as they were at the start of the sweep (measured: 1.9x on 2 threads, 1% more
  // sweeps; docs/benchmarks.md). Results are deterministic for a given count, and differ from
  // the 1-thread result within the tolerance. Batches already run in parallel, one solve per
  // thread (EvaluateBatch), so this is for single large solves.
  int threads = 1;
  // The ranges one solve's positions are split into (each at least 16384 positions; the
  // threads deal them); 0: one per thread. The result depends on the ranges only, so a fixed
  // count gives the same bits on every thread count (`rabrl likelihood` gives one drive 2).
  int ranges = 0;
  // The ranges one solve of `positions` positions is split into, and the threads that sweep
  // them: ranges (else threads), at most one per 16384 positions; threads at most the ranges.
  // (The expected visits sweep their corridor on one thread: RobotModel::ExpectedVisits.)
  int RangesFor(int positions) const {
    return std::max(1, std::min(ranges > 0 ? ranges : threads, (positions - 1) / 16384));
  }
  int TeamFor(int positions) const { return std::max(1, std::min(threads, RangesFor(positions))); }
  // EvaluateBatch's orders (SweepOrder), and with kCost or kSoft the most groups per goal: each
  // is one order to build (~0.35 s at 1024^2, a solve's worth of sweeps of 8 lanes). Single
  // solves (RobotModel::Solve, OrderFor, MaxEnt IRL) with kCost sweep in the vector's own cost
  // order, built per solve (at 1024^2 `rabrl likelihood` took 3.7 s against 9.4 s in the goal's
  // geometric order: the flow converges faster too), with kSoft in its own soft order, with
  // kGeometric in the cached geometric one.
  SweepOrder sweep_order = SweepOrder::kGeometric;
  int max_orders = 3;  // 1-64 (Validate)
  // EvaluateBatch's likelihood solves (V at the starts only) of a vector whose corridor
  // (MakeCorridorOrder) has a stretch 1 / alpha of at most this are solved in that corridor
  // alone, its own order, one lane: at 1024^2 a rationality tau of 64 leaves 0.6-4% of the map
  // (a solve ~1/50 of the whole map's), tau 8 4-21%, tau 2 18-63% (docs/scale.md). The error
  // this adds to V is below e^-corridor_margin nats. 0: no corridors. Full solves (expected
  // counts, MaxEnt IRL) always sweep the whole map. 1.5 (tau >= 2.64 at b = 2) was 20-23%
  // faster than 1.2 at 2048^2 and as fast as 3.0 (docs/benchmarks.md).
  double corridor_stretch = 1.5;
  double corridor_margin = 30.0;
  // EvaluateBatch's geometric orders: true, from RobotModel::Order's cache (kept for the model's
  // life and reused by its later batches: the tau quadrature runs 3-6); false, built per batch
  // when first needed and dropped after the goal's last group, so that at most threads + 1 are
  // alive (the CLI's choice when the kept set would not fit: docs/scale.md).
  bool keep_goal_orders = true;
  // Returns false and says why when an option is out of range.
  bool Validate(std::string* error) const;
};

struct SolveSummary {
  int sweeps = 0;
  int rebases = 0;
  double residual = 0.0;       // max |Delta V| of the last sweep
  double error_bound = 0.0;    // estimated max |V - V*|
  double contraction = 0.0;    // estimated q
  double row_sum_bound = 0.0;  // 4 e^-b + 4 e^-(sqrt2 b): < 1 guarantees convergence
  bool converged = false;
  // Set when the solve was asked for target cells and stopped once they were accurate: V is
  // then within target_error_bound at the targets only (docs/model.md, "Target cells").
  bool targets_only = false;
  double target_error_bound = 0.0;
  // The scale of the adaptive over-relaxation at the end: 1 as configured, less where the lane
  // stalled and it was cut, 0 for plain Gauss-Seidel (SolverOptions::adaptive_relaxation).
  double relaxation = 0.0;
  std::string BriefReport() const;
  std::string FullReport() const;
};

// Reachable nodes of a goal, ordered by distance from it, with the motion graph relabelled by
// position so that sweeps stream through memory. Any such order gives the same fixed point (to
// the tolerance); the order sets how fast Gauss-Seidel gets there. Information flows outward
// along the order in one sweep and inward by about one cell per sweep, so a soft-optimal path
// that runs against the order costs sweeps. The geometric distance (unit move costs) is the
// default; with row_cost (one cost per MotionGraph::distinct_rows entry, > 0) the distance is the
// cost-to-go under those cell costs, and the optimal paths of a reward vector whose costs rank
// the rows alike run with the order (docs/model.md "Sweep order": at 2048^2 a vector's own cost
// order needs ~50 sweeps where the geometric one needs 90-340).
struct GoalOrder {
  int goal_node = -1;
  std::vector<int> node_of_pos;  // position 0 is the goal
  std::vector<int> pos_of_node;  // -1 when the goal cannot be reached from the node
  std::vector<int> offsets;      // CSR over positions
  std::vector<int> targets;      // edge -> target position
  // edge -> 2 x (the target's index in MotionGraph::distinct_rows) + diagonal: the move's cost
  // per lane comes from a table by this kind, so that no per-edge cost is stored per vector.
  std::vector<int> move_kind;
  // Per position p: its edges are sorted by target position, and the first edge toward a
  // later position (t > p) is first_later[p]; every p > 0 has an earlier neighbour.
  std::vector<int> first_later;
  int size() const { return static_cast<int>(node_of_pos.size()); }
  bool diagonal(int e) const { return (move_kind[e] & 1) != 0; }  // the kind's low bit
  // The move back along edge e of position p (moves are symmetric): found among the at most 8
  // moves of e's target rather than stored, which saves 4 bytes per edge (a quarter of an order
  // on the benchmark terrain) and a pass of scattered writes per build; only the expected visits
  // ask for it.
  int Reverse(int p, int e) const {
    const int t = targets[e];
    int r = offsets[t];
    while (targets[r] != p) ++r;
    return r;
  }
};
// `recycle`: an order no longer used anywhere else (its use_count is 1), whose buffers the new
// order takes over instead of fresh memory (at 1024^2 an order is ~80 MB, and the page faults
// of fresh memory cost ~10% of a `rabrl likelihood` run); ignored when it is shared or null.
std::shared_ptr<const GoalOrder> MakeGoalOrder(const MotionGraph& graph, int goal_node,
                                               const std::vector<double>& row_cost = {},
                                               std::shared_ptr<const GoalOrder> recycle = nullptr);
// The order of the soft cost-to-go (SweepOrder::kSoft): as MakeGoalOrder with row_cost, but a
// node's key is the soft value over its settled neighbours, -log sum exp(-len c(n) - key(n)),
// instead of the cheapest of them, so that the order is that of V0 in the same order (the
// solver's monotone start). The soft-optimal paths of a vector with these costs (not only
// costs of this shape: the key depends on their scale, the rationality) then run with the
// order almost everywhere, where a cost order leaves regions whose soft paths take a route
// the cheapest path does not (docs/scale.md "Sweep order").
std::shared_ptr<const GoalOrder> MakeSoftGoalOrder(
    const MotionGraph& graph, int goal_node, const std::vector<double>& row_cost,
    std::shared_ptr<const GoalOrder> recycle = nullptr);

// Corridors (docs/model.md "Corridors"). V at a start s depends, to a bound, only on the cells a
// path from s to the goal can cross without costing too much more than the cheapest one. With
// k(y) the cost of entering cell y per unit length (k >= k_min, the cheapest row), c(x, y) =
// len k(y), d_g the cost-to-go to the goal and d_s the cost from s (exact shortest paths under
// k), and theta* = 1.7627 the root of 4 e^-theta + 4 e^-(sqrt2 theta) = 1:
//   alpha = 1 - theta* / k_min  (in (0, 1) when k_min > theta*),
//   E     = {x : d_s(x) + d_g(x) <= D},  D = (d_g(s) + m) / alpha,
// the soft value V_E(s) of the solve restricted to E (every other cell an obstacle) satisfies
//   0 <= V_E(s) - V(s) <= log(1 + e^(V_E(s) - alpha D)) <= e^-m.
// Proof: u = e^(-alpha d_g) satisfies u(x) >= sum_y e^-c(x,y) u(y) off the goal (d_g(y) >=
// d_g(x) - c(x, y), and sum_y e^(-(1 - alpha) c(x,y)) <= 4 e^-theta* + 4 e^-(sqrt2 theta*) = 1),
// so Z = e^-V <= u everywhere; psi = e^(-alpha (D - d_s)) satisfies the same inequality
// (d_s(y) <= d_s(x) + c(x, y)) and psi >= u >= Z outside E, so it bounds the mass of the paths
// that leave E, Z(s) - Z_E(s) <= psi(s) = e^(-alpha D) <= e^(-m) e^(-d_g(s)) <= e^-m Z_E(s)
// (the cheapest path lies in E).
// A vector whose costs k_w differ from the order's costs k (a cluster's, or another rationality
// of the same terrain ranking): with rho = max over rows of k / k_w and rho' = max of k_w / k,
// d_g / rho and d_s / rho satisfy the triangle inequalities under k_w and d_w(s) <= rho' d_g(s),
// so the reach D = rho (rho' d_g(s) + m) / alpha_w (alpha_w from k_w's cheapest row) bounds
// that vector's error by e^-m in the corridor of k (CorridorReachFor).
// The order of E: the soft cost-to-go's, as MakeSoftGoalOrder's with row_cost, over the cells
// x with k(x) + min over starts (d_s(x) - D) <= 0, k(x) the soft key, moves out of them dropped.
// Since k <= d_g those hold E, and a solve over a superset of E is within the same bound. (k is
// a soft minimum over settled neighbours, at most their minimum; a cell of E settles with k <=
// d_g: its cheapest path's next cell y, d_g(y) <= d_g(x) - k_min, is settled a whole move of
// buckets earlier and gives k(x) <= d_g(x), or x is settled before y with k(x) below y's
// bucket's end, still below d_g(x).) In a soft order the posterior's corridor solves take 3
// sweeps where the cost order left 6-31 at tau = 2.83 (docs/scale.md "Sweep order").
// Built from an A* search from each start (heuristic k_min times the octile distance to the
// goal, continued until f = d_s + heuristic passes D, which settles every cell of E) and a
// search from the goal that expands those cells only (each cell of E has its cheapest path to
// the goal in E).
struct CorridorReport {
  long searched = 0;               // cells settled by the starts' searches
  std::vector<double> start_cost;  // per start, d_g(s) (inf when s cannot reach the goal)
  std::vector<double> reach;       // per start, D
};
// The stretch 1 / alpha of the corridor for row costs (per unit length, those the solver uses),
// +inf where k_min <= theta* (no corridor bounds the error then).
double CorridorStretch(const std::vector<double>& row_cost);
// The reach D = stretch d_g(s) + slack, in the units of the order's row costs.
struct CorridorReach {
  double stretch = 1.0, slack = 0.0;
};
// The reach that holds the error of V for costs `cost` to e^-margin in a corridor of the row
// costs `order_cost` (empty: `cost` itself): stretch rho rho' / alpha, slack rho m / alpha;
// stretch +inf where cost's cheapest row is at most theta*.
CorridorReach CorridorReachFor(const std::vector<double>& cost, double margin,
                               const std::vector<double>& order_cost = {});
// The order of the union of the starts' corridors under row_cost; throws Error where the
// reach's stretch is infinite.
std::shared_ptr<const GoalOrder> MakeCorridorOrder(const MotionGraph& graph, int goal_node,
                                                   const std::vector<int>& start_nodes,
                                                   const std::vector<double>& row_cost,
                                                   const CorridorReach& reach,
                                                   CorridorReport* report = nullptr);

struct SoftValues {
  std::shared_ptr<const GoalOrder> order;
  std::vector<double> weights;
  double kappa = 0.0;
  std::vector<double> reference;    // V0 per position (a multiple of ln 2)
  std::vector<double> scale;        // u per position
  std::vector<double> edge_weight;  // g per edge
  std::vector<double> policy_norm;  // sum_e g_e u(t_e) per position (normalises pi exactly)
  SolveSummary summary;

  double value(int pos) const;         // V at a position
  double ValueAtNode(int node) const;  // +inf when the goal is unreachable from node
  // pi(a|s) = exp(-c - V(s') + V(s)) for edge e leaving position p, normalised over the moves
  // of p so that it is a distribution exactly, not only to the solver's tolerance.
  double policy(int p, int e) const {
    return edge_weight[e] * scale[order->targets[e]] / policy_norm[p];
  }
};

// V of one reward vector at given positions only (SoftValueSolver::SolveBatchAtTargets).
struct TargetValues {
  std::vector<double> weights;
  double kappa = 0.0;
  std::vector<double> values;  // V at each target position, in the order given
  SolveSummary summary;
};

class SoftValueSolver {
 public:
  SoftValueSolver(const MotionGraph& graph, SolverOptions options);
  const SolverOptions& options() const { return options_; }
  // kappa_w = max over the map's free cells of r_w + b.
  double Kappa(const std::vector<double>& node_rewards) const;
  // The cost of entering a cell of each distinct feature row (MotionGraph::distinct_rows) per
  // unit length, kappa_w - w . phi, and kappa_w: the solver's own arithmetic, so vectors with
  // equal row costs have bit-identical solves. Throws Error when w has the wrong size.
  // base_cost > 0 replaces the options' b (a vector with its own base, as in SolveBatch).
  std::vector<double> RowCosts(const std::vector<double>& w, double* kappa,
                               double base_cost = 0.0) const;
  // Solves toward order->goal_node. Throws Error naming w on divergence or non-convergence.
  // With target_positions (positions of `order`), the solve may stop as soon as V is accurate
  // at those cells (summary.targets_only); the values elsewhere are then upper bounds that
  // have not converged, so use it only when V at the targets is all that is needed (the
  // likelihood of demonstrations starting there), never for policies or visitation: such a
  // result (summary.targets_only) has empty edge_weight and policy_norm.
  void Solve(const std::shared_ptr<const GoalOrder>& order, const std::vector<double>& weights,
             SoftValues* out, const std::vector<int>* target_positions = nullptr) const;
  // The same for many vectors toward one goal, kBatchLanes at a time in SIMD lanes, a lane
  // taking the next vector when its own converges (docs/benchmarks.md has the throughput against
  // one-by-one solves). (*out)[i] is bit for bit what Solve gives for weights[i].
  static constexpr int kBatchLanes = 8;
  // base_costs (one per vector) replace the options' b vector by vector: the cost field
  // tau (kappa_w - r_w) of a rationality tau is the weights tau w with base tau b.
  void SolveBatch(const std::shared_ptr<const GoalOrder>& order,
                  const std::vector<std::vector<double>>& weights, std::vector<SoftValues>* out,
                  const std::vector<int>* target_positions = nullptr,
                  const std::vector<double>* base_costs = nullptr) const;
  // V at target_positions only, for many vectors: what the likelihood of demonstrations needs,
  // without the per-position arrays of a SoftValues (at 512^2, 3.4 MB per vector to allocate
  // and fill). (*out)[i].values[k] is bit for bit SolveBatch's value(target_positions[k]).
  void SolveBatchAtTargets(const std::shared_ptr<const GoalOrder>& order,
                           const std::vector<std::vector<double>>& weights,
                           const std::vector<int>& target_positions, std::vector<TargetValues>* out,
                           const std::vector<double>* base_costs = nullptr) const;
  // V0 at target_positions, no sweeps: the soft value over the paths that approach the goal
  // monotonically in the order (the solver's start, one forward pass), an upper bound of V
  // (fewer paths) at about the cost of one sweep. summary.sweeps is 0 and converged false.
  void MonotoneValuesAtTargets(const std::shared_ptr<const GoalOrder>& order,
                               const std::vector<std::vector<double>>& weights,
                               const std::vector<int>& target_positions,
                               std::vector<TargetValues>* out,
                               const std::vector<double>* base_costs = nullptr) const;

 private:
  const MotionGraph& graph_;
  SolverOptions options_;
};

// Formats w as "(grass=-1, mud=0, asphalt=1)".
std::string FormatWeights(const std::vector<std::string>& names, const std::vector<double>& w);

}  // namespace rabrl
