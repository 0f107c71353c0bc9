#include "rabrl/soft_value_iteration.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <new>
#include <sstream>

#include "fork_join.h"
#include "rabrl/error.h"
#include "rabrl/vector_math.h"
#include "src/buffers.h"
#include "src/sweep_kernel.h"

namespace rabrl {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
const double kSqrt2 = std::sqrt(2.0);

// The solver's per-lane arrays start on a cache line: a lane group (8 doubles, 64 bytes) then
// never straddles two lines. malloc's 16-byte alignment split every load and store of the
// sweep in two (BM_SolveBatch/512: 769 -> 734 ms with the alignment).
template <class T>
struct LineAllocator {
  using value_type = T;
  LineAllocator() = default;
  template <class U>
  LineAllocator(const LineAllocator<U>&) {}
  T* allocate(std::size_t n) {
    const std::size_t bytes = (n * sizeof(T) + 63) / 64 * 64;
    void* p = std::aligned_alloc(64, bytes);
    if (!p) throw std::bad_alloc();
    AdviseHuge(p, bytes);
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t) { std::free(p); }
  template <class U>
  bool operator==(const LineAllocator<U>&) const {
    return true;
  }
  template <class U>
  bool operator!=(const LineAllocator<U>&) const {
    return false;
  }
};
template <class T>
using LineVector = std::vector<T, LineAllocator<T>>;
}  // namespace

const char* SweepScheduleToString(SweepSchedule s) {
  switch (s) {
    case SweepSchedule::kAlternating:
      return "alternating";
    case SweepSchedule::kForward:
      return "forward";
    case SweepSchedule::kJacobi:
      return "jacobi";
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

const char* SweepOrderToString(SweepOrder o) {
  switch (o) {
    case SweepOrder::kGeometric:
      return "geometric";
    case SweepOrder::kCost:
      return "cost";
    case SweepOrder::kSoft:
      return "soft";
  }
  return "?";
}

bool StringToSweepOrder(const std::string& text, SweepOrder* o) {
  for (auto v : {SweepOrder::kGeometric, SweepOrder::kCost, SweepOrder::kSoft})
    if (text == SweepOrderToString(v)) {
      *o = v;
      return true;
    }
  return false;
}

bool StringToSweepOrder(const std::string& text, bool maxent, SweepOrder* o) {
  if (text != "auto") return StringToSweepOrder(text, o);
  *o = maxent ? SweepOrder::kSoft : SweepOrder::kCost;
  return true;
}

bool SolverOptions::Validate(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (!(base_cost > 0.0) || !std::isfinite(base_cost)) return fail("base_cost must be > 0");
  if (!(tolerance > 0.0) || !std::isfinite(tolerance)) return fail("tolerance must be > 0");
  if (!(relative_tolerance >= 0.0) || !std::isfinite(relative_tolerance))
    return fail("relative_tolerance must be >= 0");
  if (max_sweeps < 1) return fail("max_sweeps must be >= 1");
  if (threads < 1) return fail("threads must be >= 1");
  if (ranges < 0) return fail("ranges must be >= 0");
  if (max_orders < 1 || max_orders > 64) return fail("max_orders must be in [1, 64]");
  if (!(corridor_stretch == 0.0 || corridor_stretch >= 1.0))
    return fail("corridor_stretch must be 0 (off) or >= 1");
  if (!(corridor_margin > 0.0) || !std::isfinite(corridor_margin))
    return fail("corridor_margin must be > 0");
  if (!(rebase_threshold >= 1e3 && rebase_threshold <= 1e300))
    return fail("rebase_threshold must be in [1e3, 1e300]");
  return true;
}

std::string SolveSummary::BriefReport() const {
  char buf[200];
  if (targets_only)
    std::snprintf(buf, sizeof buf,
                  "soft VI: converged at the target cells after %d sweeps, error bound %.2e nats "
                  "there (%.2e elsewhere)",
                  sweeps, target_error_bound, error_bound);
  else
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
    << "  relaxation      " << relaxation << " (scale of the over-relaxation; 0: plain GS)\n"
    << "  row-sum bound   " << row_sum_bound
    << (row_sum_bound < 1 ? " (< 1: convergence guaranteed)"
                          : " (>= 1: convergence not guaranteed a priori)")
    << "\n";
  return o.str();
}

std::string FormatWeights(const std::vector<std::string>& names, const std::vector<double>& w) {
  std::ostringstream o;
  o << "(";
  for (std::size_t k = 0; k < w.size(); ++k) {
    if (k) o << ", ";
    if (k < names.size())
      o << names[k];
    else
      o << 'w' << k;
    o << '=' << w[k];
  }
  o << ")";
  return o.str();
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

namespace {
// kappa_w = max over the free cells of r_w + b.
double KappaOf(const std::vector<double>& node_rewards, double base_cost) {
  double m = -kInf;
  for (double v : node_rewards) m = std::max(m, v);
  return m + base_cost;
}
}  // namespace

double SoftValueSolver::Kappa(const std::vector<double>& r) const {
  return KappaOf(r, options_.base_cost);
}

namespace {
// kappa_w - w . phi per distinct feature row, with the arithmetic of MotionGraph::Rewards per
// node, and kappa_w.
std::vector<double> RowCostsOf(const MotionGraph& graph, const std::vector<double>& w, double b,
                               double* kappa) {
  const int D = graph.num_features;
  if (static_cast<int>(w.size()) != D)
    throw Error("expected " + std::to_string(D) + " weights, got " + std::to_string(w.size()));
  const int rows = D > 0 ? static_cast<int>(graph.distinct_rows.size()) / D : 1;
  std::vector<double> r(rows);
  for (int k = 0; k < rows; ++k) {
    double s = 0.0;
    for (int j = 0; j < D; ++j)
      s += w[j] * graph.distinct_rows[static_cast<std::size_t>(k) * D + j];
    r[k] = s;
  }
  *kappa = KappaOf(r, b);
  for (double& c : r) c = *kappa - c;
  return r;
}
}  // namespace

std::vector<double> SoftValueSolver::RowCosts(const std::vector<double>& w, double* kappa,
                                              double base_cost) const {
  return RowCostsOf(graph_, w, base_cost > 0.0 ? base_cost : options_.base_cost, kappa);
}

namespace {

// %g, not std::to_string's fixed 6 decimals ("0.000000" for 1e-10).
std::string FormatNumber(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

[[noreturn]] void ThrowDiverged(const MotionGraph& graph, const std::vector<double>& w, double b,
                                const std::string& detail) {
  throw Error("soft value iteration diverged for w = " + FormatWeights(graph.feature_names, w) +
              " with base cost " + FormatNumber(b) + detail +
              ": the partition function is infinite (raise --base-cost)");
}

// One sweep over positions [lo, hi) of L lanes, read from `own` for targets in the range and
// from `other` outside it (the same array unless Split), written to dst; lanes with active = 0
// are not changed. The update of u(p) (in a forward sweep; a backward one swaps the roles of
// earlier and later neighbours):
//   s = sum over all t of g(p, e) u(t)       (the Gauss-Seidel value: earlier t already
//                                              updated in this sweep, later t not yet)
//   b = the same sum over the later t only
//   relax:  x = b / u(p),  f = relax[l] max(0, min(x (1 + x (1 + x)), 0.75 (1 - x))),
//           s <- max(s / 2, s + f (s - u(p)))   (fused multiply-adds in the kernel)
// with relax[l] the lane's scale (1, cut by the solver when the lane stalls). The fixed point
// is unchanged (s = u(p) there). Why f: f = x / (1 - x) gives u(p) = (s - b) / (1 - b / u(p)), the
// update that expects the later neighbours to move by the same ratio as p itself, which is what
// a smooth relative error does. Plain Gauss-Seidel carries such an error outward almost
// undamped and removes it slowly: in a 1-D chain a constant relative error E is still
// E (1 - (a/u)^k) k cells out after a sweep, and a/u is ~0.98 at b = 2. The linearised gain of
// the relaxed update on an error that alternates between p and its later neighbours is
// 2x / (1 - x), above 1 for x > 1/3, so past there f falls to 0 at x = 1 ((1 - x) / (1 + x)
// keeps that gain <= 1; 0.75 (1 - x) is close and needs no division). x (1 + x (1 + x)) is
// x / (1 - x) to third order. The s / 2 floor keeps u > 0 where the step would overshoot;
// kSweepCap keeps u finite until the solver re-bases.
// stats (4 x L): per lane the largest and the smallest (s - u) / u, the largest s, and 1 if
// some s was NaN (max does not carry a NaN along).
template <int L, bool Split>
void SweepRange(const GoalOrder& o, const double* factor_mant, const std::int32_t* factor_exp,
                const std::int32_t* ref_exp, const double* g, const double* active, int lo, int hi,
                bool backward, const double* relax, const double* own, const double* other,
                double* dst, double* stats_out) {
  static_assert(L == 1 || L == kSweepLanes, "the kernel has 1 or 8 lanes");
  // Highway, dispatched at run time, for 1 lane too: GCC left a generic lane loop scalar, and
  // one kernel keeps a lane's bits independent of L.
  SweepArgs a;
  a.offsets = o.offsets.data();
  a.first_later = o.first_later.data();
  a.targets = o.targets.data();
  a.kinds = o.move_kind.data();
  a.factor_mant = factor_mant;
  a.factor_exp = factor_exp;
  a.ref_exp = ref_exp;
  a.g = g;
  a.active = active;
  a.relax = relax;
  a.own = own;
  a.other = other;
  a.dst = dst;
  a.lo = lo;
  a.hi = hi;
  a.backward = backward;
  a.split = Split;
  SweepLanes(L, a, stats_out);
}

// m 2^e for m in [1, 2) and |e| <= kMoveExpLimit, on the exponent bits as the sweep kernel does:
// exact, and equal to std::ldexp(m, e).
double ScaleByPow2(double m, std::int32_t e) {
  std::uint64_t bits;
  std::memcpy(&bits, &m, sizeof bits);
  bits += static_cast<std::uint64_t>(static_cast<std::int64_t>(e)) << 52;
  std::memcpy(&m, &bits, sizeof bits);
  return m;
}

// exp(x) as m 2^k with m in [1, 2), also where exp(x) alone would underflow.
void SplitExp(double x, double* m, std::int32_t* k) {
  int e = 0;
  double f;
  if (x >= -700.0) {
    f = std::frexp(std::exp(x), &e);
  } else {
    const double q = std::floor(x / std::log(2.0));
    f = std::frexp(std::exp(x - q * std::log(2.0)), &e);
    e += static_cast<int>(q);
  }
  *m = 2.0 * f;
  *k = e - 1;
}

// The solver for reward vectors toward one goal, L (1 or 8) at a time in interleaved lanes.
// Lane l of every per-position array holds one vector (index * L + l), so the kernel runs over
// lanes with unit stride. With L = 8 and more vectors than lanes, a lane whose vector has
// converged takes the next one (after its results are copied out) instead of idling until the
// batch's slowest lane is done: the lanes' sweep counts differ by 1.3-1.4x in a batch. Every
// lane does exactly the arithmetic of a solve on its own (L = 1), in the same order, counting
// its own sweeps, so batched and single results are bit for bit equal. The alternating
// schedule sweeps all lanes in one direction, so there a new set of vectors starts only when
// every lane is free.
//
// Stages (Run): set-up (the constructor: inputs checked, each vector's move costs, thread
// ranges), the first lanes filled (FillFirstLanes: V0 by Prepare, per-lane state by StartLane),
// then per sweep: Sweep (all lanes, the residual and largest u per lane), TargetChanges, and per
// lane Converged (the stopping rules, the stall fallback), Retire (results out by FinishLane)
// or Advance (residual history, the relaxation's stall cut, Rebase); then Refill (free lanes take
// staged vectors).
template <int L>
class LaneSolver {
 public:
  LaneSolver(const MotionGraph& graph, const SolverOptions& options,
             const std::shared_ptr<const GoalOrder>& order_ptr,
             const std::vector<const std::vector<double>*>& ws, SoftValues* const* outs,
             const std::vector<int>* targets, TargetValues* target_outs,
             const std::vector<double>* base_costs);
  void Run();
  // V0 at the targets of every vector (MonotoneValuesAtTargets), L vectors per pass.
  void RunMonotone();

 private:
  // Per-thread buffers, reused across solves: fresh allocations cost more in page faults than
  // the arithmetic. staged_*: up to L vectors prepared together (V0's pass is vectorized over
  // lanes), waiting for a free lane. One lane's u and g are plain vectors, handed to the result
  // at the end instead of copied (a double cannot straddle a cache line anyway).
  using LaneBuffer = std::conditional_t<L == 1, std::vector<double>, LineVector<double>>;
  struct Workspace {
    LineVector<double> snapshot, staged_u;
    LaneBuffer u, u_next, g1;
    LineVector<std::int32_t> ref_exp, staged_j;
  };
  static Workspace& ThreadWorkspace() {
    thread_local Workspace w;
    return w;
  }
  // |J| stays below 2^28 so that J(p) - J(t) + E cannot overflow 32 bits: a cost-to-go of
  // 1.8e8 nats, far beyond any map's.
  static constexpr double kMaxRef = 268435456.0;  // 2^28

  double BaseOf(int i) const { return base_costs_ ? (*base_costs_)[i] : options_.base_cost; }
  void CheckInputs() const;
  void Prepare(const std::vector<int>& batch, std::int32_t* j_out, double* u_out);
  void StartLane(int l, int i);
  void MoveWeights(int l, double* g_out) const;
  void FinishLane(int l);
  void FillFirstLanes();
  void Sweep(double* res, double* umax);
  void TargetChanges(double* change, double* v) const;
  bool Converged(int l, double res, double umax, double target_change, double target_v);
  void HandleStall(int l, double res, int sweep);
  void Retire(int l);
  void Advance(int l, double res, double umax);
  void Rebase(int l);
  void Refill();

  const MotionGraph& graph_;
  const SolverOptions& options_;
  const std::shared_ptr<const GoalOrder>& order_ptr_;
  const GoalOrder& o_;
  const std::vector<const std::vector<double>*>& ws_;
  SoftValues* const* outs_;
  const std::vector<int>* targets_;
  TargetValues* target_outs_;
  const std::vector<double>* base_costs_;
  const int n_, m_, count_;
  const std::size_t nl_;
  const bool jacobi_, refill_;
  const double ln2_ = std::log(2.0);
  Workspace& buf_;
  LineVector<double>&snapshot_, &staged_u_;
  LaneBuffer &u_, &u_next_, &g1_;
  LineVector<std::int32_t>&ref_exp_, &staged_j_;
  int rows_ = 1, kinds_ = 2;
  // The move-cost table (kind x lane) of the vectors in the lanes, and each vector's kappa and
  // cost of entering each distinct row per unit length.
  std::vector<double> factor_mant_;
  std::vector<std::int32_t> factor_exp_;
  std::vector<double> kappa_;
  std::vector<std::vector<double>> uc_rows_;
  std::vector<double> move_cost_;  // Prepare's table of the vectors it prepares
  int ranges_ = 1;  // contiguous position ranges (SolverOptions::ranges): they fix the bits
  std::unique_ptr<ForkJoin> pool_;  // the threads that sweep them (SolverOptions::threads)
  std::vector<int> bounds_;
  std::vector<double> thread_stats_;
  int nt_ = 0;
  std::vector<double> target_old_;
  // Per lane: its vector (-1: free), its sweeps, its summary and its stopping-rule state. The
  // scale of the over-relaxation f (SweepRange), the smallest residual so far and the sweeps
  // since it last halved: the relaxed sweep is not guaranteed to contract, and on some maps a
  // mode that flips sign each sweep holds the residual near 1e-6 (drywatergulch: 210 sweeps
  // against 129 for plain Gauss-Seidel). A lane whose residual has not halved in 15 sweeps has
  // its scale cut to 0.7x, and below 0.2 to 0 (plain Gauss-Seidel, which contracts). 15: on
  // drywatergulch 87 and 75 sweeps (10: 85 and 70; never: 131 and 144), on London 61 (10: 112,
  // a natural plateau cut); the 512^2 posterior workload is the same for 10-20.
  int vec_[L], sweeps_[L], stalled_[L], since_best_[L];
  SolveSummary sum_[L];
  double r1_[L], r2_[L], active_[L], relax_scale_[L], best_res_[L];
  int next_ = 0, running_ = 0;
  std::vector<int> staged_;  // vectors in staged_u_ / staged_j_, by lane there
  std::size_t staged_taken_ = 0;
};

template <int L>
LaneSolver<L>::LaneSolver(const MotionGraph& graph, const SolverOptions& options,
                          const std::shared_ptr<const GoalOrder>& order_ptr,
                          const std::vector<const std::vector<double>*>& ws,
                          SoftValues* const* outs, const std::vector<int>* targets,
                          TargetValues* target_outs, const std::vector<double>* base_costs)
    : graph_(graph),
      options_(options),
      order_ptr_(order_ptr),
      o_(*order_ptr),
      ws_(ws),
      outs_(outs),
      targets_(targets),
      target_outs_(target_outs),
      base_costs_(base_costs),
      n_(o_.size()),
      m_(static_cast<int>(o_.targets.size())),
      count_(static_cast<int>(ws.size())),
      nl_(static_cast<std::size_t>(n_) * L),
      jacobi_(options.schedule == SweepSchedule::kJacobi),
      refill_(options.schedule != SweepSchedule::kAlternating),
      buf_(ThreadWorkspace()),
      snapshot_(buf_.snapshot),
      staged_u_(buf_.staged_u),
      u_(buf_.u),
      u_next_(buf_.u_next),
      g1_(buf_.g1),
      ref_exp_(buf_.ref_exp),
      staged_j_(buf_.staged_j) {
  CheckInputs();
  const int D = graph.num_features;
  rows_ = D > 0 ? static_cast<int>(graph.distinct_rows.size()) / D : 1;
  kinds_ = 2 * std::max(rows_, 1);
  factor_mant_.resize(static_cast<std::size_t>(kinds_) * L);
  factor_exp_.resize(static_cast<std::size_t>(kinds_) * L);
  kappa_.resize(count_);
  uc_rows_.resize(count_);
  move_cost_.resize(static_cast<std::size_t>(kinds_) * L);
  // The positions split into contiguous ranges of equal size (options.ranges, else one per
  // thread), each of at least 16384 (below that the per-sweep synchronisation costs more than
  // it saves: 128^2 took 0.011 s on 2 threads against 0.006 s on 1); threads deal them.
  ranges_ = options.RangesFor(n_);
  pool_ = std::make_unique<ForkJoin>(options.TeamFor(n_));  // no thread of its own for 1
  bounds_.resize(ranges_ + 1);
  for (int k = 0; k <= ranges_; ++k)
    bounds_[k] = 1 + static_cast<int>((static_cast<long>(n_ - 1) * k) / ranges_);
  thread_stats_.resize(4 * L * ranges_);
  nt_ = targets ? static_cast<int>(targets->size()) : 0;
  target_old_.resize(static_cast<std::size_t>(nt_) * L);
}

// Each vector's base cost b: the options' one, or its own (a rationality tau scales the whole
// cost field, tau (kappa - r) = (tau kappa) - tau r, i.e. weights tau w with base tau b).
template <int L>
void LaneSolver<L>::CheckInputs() const {
  if (base_costs_ && static_cast<int>(base_costs_->size()) != count_)
    throw Error("solver: one base cost per vector expected");
  for (int i = 0; i < count_; ++i)
    if (!(BaseOf(i) > 0.0) || !std::isfinite(BaseOf(i)))
      throw Error("solver: base cost must be > 0, got " + std::to_string(BaseOf(i)));
  for (int i = 0; i < count_; ++i)
    for (double x : *ws_[i])
      if (!std::isfinite(x))
        throw Error("reward vector w = " + FormatWeights(graph_.feature_names, *ws_[i]) +
                    " is not finite");
}

// V0 of up to L vectors (batch[k] in lane k; lanes past the batch repeat its first vector), as
// J and u into (j_out, u_out), L interleaved lanes: one forward pass of the soft Bellman
// equation restricted to earlier neighbours, i.e. the soft value over paths that approach the
// goal monotonically in the order. It bounds V from above (fewer paths) and already carries
// most of the path entropy, so the sweeps start close to the fixed point. Every position > 0
// has an earlier neighbour (its Dijkstra parent). The reference is then rounded up to a
// multiple of ln 2, V0 = J ln 2 with J an integer (u starts at exp(J ln 2 - V0) in [1, 2), so
// the first iterate is the same V), which makes
//   g(p, e) = exp(V0(p) - len uc(t) - V0(t)) = exp(-len uc(t)) 2^(J(p) - J(t))
// a table entry per (vector, target row, move length) times a power of two: the sweep builds
// it on the fly from integers (SweepLanes) instead of streaming a stored g, 8 bytes per edge
// and lane (100 MB per sweep for 8 lanes at 512^2), and a re-base is exact.
template <int L>
void LaneSolver<L>::Prepare(const std::vector<int>& batch, std::int32_t* j_out, double* u_out) {
  auto vector_of_lane = [&](int l) { return batch[l < static_cast<int>(batch.size()) ? l : 0]; };
  for (int l = 0; l < L; ++l)
    for (int k = 0; k < rows_; ++k)
      for (int diag = 0; diag < 2; ++diag)
        move_cost_[(2 * k + diag) * L + l] = (diag ? kSqrt2 : 1.0) * uc_rows_[vector_of_lane(l)][k];
  // V0 goes into u_out first (MonotonePass), then becomes J and u there (MonotoneReference).
  for (int l = 0; l < L; ++l) {
    j_out[l] = 0;
    u_out[l] = 0.0;
  }
  MonotoneArgs a;
  a.offsets = o_.offsets.data();
  a.first_later = o_.first_later.data();
  a.targets = o_.targets.data();
  a.kinds = o_.move_kind.data();
  a.move_cost = move_cost_.data();
  a.v0 = u_out;
  a.ref_exp = j_out;
  a.u = u_out;
  a.n = n_;
  if (!(MonotonePass(L, a) / ln2_ < kMaxRef - 1)) {
    int l = 0;
    for (std::size_t x = 0; x < nl_; ++x)
      if (!(std::abs(u_out[x]) / ln2_ < kMaxRef - 1)) {
        l = static_cast<int>(x % L);
        break;
      }
    throw Error(
        "soft value iteration: the cost-to-go of w = " +
        FormatWeights(graph_.feature_names, *ws_[vector_of_lane(l)]) +
        " leaves the solver's range (|V| > 1.8e8 nats); lower the weights' spread or the base "
        "cost");
  }
  MonotoneReference(L, a);
  for (int l = 0; l < L; ++l) u_out[l] = 1.0;
}

template <int L>
void LaneSolver<L>::StartLane(int l, int i) {
  vec_[l] = i;
  sweeps_[l] = 0;
  sum_[l] = SolveSummary{};
  sum_[l].row_sum_bound = 4.0 * std::exp(-BaseOf(i)) + 4.0 * std::exp(-kSqrt2 * BaseOf(i));
  r1_[l] = r2_[l] = kInf;
  relax_scale_[l] = !jacobi_ && options_.adaptive_relaxation ? 1.0 : 0.0;
  sum_[l].relaxation = relax_scale_[l];
  best_res_[l] = kInf;
  since_best_[l] = 0;
  stalled_[l] = 0;
  active_[l] = 1.0;
  for (int k = 0; k < rows_; ++k)
    for (int diag = 0; diag < 2; ++diag)
      SplitExp(-(diag ? kSqrt2 : 1.0) * uc_rows_[i][k], &factor_mant_[(2 * k + diag) * L + l],
               &factor_exp_[(2 * k + diag) * L + l]);
}

// The move weights g of lane l, for every edge (the goal's row is absorbing: weight 0), the
// bits the sweep builds.
template <int L>
void LaneSolver<L>::MoveWeights(int l, double* g_out) const {
  for (int e = o_.offsets[0]; e < o_.offsets[1]; ++e) g_out[e] = 0.0;
  auto position = [&](int p) {
    const std::int32_t jp = ref_exp_[p * L + l];
    for (int e = o_.offsets[p]; e < o_.offsets[p + 1]; ++e) {
      const std::size_t k = static_cast<std::size_t>(o_.move_kind[e]) * L + l;
      const std::int32_t x = factor_exp_[k] + jp - ref_exp_[o_.targets[e] * L + l];
      g_out[e] = ScaleByPow2(factor_mant_[k], std::clamp(x, -kMoveExpLimit, kMoveExpLimit));
    }
  };
  pool_->ParallelFor(1, n_, position);
}

// The results of the vector in lane l.
template <int L>
void LaneSolver<L>::FinishLane(int l) {
  if (target_outs_) {
    TargetValues& out = target_outs_[vec_[l]];
    out.weights = *ws_[vec_[l]];
    out.kappa = kappa_[vec_[l]];
    out.summary = sum_[l];
    out.values.resize(nt_);
    for (int k = 0; k < nt_; ++k) {
      const int t = (*targets_)[k];
      out.values[k] = ref_exp_[t * L + l] * ln2_ - std::log(u_[t * L + l]);  // SoftValues::value
    }
    return;
  }
  SoftValues& out = *outs_[vec_[l]];
  out.order = order_ptr_;
  out.weights = *ws_[vec_[l]];
  out.kappa = kappa_[vec_[l]];
  out.summary = sum_[l];
  // A solve that stopped at its target cells has no valid policy: it returns V only.
  const bool values_only = sum_[l].targets_only;
  out.reference.resize(n_);
  for (int p = 0; p < n_; ++p) out.reference[p] = ref_exp_[p * L + l] * ln2_;
  if constexpr (L == 1) {
    out.scale.swap(u_);  // the workspace takes the result's old buffers
  } else {
    out.scale.resize(n_);
    for (int p = 0; p < n_; ++p) out.scale[p] = u_[p * L + l];
  }
  // The move weights, for the policy: the sweep's g bit for bit.
  out.edge_weight.clear();
  out.policy_norm.clear();
  if (values_only) return;
  if constexpr (L == 1) {
    out.edge_weight.swap(g1_);
  } else {
    out.edge_weight.resize(m_);
    MoveWeights(l, out.edge_weight.data());
  }
  auto& norm = out.policy_norm;
  Reserve(norm, n_);
  norm.assign(n_, 1.0);
  auto position = [&](int p) {
    double z = 0.0;
    for (int e = o_.offsets[p]; e < o_.offsets[p + 1]; ++e)
      z += out.edge_weight[e] * out.scale[o_.targets[e]];
    norm[p] = z;
  };
  pool_->ParallelFor(1, n_, position);
}

// The first L vectors go straight into the lanes (the rest are staged L at a time by Refill).
template <int L>
void LaneSolver<L>::FillFirstLanes() {
  for (int i = 0; i < count_; ++i) uc_rows_[i] = RowCostsOf(graph_, *ws_[i], BaseOf(i), &kappa_[i]);
  std::vector<int> first;
  while (next_ < count_ && next_ < L) first.push_back(next_++);
  if constexpr (L == 1) Reserve(u_, nl_);
  u_.resize(nl_);
  ref_exp_.resize(nl_);
  Prepare(first, ref_exp_.data(), u_.data());
  for (int l = 0; l < L; ++l) {
    if (l < static_cast<int>(first.size())) {
      StartLane(l, first[l]);
    } else {
      StartLane(l, first[0]);  // a copy of lane 0 that is never updated
      vec_[l] = -1;
      active_[l] = 0.0;
    }
  }
  // One lane sweeps with g stored (SweepArgs::g), computed here and after each re-base.
  if constexpr (L == 1) {
    Reserve(g1_, m_);
    g1_.resize(m_);
    MoveWeights(0, g1_.data());
  }
  if (jacobi_) u_next_ = u_;
  if (ranges_ > 1 && !jacobi_) snapshot_.assign(nl_, 1.0);  // the goal's u = 1 is read from here
  running_ = next_;
}

// One sweep of every lane; per lane the largest |Delta V| (res) and the largest u.
template <int L>
void LaneSolver<L>::Sweep(double* res, double* umax) {
  // Per lane (SweepRange): the largest rise and fall of u relative to its old value, the
  // largest u, and whether some u was NaN.
  double stats[4 * L];
  for (double& v : stats) v = 0.0;
  // Only the alternating schedule looks at the parity, and there all lanes started together.
  int lane_sweep = 0;
  for (int l = 0; l < L; ++l)
    if (active_[l] != 0.0) lane_sweep = sweeps_[l] + 1;
  const bool backward =
      !jacobi_ && options_.schedule == SweepSchedule::kAlternating && lane_sweep % 2 == 0;
  const double* relax = !jacobi_ && options_.adaptive_relaxation ? relax_scale_ : nullptr;
  if (jacobi_) {
    for (int l = 0; l < L; ++l) u_next_[l] = 1.0;
    for (std::size_t i = L; i < nl_; ++i) u_next_[i] = u_[i];
  }
  const double* src = u_.data();
  double* dst = jacobi_ ? u_next_.data() : u_.data();
  if (ranges_ == 1) {
    SweepRange<L, false>(o_, factor_mant_.data(), factor_exp_.data(), ref_exp_.data(),
                         L == 1 ? g1_.data() : nullptr, active_, 1, n_, backward, relax, src, src,
                         dst, stats);
  } else {
    // Each thread sweeps its own range of positions in place and reads the other ranges
    // from a copy taken at the start of the sweep: race-free, and the same bits whatever
    // the timing (but not whatever the number of ranges). Ranges are dealt to the team's
    // threads (one inside an outer parallel region): the bits depend on the ranges only.
    if (!jacobi_)
      pool_->Deal(ranges_, [&](int k) {
        std::copy(u_.begin() + static_cast<std::ptrdiff_t>(bounds_[k]) * L,
                  u_.begin() + static_cast<std::ptrdiff_t>(bounds_[k + 1]) * L,
                  snapshot_.begin() + static_cast<std::ptrdiff_t>(bounds_[k]) * L);
      });
    pool_->Deal(ranges_, [&](int k) {
      double* r = &thread_stats_[static_cast<std::size_t>(k) * 4 * L];
      for (int l = 0; l < 4 * L; ++l) r[l] = 0.0;
      SweepRange<L, true>(o_, factor_mant_.data(), factor_exp_.data(), ref_exp_.data(),
                          L == 1 ? g1_.data() : nullptr, active_, bounds_[k], bounds_[k + 1],
                          backward, relax, src, jacobi_ ? src : snapshot_.data(), dst, r);
    });
    for (int k = 0; k < ranges_; ++k)
      for (int i = 0; i < 4 * L; ++i)
        stats[i] = i / L == 1 ? std::min(stats[i], thread_stats_[k * 4 * L + i])
                              : std::max(stats[i], thread_stats_[k * 4 * L + i]);
  }
  // The largest |Delta V| = |log(s / u)| per lane: a rise r bounds it by r, a fall x < 1 by
  // x / (1 - x). A NaN or inf anywhere makes res or umax inf or NaN.
  for (int l = 0; l < L; ++l) {
    const double fall = -stats[L + l];
    res[l] = std::max(stats[l], fall < 1.0 ? fall / (1.0 - fall) : kInf);
    if (stats[3 * L + l] != 0.0) res[l] = std::numeric_limits<double>::quiet_NaN();
    umax[l] = stats[2 * L + l];
  }
  if (jacobi_) u_.swap(u_next_);
}

// Per lane: the largest change at a target since target_old_ and the smallest |V| there, for
// the tolerance max(tolerance, relative_tolerance |V|) that target cells are held to.
template <int L>
void LaneSolver<L>::TargetChanges(double* change, double* v) const {
  for (int l = 0; l < L; ++l) {
    change[l] = 0.0;
    v[l] = kInf;
    for (int k = 0; k < nt_; ++k) {
      const int t = (*targets_)[k];
      const double a = target_old_[k * L + l], z = u_[t * L + l];
      change[l] = std::max(change[l], std::abs(z - a) / std::min(z, a));
      v[l] = std::min(v[l], std::abs(ref_exp_[t * L + l] * ln2_ - std::log(z)));
    }
  }
}

// The stopping rules after a sweep of lane l (the header's "Stopping rule" and "Target cells");
// throws on divergence.
template <int L>
bool LaneSolver<L>::Converged(int l, double res, double umax, double target_change,
                              double target_v) {
  SolveSummary& sl = sum_[l];
  const int sweep = ++sweeps_[l];
  sl.sweeps = sweep;
  sl.residual = res;
  if (!std::isfinite(res) || !std::isfinite(umax))
    ThrowDiverged(graph_, *ws_[vec_[l]], BaseOf(vec_[l]), "");
  bool done = false;
  if (res == 0.0) {
    sl.error_bound = 0.0;
    done = true;
  } else if (sweep >= 3) {
    // Trust the geometric estimate only once the updates are small (linear regime), both the
    // last one and the one q compares it with: a q measured from an early sweep, whose
    // residual falls by orders of magnitude per sweep, is far too small (docs/model.md). The
    // rate over the last two sweeps where the sweep two before was small, else over the last
    // one where the sweep before was (the first sweep's residual grows with the map: V0 is
    // far off somewhere in a large one).
    const bool two_small = r2_[l] < 1.0, last_small = r1_[l] < 1.0;
    const bool linear = two_small || last_small;
    const double q = !two_small && last_small ? res / r1_[l] : std::sqrt(res / r2_[l]);
    sl.contraction = q;
    if (q < 1.0 && res < 1e-3 && linear) {
      sl.error_bound = res * q / (1.0 - q);
      done = sl.error_bound <= options_.tolerance;
    }
    // Target cells only: their own last change, with the map-wide q (which carries the
    // slowest mode), once the map-wide residuals are below 1 nat. The 10x margin: without
    // it the bound was seen exceeded up to 2.5x (docs/benchmarks.md).
    if (!done && nt_ > 0 && q < 1.0 && res < 1.0 && linear) {
      sl.target_error_bound = target_change * q / (1.0 - q);
      if (sl.target_error_bound <=
          0.1 * std::max(options_.tolerance, options_.relative_tolerance * target_v)) {
        done = true;
        sl.targets_only = true;
        sl.error_bound = res * q / (1.0 - q);
      }
    }
    stalled_[l] = (q >= 0.9999) ? stalled_[l] + 1 : 0;
    if (!done && stalled_[l] >= 30 && res > 1e-3) HandleStall(l, res, sweep);
  }
  return done;
}

// A residual that has not shrunk for 30 sweeps: a move too dear to weigh, a stall of the
// over-relaxed sweep (fall back to plain Gauss-Seidel), or divergence.
template <int L>
void LaneSolver<L>::HandleStall(int l, double res, int sweep) {
  const std::vector<double>& w = *ws_[vec_[l]];
  SolveSummary& sl = sum_[l];
  const std::string detail = " (residual " + std::to_string(res) + " nats not shrinking after " +
                             std::to_string(sweep) + " sweeps)";
  // Moves dearer than a double's e^-700 are not divergence: V0 is then far above V in
  // cells whose monotone paths must cross such terrain, and u can rise by at most the
  // 1e300 cap per sweep (~690 nats), which reads as a residual that does not shrink.
  double cost_max = 0.0;
  for (double c : uc_rows_[vec_[l]]) cost_max = std::max(cost_max, kSqrt2 * c);
  if (cost_max > 700.0)
    throw Error("soft value iteration stalled for w = " + FormatWeights(graph_.feature_names, w) +
                detail + ": a move costs up to " + std::to_string(cost_max) +
                " nats, beyond the ~700 a solve can weigh against the others; lower "
                "the weights' spread, or mark impassable terrain as an obstacle");
  if (relax_scale_[l] > 0.0) {
    // A stall of the over-relaxed sweep is not divergence: plain Gauss-Seidel contracts
    // whenever Z is finite, so fall back to it and look again.
    relax_scale_[l] = 0.0;
    sl.relaxation = 0.0;
    stalled_[l] = 0;
  } else if (sl.row_sum_bound < 1.0) {
    // Every move costs at least b per unit length and 4 e^-b + 4 e^-(sqrt2 b) < 1: the
    // spectral radius is below 1, Z is finite and plain Gauss-Seidel converges (slowly
    // here); max_sweeps bounds it.
    stalled_[l] = 0;
  } else {
    ThrowDiverged(graph_, w, BaseOf(vec_[l]), detail);
  }
}

// Lane l's vector has converged: its results out, the lane free.
template <int L>
void LaneSolver<L>::Retire(int l) {
  SolveSummary& sl = sum_[l];
  sl.converged = true;
  if (!sl.targets_only) sl.target_error_bound = sl.error_bound;
  FinishLane(l);
  active_[l] = 0.0;
  vec_[l] = -1;
  --running_;
}

// Lane l goes on: the sweep limit, the residual history, the relaxation's stall cut, a re-base.
template <int L>
void LaneSolver<L>::Advance(int l, double res, double umax) {
  if (sweeps_[l] >= options_.max_sweeps)
    throw Error("soft value iteration did not converge for w = " +
                FormatWeights(graph_.feature_names, *ws_[vec_[l]]) + " in " +
                std::to_string(options_.max_sweeps) + " sweeps (residual " + std::to_string(res) +
                " nats); raise --base-cost");
  r2_[l] = r1_[l];
  r1_[l] = res;
  if (res < 0.5 * best_res_[l]) {
    best_res_[l] = res;
    since_best_[l] = 0;
  } else if (++since_best_[l] >= 15 && relax_scale_[l] > 0.0) {
    relax_scale_[l] = relax_scale_[l] * 0.7 < 0.2 ? 0.0 : relax_scale_[l] * 0.7;
    best_res_[l] = res;
    since_best_[l] = 0;
  }
  sum_[l].relaxation = relax_scale_[l];
  if (umax > options_.rebase_threshold) Rebase(l);
}

// Re-base: u = m 2^e with m in [1, 2) becomes J <- J - e, u <- m, V unchanged. Exact: u and g
// change by powers of two only, so the next sweep's products are the same bits scaled
// (SweepLanes).
// The exponent is read from the bits (frexp was a tenth of a solve's time): for a normal u,
// m = u with the exponent field of 1 and e - 1 = the field - 1023, as frexp gives; zero,
// subnormals and non-finite values go through frexp.
template <int L>
void LaneSolver<L>::Rebase(int l) {
  constexpr std::uint64_t kExpMask = 0x7ffULL << 52;
  for (int p = 1; p < n_; ++p) {
    double& u = u_[p * L + l];
    std::uint64_t bits;
    std::memcpy(&bits, &u, sizeof bits);
    const int field = static_cast<int>((bits & kExpMask) >> 52);
    int shift;  // e - 1
    if (field != 0 && field != 0x7ff) {
      shift = field - 1023;
      bits = (bits & ~kExpMask) | (1023ULL << 52);
      std::memcpy(&u, &bits, sizeof bits);
    } else {
      int e = 0;
      u = 2.0 * std::frexp(u, &e);
      shift = e - 1;
    }
    ref_exp_[p * L + l] -= shift;
    if (!(std::abs(ref_exp_[p * L + l]) < kMaxRef))
      ThrowDiverged(graph_, *ws_[vec_[l]], BaseOf(vec_[l]), "");
  }
  ++sum_[l].rebases;
  if (L == 1) MoveWeights(0, g1_.data());
}

// Free lanes take the next vectors, staged (V0 prepared) L at a time.
template <int L>
void LaneSolver<L>::Refill() {
  auto pending = [&] { return next_ < count_ || staged_taken_ < staged_.size(); };
  for (int l = 0; l < L && pending(); ++l) {
    if (vec_[l] >= 0) continue;
    if (staged_taken_ >= staged_.size()) {
      staged_.clear();
      staged_taken_ = 0;
      while (next_ < count_ && static_cast<int>(staged_.size()) < L) staged_.push_back(next_++);
      staged_u_.resize(nl_);
      staged_j_.resize(nl_);
      Prepare(staged_, staged_j_.data(), staged_u_.data());
    }
    const int s = static_cast<int>(staged_taken_++);
    for (std::size_t p = 0; p < static_cast<std::size_t>(n_); ++p) {
      u_[p * L + l] = staged_u_[p * L + s];
      ref_exp_[p * L + l] = staged_j_[p * L + s];
    }
    StartLane(l, staged_[s]);
    ++running_;
  }
}

template <int L>
void LaneSolver<L>::Run() {
  FillFirstLanes();
  while (running_ > 0) {
    for (int k = 0; k < nt_; ++k)
      for (int l = 0; l < L; ++l) target_old_[k * L + l] = u_[(*targets_)[k] * L + l];
    double res[L], umax[L], target_change[L], target_v[L];
    Sweep(res, umax);
    TargetChanges(target_change, target_v);
    bool freed = false;
    for (int l = 0; l < L; ++l) {
      if (active_[l] == 0.0) continue;
      if (Converged(l, res[l], umax[l], target_change[l], target_v[l])) {
        Retire(l);
        freed = true;
      } else {
        Advance(l, res[l], umax[l]);
      }
    }
    // Free lanes take the next vectors: at once (forward, Jacobi), or once all are free.
    if (freed && (refill_ || running_ == 0)) Refill();
  }
}

template <int L>
void LaneSolver<L>::RunMonotone() {
  for (int i = 0; i < count_; ++i) uc_rows_[i] = RowCostsOf(graph_, *ws_[i], BaseOf(i), &kappa_[i]);
  staged_u_.resize(nl_);
  staged_j_.resize(nl_);
  for (int first = 0; first < count_; first += L) {
    std::vector<int> batch;
    for (int i = first; i < std::min(count_, first + L); ++i) batch.push_back(i);
    Prepare(batch, staged_j_.data(), staged_u_.data());
    for (std::size_t l = 0; l < batch.size(); ++l) {
      TargetValues& out = target_outs_[batch[l]];
      out.weights = *ws_[batch[l]];
      out.kappa = kappa_[batch[l]];
      out.summary = SolveSummary{};
      out.values.resize(nt_);
      for (int k = 0; k < nt_; ++k) {
        const std::size_t x = static_cast<std::size_t>((*targets_)[k]) * L + l;
        out.values[k] = staged_j_[x] * ln2_ - std::log(staged_u_[x]);
      }
    }
  }
}

template <int L>
void SolveLanes(const MotionGraph& graph, const SolverOptions& options,
                const std::shared_ptr<const GoalOrder>& order_ptr,
                const std::vector<const std::vector<double>*>& ws, SoftValues* const* outs,
                const std::vector<int>* targets, TargetValues* target_outs = nullptr,
                const std::vector<double>* base_costs = nullptr) {
  LaneSolver<L>(graph, options, order_ptr, ws, outs, targets, target_outs, base_costs).Run();
}

// Values at targets only: converged (SolveBatchAtTargets) or the monotone start V0.
void TargetSolves(const MotionGraph& graph, const SolverOptions& options,
                  const std::shared_ptr<const GoalOrder>& order,
                  const std::vector<std::vector<double>>& weights,
                  const std::vector<int>& target_positions, std::vector<TargetValues>* out,
                  const std::vector<double>* base_costs, bool monotone) {
  out->resize(weights.size());
  std::vector<const std::vector<double>*> ws;
  for (const auto& w : weights) ws.push_back(&w);
  auto run = [&](auto&& solver) { monotone ? solver.RunMonotone() : solver.Run(); };
  if (weights.size() == 1)
    run(LaneSolver<1>(graph, options, order, ws, nullptr, &target_positions, out->data(),
                      base_costs));
  else if (!weights.empty())
    run(LaneSolver<SoftValueSolver::kBatchLanes>(graph, options, order, ws, nullptr,
                                                 &target_positions, out->data(), base_costs));
}

}  // namespace

void SoftValueSolver::Solve(const std::shared_ptr<const GoalOrder>& order,
                            const std::vector<double>& weights, SoftValues* out,
                            const std::vector<int>* target_positions) const {
  SolveLanes<1>(graph_, options_, order, {&weights}, &out, target_positions);
}

void SoftValueSolver::SolveBatch(const std::shared_ptr<const GoalOrder>& order,
                                 const std::vector<std::vector<double>>& weights,
                                 std::vector<SoftValues>* out,
                                 const std::vector<int>* target_positions,
                                 const std::vector<double>* base_costs) const {
  out->resize(weights.size());
  std::vector<const std::vector<double>*> ws;
  std::vector<SoftValues*> outs;
  for (std::size_t k = 0; k < weights.size(); ++k) {
    ws.push_back(&weights[k]);
    outs.push_back(&(*out)[k]);
  }
  if (weights.size() == 1)
    SolveLanes<1>(graph_, options_, order, ws, outs.data(), target_positions, nullptr, base_costs);
  else if (!weights.empty())
    SolveLanes<kBatchLanes>(graph_, options_, order, ws, outs.data(), target_positions, nullptr,
                            base_costs);
}

void SoftValueSolver::SolveBatchAtTargets(const std::shared_ptr<const GoalOrder>& order,
                                          const std::vector<std::vector<double>>& weights,
                                          const std::vector<int>& target_positions,
                                          std::vector<TargetValues>* out,
                                          const std::vector<double>* base_costs) const {
  TargetSolves(graph_, options_, order, weights, target_positions, out, base_costs, false);
}

void SoftValueSolver::MonotoneValuesAtTargets(const std::shared_ptr<const GoalOrder>& order,
                                              const std::vector<std::vector<double>>& weights,
                                              const std::vector<int>& target_positions,
                                              std::vector<TargetValues>* out,
                                              const std::vector<double>* base_costs) const {
  TargetSolves(graph_, options_, order, weights, target_positions, out, base_costs, true);
}

}  // namespace rabrl
