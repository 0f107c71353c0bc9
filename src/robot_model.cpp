#include "rabrl/robot_model.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdio>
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

std::shared_ptr<const GoalOrder> RobotModel::OrderFor(
    const std::vector<double>& w, int goal_cell, double base_cost,
    std::shared_ptr<const GoalOrder> recycle) const {
  if (options().sweep_order == SweepOrder::kGeometric) return Order(goal_cell);
  double kappa;
  const std::vector<double> cost = solver_.RowCosts(w, &kappa, base_cost);
  if (options().sweep_order == SweepOrder::kSoft)
    return MakeSoftGoalOrder(graph_, node(goal_cell), cost, std::move(recycle));
  return MakeGoalOrder(graph_, node(goal_cell), cost, std::move(recycle));
}

SoftValues RobotModel::Solve(const std::vector<double>& w, int goal_cell) const {
  SoftValues v;
  solver_.Solve(OrderFor(w, goal_cell), w, &v);
  return v;
}

namespace {
// The flow's state over the active positions (below), each under its number k: the order in
// which it became active, and after each Renumber the sweep's; k = 0 is a sentinel whose D
// stays 0. Per k: 8 slots (a cell has at most 8 moves, slots in the order of its moves), slot j
// holding the activation number of the j-th neighbour t (0 while t is inactive, where t is the
// goal, or the slot is empty) and pi(t -> p) (0 where t is the goal, which absorbs, or the slot
// is empty); `earlier`, the first slots whose t < p; `frontier`, a bit per slot whose t is
// inactive (and not the goal); the position, `reach`, and D of each of the flow's `lanes`
// (starts sharing the solution, hence the slots: ExpectedVisits). All of it is the corridor's
// size and contiguous; the sweep reads no map-sized array (a neighbour's activation number is
// in the slot, and the solution's arrays are read only where `reach` says a neighbour may
// become active). Why: indexed by position (D and the activation test), a 1024^2 flow took
// 59-122 ns per update in cache misses (docs/benchmarks.md "Expected visits by activation
// number"). Why a fixed width: a variable-length loop over the moves, with its mispredicted
// exits, took 16.4-18.4 ns per cell and sweep at 256^2, the fixed 8 slots with a tree sum and
// table masks 9.8-12.9 ns.
struct FlowState {
  static constexpr int kSlots = 8;
  int lanes = 1;
  std::vector<int> source;
  std::vector<double> probability;
  std::vector<std::uint8_t> earlier, frontier;
  std::vector<int> position;
  std::vector<double> d;  // lanes per number
  // The least D (of the largest lane) at which the flow along some frontier slot could reach
  // kFlowFloor (+inf when none): below it the frontier is not looked at, so that the corridor's
  // rim, whose neighbours never reach the floor, costs no reads of the solution's map-sized
  // arrays.
  std::vector<double> reach;

  void Reset(int lane_count) {
    lanes = lane_count;
    if (d.size() < position.size() * lanes) d.resize(position.size() * lanes);
  }
  void Reserve(int k) {  // grows by doubling, kept per thread
    if (static_cast<std::size_t>(k) < position.size()) return;
    const std::size_t size = std::max<std::size_t>(2 * position.size(), 1 << 13);
    source.resize(size * kSlots);
    probability.resize(size * kSlots);
    earlier.resize(size);
    frontier.resize(size);
    position.resize(size);
    d.resize(size * lanes);
    reach.resize(size);
  }
  double* lane_d(int k) { return &d[static_cast<std::size_t>(k) * lanes]; }
  const double* lane_d(int k) const { return &d[static_cast<std::size_t>(k) * lanes]; }
};

// Renumbers the active positions 1, 2, ... in the order of `list` (the sweep's), so that a sweep
// reads their rows front to back rather than in the order they became active. In place: each
// cycle of the permutation moves its rows along once (one pass, as costly as about a sweep),
// then every slot's source takes its neighbour's new number. `renumbered` receives each old
// number's new one (the caller follows the starts with it).
void Renumber(std::vector<std::pair<int, int>>& list, std::vector<int>& index, FlowState& f,
              std::vector<int>& renumbered) {
  constexpr int S = FlowState::kSlots;
  const int L = f.lanes;
  const int count = static_cast<int>(list.size()) + 1;  // and the sentinel, 0 -> 0
  renumbered.assign(count, 0);
  for (int i = 0; i < count - 1; ++i) renumbered[list[i].second] = i + 1;
  struct Row {
    int source[S];
    double probability[S];
    std::uint8_t earlier, frontier;
    int position;
    double reach;
    double d[8];  // ExpectedVisits' lanes are at most 8
  };
  auto load = [&](int k) {
    Row r;
    std::copy_n(&f.source[static_cast<std::size_t>(k) * S], S, r.source);
    std::copy_n(&f.probability[static_cast<std::size_t>(k) * S], S, r.probability);
    r.earlier = f.earlier[k];
    r.frontier = f.frontier[k];
    r.position = f.position[k];
    r.reach = f.reach[k];
    std::copy_n(f.lane_d(k), L, r.d);
    return r;
  };
  auto store = [&](int k, const Row& r) {
    std::copy_n(r.source, S, &f.source[static_cast<std::size_t>(k) * S]);
    std::copy_n(r.probability, S, &f.probability[static_cast<std::size_t>(k) * S]);
    f.earlier[k] = r.earlier;
    f.frontier[k] = r.frontier;
    f.position[k] = r.position;
    f.reach[k] = r.reach;
    std::copy_n(r.d, L, f.lane_d(k));
  };
  // New number j takes the row of old number list[j - 1].second; a cycle ends where it began.
  std::vector<char> done(count, 0);
  for (int first = 1; first < count; ++first) {
    if (done[first]) continue;
    const Row saved = load(first);
    int j = first;
    for (;;) {
      done[j] = 1;
      const int from = list[j - 1].second;
      if (from == first) {
        store(j, saved);
        break;
      }
      store(j, load(from));
      j = from;
    }
  }
  for (int k = 1; k < count; ++k) {
    for (int j = 0; j < S; ++j) {
      int& src = f.source[static_cast<std::size_t>(k) * S + j];
      src = renumbered[src];
    }
    index[f.position[k]] = k;
  }
  for (int i = 0; i < count - 1; ++i) list[i].second = i + 1;
}

// A flow below this many expected visits into a position is not followed there (the position
// stays inactive, D = 0). Every inactive position's inflow is then below 8 x kFlowFloor, and
// the flow left out is at most 8 kFlowFloor per position (7e-14 visits in all on a 1024^2 map),
// against a flow of 1 from the start: far inside the flow's 1e-11 relative tolerance.
constexpr double kFlowFloor = 1e-20;

// FlowState::reach of position p with these frontier bits: kFlowFloor over the largest
// pi(p -> t) among them, lowered by 1e-9 so that rounding never hides a slot whose test
// D pi >= kFlowFloor would pass.
double Reach(const SoftValues& sv, int p, unsigned bits) {
  double most = 0.0;
  for (; bits != 0; bits &= bits - 1)
    most = std::max(most, sv.policy(p, sv.order->offsets[p] + std::countr_zero(bits)));
  return most > 0.0 ? kFlowFloor / most * (1.0 - 1e-9) : std::numeric_limits<double>::infinity();
}

// Makes position p active as number k: its slots, and its number in the slots of its active
// neighbours (whose frontier bit for p it clears). The slot of p among t's moves is that of
// t's move back to p.
void Activate(const SoftValues& sv, int p, int k, std::vector<int>& index, FlowState& f) {
  const GoalOrder& o = *sv.order;
  f.Reserve(k);
  index[p] = k;
  f.position[k] = p;
  std::fill_n(f.lane_d(k), f.lanes, 0.0);
  const std::size_t at = static_cast<std::size_t>(k) * FlowState::kSlots;
  std::uint8_t frontier = 0;
  int j = 0;
  for (int e = o.offsets[p]; e < o.offsets[p + 1]; ++e, ++j) {
    const int t = o.targets[e];
    f.source[at + j] = 0;
    if (t == 0) {
      f.probability[at + j] = 0.0;
      continue;
    }
    const int r = o.Reverse(p, e);
    f.probability[at + j] = sv.policy(t, r);
    const int kt = index[t];
    if (kt < 0) {
      frontier |= static_cast<std::uint8_t>(1u << j);
    } else {
      const int back = r - o.offsets[t];
      f.source[at + j] = kt;
      f.source[static_cast<std::size_t>(kt) * FlowState::kSlots + back] = k;
      f.frontier[kt] &= static_cast<std::uint8_t>(~(1u << back));
    }
  }
  for (; j < FlowState::kSlots; ++j) {
    f.source[at + j] = 0;
    f.probability[at + j] = 0.0;
  }
  f.earlier[k] = static_cast<std::uint8_t>(o.first_later[p] - o.offsets[p]);
  f.frontier[k] = frontier;
  f.reach[k] = Reach(sv, p, frontier);
}

// kEarlierMask[e][k]: 1 for the slots k < e, else 0. A multiply, not a branch per slot: the
// number of earlier slots varies from cell to cell, and the branches mispredicted.
constexpr auto kEarlierMask = [] {
  std::array<std::array<double, FlowState::kSlots>, FlowState::kSlots + 1> m{};
  for (int e = 0; e <= FlowState::kSlots; ++e)
    for (int k = 0; k < e; ++k) m[e][k] = 1.0;
  return m;
}();

// The flow's update of active number k in each of L lanes (over-relaxed Gauss-Seidel,
// backward): with SolverOptions::adaptive_relaxation the value sweep's over-relaxation (its
// math at SweepRange in soft_value_iteration.cpp: x is the share of the cell's sum from cells
// not yet updated in this sweep, the earlier ones); without it (scale 0) plain Gauss-Seidel.
// Lane l's start is number start[l]. The slots (neighbours, pi) are read once for all lanes;
// each lane's arithmetic is the one-lane flow's, in the same order, so one lane's bits do not
// depend on L. Branch-free; the lane loops vectorize.
template <int L>
[[gnu::always_inline]] inline void FlowUpdate(const FlowState& f, int k, const int* start,
                                              const double* scale, double* out) {
  constexpr int S = FlowState::kSlots;
  const std::size_t at = static_cast<std::size_t>(k) * S;
  const double* mask = kEarlierMask[f.earlier[k]].data();
  double v[S][L], not_updated[S][L];
  for (int j = 0; j < S; ++j) {
    const double* dt = &f.d[static_cast<std::size_t>(f.source[at + j]) * L];  // lanes == L
    const double pi = f.probability[at + j];
    for (int l = 0; l < L; ++l) {
      v[j][l] = dt[l] * pi;
      not_updated[j][l] = v[j][l] * mask[j];  // read only where scale > 0
    }
  }
  const double* old = &f.d[static_cast<std::size_t>(k) * L];
  for (int l = 0; l < L; ++l) {
    const double sum =
        ((v[0][l] + v[1][l]) + (v[2][l] + v[3][l])) + ((v[4][l] + v[5][l]) + (v[6][l] + v[7][l]));
    const double later =
        ((not_updated[0][l] + not_updated[1][l]) + (not_updated[2][l] + not_updated[3][l])) +
        ((not_updated[4][l] + not_updated[5][l]) + (not_updated[6][l] + not_updated[7][l]));
    const double s = (k == start[l] ? 1.0 : 0.0) + sum;
    // x is huge where old is 0 (or below 1e-300), which gives f = 0: no relaxation there.
    const double x = later / std::max(old[l], 1e-300);
    const double r = scale[l] * std::max(0.0, std::min(x * (1 + x * (1 + x)), 0.75 * (1 - x)));
    out[l] = std::max(0.5 * s, s + r * (s - old[l]));
  }
}

// The updates of 2, 4 and 8 lanes, compiled for AVX2 beside the baseline x86-64 and chosen at
// run time (GCC's function multiversioning, an ifunc): the lane loops vectorize 4 wide instead
// of 2. AVX2 without FMA, so no multiply-add is fused and every CPU computes the one-lane flow's
// bits.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define RABRL_FLOW_TARGETS __attribute__((target_clones("avx2", "default")))
#else
#define RABRL_FLOW_TARGETS
#endif
RABRL_FLOW_TARGETS void FlowUpdate2(const FlowState& f, int k, const int* start,
                                    const double* scale, double* out) {
  FlowUpdate<2>(f, k, start, scale, out);
}
RABRL_FLOW_TARGETS void FlowUpdate4(const FlowState& f, int k, const int* start,
                                    const double* scale, double* out) {
  FlowUpdate<4>(f, k, start, scale, out);
}
RABRL_FLOW_TARGETS void FlowUpdate8(const FlowState& f, int k, const int* start,
                                    const double* scale, double* out) {
  FlowUpdate<8>(f, k, start, scale, out);
}
#undef RABRL_FLOW_TARGETS

// One lane's stopping rule and stall cut (the value solver's): its residual's history.
struct LaneRule {
  double r1 = std::numeric_limits<double>::infinity(), r2 = r1;
  double scale = 0.0, best = std::numeric_limits<double>::infinity();
  int since_best = 0;
  bool converged = false;

  void After(int sweep, double res, double dmax, bool grew, double tol) {
    if (!grew && res <= tol * dmax * 1e-3) converged = true;
    if (!grew && sweep >= 3) {
      const double q = std::sqrt(res / r2);
      if (q < 1.0 && res * q / (1.0 - q) <= tol * dmax) converged = true;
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
};

// The flows from L distinct start positions under one solution (ExpectedVisits' math), swept
// together: the union of their corridors is active, every lane updated at every active position.
// Fills each lane's Visitation (visits only with keep_visits).
template <int L>
void LaneFlows(const SoftValues& sv, const MotionGraph& graph, const std::vector<int>& starts,
               double relative_tolerance, const SolverOptions& so, bool keep_visits,
               Visitation* out) {
  const GoalOrder& o = *sv.order;
  const int n = o.size();
  const int lanes = static_cast<int>(starts.size());  // <= L; lanes past it have no start
  // This thread's buffers, kept: they grow to the largest corridor they have held.
  thread_local FlowState f;
  thread_local std::vector<int> index;  // per position: its activation number, -1 if none
  thread_local std::vector<int> scratch;
  index.assign(n, -1);
  f.Reset(L);
  int renumbered_at = 1;
  int start[L];
  std::fill_n(start, L, -1);  // no number: the lane's source term is 0
  f.Reserve(0);
  std::fill_n(f.lane_d(0), L, 0.0);  // the sentinel
  int num_active = 1;
  using Entry = std::pair<int, int>;  // (position, activation number)
  std::vector<Entry> list;            // the active positions, descending
  std::vector<Entry> later;   // activated above the sweep's current position: from the next sweep
  std::vector<Entry> joined;  // activated below it: swept in this sweep (a max-heap)
  std::vector<Entry> swept;   // this sweep's positions, in sweep order (descending)
  auto activate = [&](int p, int current) {
    const int k = num_active++;
    Activate(sv, p, k, index, f);
    if (p < current) {
      joined.emplace_back(p, k);
      std::push_heap(joined.begin(), joined.end());
    } else {
      later.emplace_back(p, k);
    }
  };
  for (int l = 0; l < lanes; ++l) {  // swept first, in the first sweep
    start[l] = num_active;
    activate(starts[l], n);
  }
  // With adaptive relaxation (the default) 238 -> 71 sweeps for a 512^2 start-to-centre flow,
  // 1.8x faster (BM_ExpectedVisits), and the paper likelihood's expected counts agree within
  // 7e-12 relative. Without it, plain backward Gauss-Seidel.
  LaneRule rule[L];
  double scale[L];
  for (int l = 0; l < L; ++l) {
    rule[l].scale = so.adaptive_relaxation ? 1.0 : 0.0;
    rule[l].converged = l >= lanes;
  }
  bool converged = false;
  int sweeps = 0;
  for (int sweep = 1; sweep <= so.max_sweeps && !converged; ++sweep) {
    double res[L], dmax[L];
    for (int l = 0; l < L; ++l) {
      res[l] = dmax[l] = 0.0;
      scale[l] = rule[l].scale;
    }
    swept.clear();
    std::size_t i = 0;
    while (i < list.size() || !joined.empty()) {
      Entry en;
      if (!joined.empty() && (i == list.size() || joined.front().first > list[i].first)) {
        en = joined.front();
        std::pop_heap(joined.begin(), joined.end());
        joined.pop_back();
      } else {
        en = list[i++];
      }
      swept.push_back(en);
      const auto [p, k] = en;
      double s[L];
      if constexpr (L == 1)
        FlowUpdate<1>(f, k, start, scale, s);
      else if constexpr (L == 2)
        FlowUpdate2(f, k, start, scale, s);
      else if constexpr (L == 4)
        FlowUpdate4(f, k, start, scale, s);
      else
        FlowUpdate8(f, k, start, scale, s);
      double* d = &f.d[static_cast<std::size_t>(k) * L];
      double most = 0.0;
      for (int l = 0; l < L; ++l) {
        res[l] = std::max(res[l], std::abs(s[l] - d[l]));
        dmax[l] = std::max(dmax[l], s[l]);
        d[l] = s[l];
        most = std::max(most, s[l]);
      }
      // Activate the inactive neighbours some lane's flow reaches (Activate clears their bits).
      if (most >= f.reach[k]) {
        for (unsigned bits = f.frontier[k]; bits != 0; bits &= bits - 1) {
          const int e = o.offsets[p] + std::countr_zero(bits);
          if (most * sv.policy(p, e) >= kFlowFloor) activate(o.targets[e], p);
        }
        f.reach[k] = Reach(sv, p, f.frontier[k]);
      }
    }
    // The next sweep's list: this one's, and the positions activated above it.
    std::sort(later.begin(), later.end(), std::greater<Entry>());
    list.resize(swept.size() + later.size());
    std::merge(swept.begin(), swept.end(), later.begin(), later.end(), list.begin(),
               std::greater<Entry>());
    const bool grew = !later.empty();
    later.clear();
    // Sweep order in memory: when the corridor has doubled since the last renumbering, and
    // when it has stopped growing (by more than a sixteenth since then).
    const int count = num_active - 1;
    if (count >= 2 * renumbered_at || (!grew && count > renumbered_at + renumbered_at / 16)) {
      Renumber(list, index, f, scratch);
      for (int l = 0; l < lanes; ++l) start[l] = scratch[start[l]];
      renumbered_at = count;
    }
    sweeps = sweep;
    converged = true;
    for (int l = 0; l < lanes; ++l) {
      if (!std::isfinite(res[l])) throw Error("expected visitation diverged");
      // A lane stays converged; sweeping it on (for its batch-mates) only refines it.
      if (!rule[l].converged) rule[l].After(sweep, res[l], dmax[l], grew, relative_tolerance);
      converged = converged && rule[l].converged;
    }
  }
  if (!converged) throw Error("expected visitation did not converge");
  const int D = graph.num_features;
  for (int l = 0; l < lanes; ++l) {
    Visitation& vis = out[l];
    vis.sweeps = sweeps;
    vis.lanes = lanes;
    auto lane_d = [&](int p) {
      const int k = index[p];
      return k < 0 ? 0.0 : f.lane_d(k)[l];
    };
    if (keep_visits) {
      vis.visits.assign(n, 0.0);
      for (const auto& [p, k] : list) vis.visits[p] = f.lane_d(k)[l];
    }
    vis.arrival = 0.0;
    for (int e = o.offsets[0]; e < o.offsets[1]; ++e)
      vis.arrival += lane_d(o.targets[e]) * sv.policy(o.targets[e], o.Reverse(0, e));
    // mu and E[L], over the active positions in increasing order (the others have D = 0).
    std::vector<double> sum(D + 1, 0.0);
    for (auto it = list.rbegin(); it != list.rend(); ++it) {
      const int p = it->first;
      const double dp = f.lane_d(it->second)[l];
      if (dp == 0.0) continue;
      for (int e = o.offsets[p]; e < o.offsets[p + 1]; ++e) {
        const double flow = dp * sv.policy(p, e) * (o.diagonal(e) ? kSqrt2 : 1.0);
        sum[D] += flow;
        const double* phi =
            &graph.features[static_cast<std::size_t>(o.node_of_pos[o.targets[e]]) * D];
        for (int k = 0; k < D; ++k) sum[k] += flow * phi[k];
      }
    }
    vis.expected_features.assign(sum.begin(), sum.begin() + D);
    vis.expected_length = sum[D];
  }
}

// What an update of L lanes costs against a one-lane update, L = 1 .. 8 (the 2-, 4- and 8-lane
// kernels; BM_ExpectedVisitsLanes at 512^2 with starts 4 cells apart: 1.76, 2.45 and 2.3-3.4).
constexpr std::array<double, 9> kLaneCost = {0, 1, 1.8, 2.5, 2.5, 3.5, 3.5, 3.5, 3.5};

// The band of the most likely path from position p toward the goal, taken among the moves to
// earlier positions (so it ends at the goal in fewer than p moves): the blocks of 8 x 8 cells it
// enters and their 8 neighbours (a band about 24 cells wide), as sorted block numbers.
std::vector<int> LikelyBand(const MotionGraph& graph, const FeatureMap& map, const SoftValues& sv,
                            int p) {
  constexpr int kBlock = 8;
  const GoalOrder& o = *sv.order;
  const int bw = (map.width() + kBlock - 1) / kBlock + 2;  // a margin of one block each side
  std::vector<int> band;
  int last = -1;
  while (true) {
    const Cell c = map.cell(graph.cell_of_node[o.node_of_pos[p]]);
    const int block = (c.row / kBlock + 1) * bw + c.col / kBlock + 1;
    if (block != last)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) band.push_back(block + dy * bw + dx);
    last = block;
    if (p == 0) break;
    int best = o.offsets[p];
    for (int e = o.offsets[p] + 1; e < o.first_later[p]; ++e)
      if (sv.policy(p, e) > sv.policy(p, best)) best = e;
    p = o.targets[best];
  }
  std::sort(band.begin(), band.end());
  band.erase(std::unique(band.begin(), band.end()), band.end());
  return band;
}

// Which distinct start positions sweep their flows together, in lanes of at most 8. Lanes sweep
// the union of their corridors, so a batch pays off only where the corridors mostly coincide.
// The band of each start's most likely path stands in for its corridor. For each start not yet
// placed (the leader, in the order given), the others not yet placed are ranked by the share
// of their band inside the leader's (ties by order); of the leader and the first m - 1 of them,
// m = 1 .. 8, the batch kept is the one of least cost per drive, kLaneCost[m] x |union of the
// bands| / sum of the bands' sizes, if that is below 1 (each flow alone); else the leader runs
// alone. The batches depend on the solution and the positions alone, so a start's flow has the
// same bits whatever the threads or shards.
std::vector<std::vector<int>> FlowBatches(const MotionGraph& graph, const FeatureMap& map,
                                          const SoftValues& sv, const std::vector<int>& positions) {
  const int count = static_cast<int>(positions.size());
  if (count == 1) return {{0}};
  std::vector<std::vector<int>> bands;
  for (int p : positions) bands.push_back(LikelyBand(graph, map, sv, p));
  std::vector<char> placed(count, 0);
  std::vector<std::vector<int>> batches;
  std::vector<int> common, merged;
  for (int i = 0; i < count; ++i) {
    if (placed[i]) continue;
    placed[i] = 1;
    std::vector<std::pair<double, int>> ranked;  // (-share inside the leader's band, j)
    for (int j = i + 1; j < count; ++j) {
      if (placed[j]) continue;
      common.clear();
      std::set_intersection(bands[i].begin(), bands[i].end(), bands[j].begin(), bands[j].end(),
                            std::back_inserter(common));
      ranked.emplace_back(-static_cast<double>(common.size()) / bands[j].size(), j);
    }
    std::sort(ranked.begin(), ranked.end());
    std::vector<int> cover = bands[i];
    double sizes = static_cast<double>(bands[i].size()), best = 1.0;
    std::size_t take = 0;
    for (std::size_t m = 0; m < ranked.size() && m < 7; ++m) {
      const std::vector<int>& b = bands[ranked[m].second];
      merged.clear();
      std::set_union(cover.begin(), cover.end(), b.begin(), b.end(), std::back_inserter(merged));
      cover.swap(merged);
      sizes += static_cast<double>(b.size());
      const double cost = kLaneCost[m + 2] * static_cast<double>(cover.size()) / sizes;
      if (cost < best) {
        best = cost;
        take = m + 1;
      }
    }
    std::vector<int> batch{i};
    for (std::size_t m = 0; m < take; ++m) {
      batch.push_back(ranked[m].second);
      placed[ranked[m].second] = 1;
    }
    std::sort(batch.begin(), batch.end());
    batches.push_back(std::move(batch));
  }
  return batches;
}
}  // namespace

// The flow D(p) = [p = s] + sum_t D(t) pi(t -> p), solved by backward sweeps (toward the goal,
// toward lower positions) over the active positions only: the start, and every position into
// which some active position sends at least kFlowFloor. A soft-optimal flow keeps to a corridor
// between start and goal (at 1024^2 on the benchmark terrain, 1-6% of the positions carry more
// than 1e-18 visits), so the sweeps skip the rest of the map. A position made active during a
// sweep joins it at once when it lies below the current one (downhill flow crosses the map in
// one sweep), else from the next sweep (the flow climbs one move per sweep, as in a full sweep).
// One thread; the bits do not depend on SolverOptions::ranges or threads.
Visitation RobotModel::ExpectedVisits(const SoftValues& sv, int start_cell,
                                      double relative_tolerance) const {
  return std::move(ExpectedVisits(sv, std::vector<int>{start_cell}, relative_tolerance, true)[0]);
}

std::vector<Visitation> RobotModel::ExpectedVisits(const SoftValues& sv,
                                                   const std::vector<int>& start_cells,
                                                   double relative_tolerance,
                                                   bool keep_visits) const {
  if (sv.summary.targets_only)
    throw Error("expected visits need a full solve (this one stopped at its target cells)");
  const GoalOrder& o = *sv.order;
  // Each distinct start once, in the order given.
  std::vector<int> positions, lane_of(start_cells.size());
  for (std::size_t j = 0; j < start_cells.size(); ++j) {
    const int sp = o.pos_of_node[node(start_cells[j])];
    if (sp < 0)
      throw Error("goal " + CellText(map_, graph_.cell_of_node[o.goal_node]) +
                  " is unreachable from " + CellText(map_, start_cells[j]));
    const auto it = std::find(positions.begin(), positions.end(), sp);
    lane_of[j] = static_cast<int>(it - positions.begin());
    if (it == positions.end()) positions.push_back(sp);
  }
  std::vector<Visitation> flows(positions.size());
  for (const std::vector<int>& b : FlowBatches(graph_, map_, sv, positions)) {
    std::vector<int> starts;
    for (int i : b) starts.push_back(positions[i]);
    std::vector<Visitation> lanes(starts.size());
    const SolverOptions& so = solver_.options();
    switch (starts.size() <= 1 ? 1 : starts.size() <= 2 ? 2 : starts.size() <= 4 ? 4 : 8) {
      case 1:
        LaneFlows<1>(sv, graph_, starts, relative_tolerance, so, keep_visits, lanes.data());
        break;
      case 2:
        LaneFlows<2>(sv, graph_, starts, relative_tolerance, so, keep_visits, lanes.data());
        break;
      case 4:
        LaneFlows<4>(sv, graph_, starts, relative_tolerance, so, keep_visits, lanes.data());
        break;
      default:
        LaneFlows<8>(sv, graph_, starts, relative_tolerance, so, keep_visits, lanes.data());
    }
    for (std::size_t l = 0; l < b.size(); ++l) flows[b[l]] = std::move(lanes[l]);
  }
  // Each flow to its starts, copied to all but the last of them and moved there (a flow's
  // visits are map-sized).
  std::vector<std::size_t> last(flows.size());
  for (std::size_t j = 0; j < start_cells.size(); ++j) last[lane_of[j]] = j;
  std::vector<Visitation> out(start_cells.size());
  for (std::size_t j = 0; j < start_cells.size(); ++j)
    out[j] = last[lane_of[j]] == j ? std::move(flows[lane_of[j]]) : flows[lane_of[j]];
  return out;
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
  return std::move(Evaluate(sv, std::vector<const Demonstration*>{&demo})[0]);
}

std::vector<DemoEvaluation> RobotModel::Evaluate(
    const SoftValues& sv, const std::vector<const Demonstration*>& demos) const {
  std::vector<DemoEvaluation> out(demos.size());
  std::vector<int> starts;
  for (std::size_t j = 0; j < demos.size(); ++j) {  // the paths checked before any flow
    const Demonstration& demo = *demos[j];
    DemoEvaluation& ev = out[j];
    ev.log_likelihood = LogLikelihood(sv, demo);
    ev.log_partition = -sv.ValueAtNode(node(demo.start()));
    ev.cost = PathCost(sv.weights, sv.kappa, demo.cells);
    ev.feature_counts = FeatureCounts(demo.cells);
    ev.length = PathLength(map_, demo.cells) / map_.resolution();
    starts.push_back(demo.start());
  }
  const std::vector<Visitation> flows = ExpectedVisits(sv, starts, 1e-11, false);
  // s*: the first free cell of largest reward (kappa's argmax).
  const std::vector<double> r = graph_.Rewards(sv.weights);
  const int star = static_cast<int>(std::max_element(r.begin(), r.end()) - r.begin());
  const int D = graph_.num_features;
  for (std::size_t j = 0; j < demos.size(); ++j) {
    DemoEvaluation& ev = out[j];
    ev.expected_feature_counts = flows[j].expected_features;
    ev.expected_length = flows[j].expected_length;
    ev.gradient.resize(D);
    for (int k = 0; k < D; ++k)
      ev.gradient[k] = ev.feature_counts[k] - ev.expected_feature_counts[k] -
                       (ev.length - ev.expected_length) *
                           graph_.features[static_cast<std::size_t>(star) * D + k];
  }
  return out;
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
                              int goals, bool full_solves, bool keep_all_orders, int threads,
                              int flow_lanes) {
  const double C = map.num_cells(), N = static_cast<double>(size.nodes),
               E = static_cast<double>(size.edges), D = map.num_features();
  const double t = std::max(1, threads);
  MemoryEstimate m;
  m.map = C * (4 * D + 5);
  m.graph = 4 * C + N * (12 + 8 * D) + 5 * E;
  const double k = keep_all_orders ? goals : std::min<double>(goals, t + 1);
  m.orders = k * (16 * N + 8 * E) + 12 * N + 8 * E;
  const double lanes = vectors > 1 ? SoftValueSolver::kBatchLanes : 1;
  m.solver = t * lanes * 24 * N;
  // The posterior's corridors (likelihoods only): per thread the search's 13 bytes per node and
  // the one-lane solver's buffers (u, J, and g per move), a corridor being at most the map.
  if (!full_solves && vectors > 1) m.solver += t * (13 * N + 12 * N + 8 * E);
  if (full_solves) {
    // A thread's group: up to 64 vectors (EvaluateBatch), its share of them.
    const double g = std::min<double>(64, std::ceil(static_cast<double>(vectors) / t));
    const double lanes = std::clamp(flow_lanes, 1, 8);
    m.values = t * g * (24 * N + 8 * E) + t * (119 + 8 * lanes) * N;
  }
  return m;
}

}  // namespace rabrl
