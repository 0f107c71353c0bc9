// Goal orders (soft_value_iteration.h): a goal's reachable nodes by cost-to-go, and the
// corridor of some starts (its cells only).
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <utility>
#include <vector>

#include "rabrl/error.h"
#include "rabrl/rationality.h"
#include "rabrl/soft_value_iteration.h"
#include "src/buffers.h"

namespace rabrl {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
const double kSqrt2 = std::sqrt(2.0);

// log(1 + e^-x) for x >= 0, from a table of 16 points per unit on [0, 16) interpolated linearly
// (0 beyond: below 1.2e-7): off by at most 1.2e-4, which moves a soft key by a thousandth of
// its bucket (an eighth of a move of cost >= 1). The keys only order the cells; a libm log1p
// and exp per move took a fifth of a soft order's build.
double SoftMinGap(double x) {
  static const std::vector<double> table = [] {
    std::vector<double> t(16 * 16 + 1);
    for (std::size_t i = 0; i < t.size(); ++i)
      t[i] = std::log1p(std::exp(-static_cast<double>(i) / 16.0));
    return t;
  }();
  if (!(x < 16.0)) return 0.0;
  const double y = x * 16.0;
  const int i = static_cast<int>(y);
  return table[i] + (y - i) * (table[i + 1] - table[i]);
}

void CheckRowCosts(const MotionGraph& g, int goal_node, const std::vector<double>& row_cost) {
  if (goal_node < 0 || goal_node >= g.num_nodes()) throw Error("goal is not a free cell");
  const int D = g.num_features;
  const std::size_t rows = D > 0 ? g.distinct_rows.size() / D : 1;
  if (!row_cost.empty() && row_cost.size() != rows)
    throw Error("goal order: one cost per distinct feature row expected");
  for (double c : row_cost)
    if (!(c > 0.0) || !std::isfinite(c)) throw Error("goal order: row costs must be > 0");
}

// Dijkstra backward from the goal: the move t -> n costs its length (1, sqrt 2) times the cost
// of the cell it enters, c(n) (1 for the geometric order), so dist is the geometric distance to
// the goal or the cost-to-go under row_cost. With buckets of width delta, the cheapest move
// (Dial's algorithm on real costs): a move adds at least delta, so a node reached from bucket k
// lands in a later bucket and every node of the bucket being settled already has its final
// distance; inside a bucket nodes are settled in the order they arrived. Linear time (the
// binary heap took 0.17 s of a 1024^2 order's 0.3 s); the order is by distance to within
// delta, and each node comes after the neighbour that reached it, which is all a sweep needs.
// A settled node that `keep(node, dist)` refuses gets no position and is not expanded.
// dist: one entry per node, +inf on entry; nodes given a distance are appended to `touched`
// when it is not null. Each position's moves are recorded as it is settled, by target node
// (ResolveMoves turns them into positions): written in position order, so that the order's
// arrays fill front to back.
//
// kSoft: dist is the soft cost-to-go over the settled neighbours instead of the cheapest, the
// monotone pass's V0 computed as the order is built (MakeSoftGoalOrder). A move's
// contribution lowers the key by at most ln 2 below the cheaper of the two, so a key can fall
// below its bucket's start; such a node goes into the bucket being settled, and a node is
// settled from its first entry taken out of a bucket (its lowest: keys only fall).
template <bool kSoft, class Keep>
void SettleByCostToGo(const MotionGraph& g, int goal_node, const std::vector<double>& row_cost,
                      double* dist, GoalOrder* order, Keep keep, std::vector<int>* touched) {
  double cmin = 1.0, cmax = 1.0;
  if (!row_cost.empty()) {
    cmin = *std::min_element(row_cost.begin(), row_cost.end());
    cmax = *std::max_element(row_cost.begin(), row_cost.end());
  }
  // Soft keys: buckets of an eighth of the cheapest move, so that neighbours whose keys are
  // close still settle in key order (at 2048^2, tau = 2.83: 3 sweeps for a full solve, 4-5
  // with a half, 19-21 with the whole cheapest move).
  const double delta = kSoft ? cmin / 8 : cmin;
  const long nb = static_cast<long>(std::ceil(kSqrt2 * cmax / delta)) + 2;
  if (nb > (1L << 24))
    throw Error("goal order: row costs span more than 2^24 (cheapest to dearest move)");
  std::vector<std::vector<int>> bucket(nb);
  auto bucket_of = [&](double d) { return static_cast<long>(d / delta); };
  dist[goal_node] = 0.0;
  if (touched) touched->push_back(goal_node);
  bucket[0].push_back(goal_node);
  order->offsets.assign(1, 0);
  long queued = 1;
  for (long k = 0; queued > 0; ++k) {
    std::vector<int>& here = bucket[k % nb];
    // Indexed, not iterated: a rounding of d / delta may put a node into this same bucket.
    for (std::size_t i = 0; i < here.size(); ++i) {
      const int n = here[i];
      --queued;
      if (order->pos_of_node[n] >= 0) continue;         // settled
      if (!kSoft && bucket_of(dist[n]) != k) continue;  // stale
      if (!keep(n, dist[n])) continue;
      order->pos_of_node[n] = order->size();
      order->node_of_pos.push_back(n);
      const double step = row_cost.empty() ? 1.0 : row_cost[g.row_of_node[n]];
      for (int e = g.offsets[n]; e < g.offsets[n + 1]; ++e) {
        const int t = g.targets[e];
        order->targets.push_back(t);
        order->move_kind.push_back(2 * g.row_of_node[t] + g.diagonal[e]);
        const double c = dist[n] + (g.diagonal[e] ? kSqrt2 : 1.0) * step;
        if (order->pos_of_node[t] >= 0) continue;
        if constexpr (kSoft) {
          // -log(e^-dist[t] + e^-c); a new bucket entry only when the key's bucket falls.
          const double old = dist[t];
          const double nd = old == kInf ? c : std::min(old, c) - SoftMinGap(std::abs(old - c));
          dist[t] = nd;
          const long b = std::max(k, bucket_of(nd));
          if (old == kInf || b < std::max(k, bucket_of(old))) {
            if (touched && old == kInf) touched->push_back(t);
            bucket[b % nb].push_back(t);
            ++queued;
          }
        } else if (c < dist[t]) {
          if (touched && dist[t] == kInf) touched->push_back(t);
          dist[t] = c;
          bucket[bucket_of(c) % nb].push_back(t);
          ++queued;
        }
      }
      order->offsets.push_back(static_cast<int>(order->targets.size()));
    }
    here.clear();
  }
}

// The moves SettleByCostToGo recorded, by target node in position order, become moves to
// positions, each position's sorted by target position (insertion sort of at most 8), moves to
// nodes without a position (outside a corridor) dropped: in place, front to back (a move is
// written at or before where it was read), and first_later set. Reads and writes follow the
// positions; only pos_of_node is read out of order, at nodes near the settling front. (Filling
// the arrays node by node instead wrote every position's moves to a random place: half the
// build of a whole-map order.)
void ResolveMoves(GoalOrder* order) {
  const int n = order->size();
  const std::vector<int>& pos = order->pos_of_node;
  std::vector<int>& offsets = order->offsets;
  Reserve(order->first_later, n);
  order->first_later.resize(n);
  int read = 0, at = 0;
  for (int p = 0; p < n; ++p) {
    const int end = offsets[p + 1];
    int t_of[8], k_of[8], c = 0;
    for (int e = read; e < end; ++e) {
      const int t = pos[order->targets[e]];
      if (t < 0) continue;
      int j = c++;
      for (; j > 0 && t_of[j - 1] > t; --j) {
        t_of[j] = t_of[j - 1];
        k_of[j] = k_of[j - 1];
      }
      t_of[j] = t;
      k_of[j] = order->move_kind[e];
    }
    offsets[p] = at;
    order->first_later[p] = at;
    for (int j = 0; j < c; ++j, ++at) {
      if (t_of[j] < p) ++order->first_later[p];
      order->targets[at] = t_of[j];
      order->move_kind[at] = k_of[j];
    }
    read = end;
  }
  offsets[n] = at;
  order->targets.resize(at);
  order->move_kind.resize(at);
}

// The only owner of `recycle` may write to it: it is made non-const here.
std::shared_ptr<GoalOrder> FreshOrder(const MotionGraph& g, int goal_node,
                                      std::shared_ptr<const GoalOrder> recycle) {
  auto order = recycle && recycle.use_count() == 1 ? std::const_pointer_cast<GoalOrder>(recycle)
                                                   : std::make_shared<GoalOrder>();
  recycle.reset();
  order->node_of_pos.clear();
  order->targets.clear();
  order->move_kind.clear();
  order->goal_node = goal_node;
  // Reserved up front and backed by huge pages: growing them cost ~12% of MakeGoalOrder, and
  // 4 KB page faults are slow on virtual machines (~40 ms of the 512^2 order's ~100 ms).
  Reserve(order->pos_of_node, g.num_nodes());
  order->pos_of_node.assign(g.num_nodes(), -1);
  return order;
}

// Per thread, reused by the corridors it builds: per node the costs of the start's search (then
// the goal's distances), the slack min_j (d_j - D_j) (a float rounded down: E can only grow) and
// whether the node was expanded at its cost, 13 bytes; reset through the nodes touched (a
// corridor touches a few per cent of a large map: clearing whole arrays per build would cost
// more than the search). EstimateMemory counts them.
struct CorridorSpace {
  std::vector<double> cost;
  std::vector<float> slack;
  std::vector<char> closed;
  std::vector<int> touched;
  std::vector<std::vector<int>> buckets;
  void Fit(int nodes) {
    if (static_cast<int>(slack.size()) == nodes) return;
    cost.assign(nodes, kInf);
    slack.assign(nodes, HUGE_VALF);
    closed.assign(nodes, 0);
  }
};
// x as a float no larger than x.
float RoundedDown(double x) {
  const float v = static_cast<float>(x);
  return static_cast<double>(v) > x ? std::nextafter(v, -HUGE_VALF) : v;
}
CorridorSpace& ThreadCorridorSpace() {
  thread_local CorridorSpace s;
  return s;
}

// One start's A* search (header): d_s on every node with f = d_s + h <= D, h = k_min times the
// octile distance to the goal (scaled down by 1e-9 so that it stays consistent under rounding),
// D = stretch d_s(goal) + slack; slack[x] = min(slack[x], d_s(x) - D) on those nodes (their
// indices into space.touched). Returns d_s(goal), +inf when the goal cannot be reached (then
// no slack is set), and D in *reach.
// Buckets of f, as wide as the cheapest move, label-correcting (a node is expanded again when
// its cost drops): h is consistent, so f never falls along a move and, once bucket k is done,
// every node with f < (k + 1) delta has its final cost (its cheapest path's nodes have f at most
// its own and were expanded with theirs). Linear time; a binary heap took ~3x as long.
double SearchFromStart(const MotionGraph& g, int start, int goal,
                       const std::vector<double>& row_cost, const CorridorReach& r,
                       CorridorSpace& s, double* reach, long* searched) {
  const double cmin = *std::min_element(row_cost.begin(), row_cost.end());
  const double cmax = *std::max_element(row_cost.begin(), row_cost.end());
  const double kmin = cmin * (1.0 - 1e-9), delta = cmin;
  const int gr = g.cell_of_node[goal] / g.width, gc = g.cell_of_node[goal] % g.width;
  auto heuristic = [&](int n) {
    const int dr = std::abs(g.cell_of_node[n] / g.width - gr);
    const int dc = std::abs(g.cell_of_node[n] % g.width - gc);
    return kmin * (std::max(dr, dc) + (kSqrt2 - 1.0) * std::min(dr, dc));
  };
  // A move raises f by at most sqrt2 (cmax + kmin).
  const long nb = static_cast<long>(std::ceil(kSqrt2 * (cmax + cmin) / delta)) + 2;
  std::vector<std::vector<int>>& bucket = s.buckets;
  if (static_cast<long>(bucket.size()) < nb) bucket.resize(nb);
  auto bucket_of = [&](double f) { return static_cast<long>(f / delta); };
  std::vector<int> seen;  // nodes given a cost (reset below)
  s.cost[start] = 0.0;
  seen.push_back(start);
  const long first = bucket_of(heuristic(start));
  bucket[first % nb].push_back(start);
  long queued = 1, expansions = 0;
  double to_goal = kInf, limit = kInf;
  for (long k = first; queued > 0; ++k) {
    if (static_cast<double>(k) * delta > limit) break;  // every node with f <= limit is final
    std::vector<int>& here = bucket[k % nb];
    for (std::size_t i = 0; i < here.size(); ++i) {
      const int x = here[i];
      --queued;
      // Stale, or expanded at this cost.
      if (bucket_of(s.cost[x] + heuristic(x)) != k || s.closed[x]) continue;
      s.closed[x] = 1;
      ++expansions;
      if (x == goal) continue;  // paths stop at the goal
      const double dx = s.cost[x];
      for (int e = g.offsets[x]; e < g.offsets[x + 1]; ++e) {
        const int y = g.targets[e];
        const double nd = dx + (g.diagonal[e] ? kSqrt2 : 1.0) * row_cost[g.row_of_node[y]];
        if (nd < s.cost[y]) {
          if (s.cost[y] == kInf) seen.push_back(y);
          s.cost[y] = nd;
          s.closed[y] = 0;
          bucket[bucket_of(nd + heuristic(y)) % nb].push_back(y);
          ++queued;
        }
      }
    }
    here.clear();
    // The goal's cost is final once its f is below the next bucket.
    if (to_goal == kInf && s.cost[goal] < static_cast<double>(k + 1) * delta) {
      to_goal = s.cost[goal];
      limit = r.stretch * to_goal + r.slack;
    }
  }
  for (long k = 0; k < nb; ++k) bucket[k].clear();
  *searched += expansions;
  *reach = limit;
  for (int x : seen) {
    if (to_goal < kInf && s.cost[x] + heuristic(x) <= limit) {
      if (s.slack[x] == HUGE_VALF) s.touched.push_back(x);
      s.slack[x] = std::min(s.slack[x], RoundedDown(s.cost[x] - limit));
    }
    s.cost[x] = kInf;
    s.closed[x] = 0;
  }
  return to_goal;
}

// Every node the goal reaches, by (soft) cost-to-go: MakeGoalOrder and MakeSoftGoalOrder.
template <bool kSoft>
std::shared_ptr<const GoalOrder> WholeMapOrder(const MotionGraph& g, int goal_node,
                                               const std::vector<double>& row_cost,
                                               std::shared_ptr<const GoalOrder> recycle) {
  CheckRowCosts(g, goal_node, row_cost);
  auto order = FreshOrder(g, goal_node, std::move(recycle));
  std::vector<double> dist;
  Reserve(dist, g.num_nodes());
  dist.assign(g.num_nodes(), kInf);
  Reserve(order->node_of_pos, g.num_nodes());
  Reserve(order->offsets, g.num_nodes() + 1);
  Reserve(order->targets, g.num_edges());
  Reserve(order->move_kind, g.num_edges());
  SettleByCostToGo<kSoft>(
      g, goal_node, row_cost, dist.data(), order.get(), [](int, double) { return true; }, nullptr);
  ResolveMoves(order.get());
  return order;
}
}  // namespace

std::shared_ptr<const GoalOrder> MakeGoalOrder(const MotionGraph& g, int goal_node,
                                               const std::vector<double>& row_cost,
                                               std::shared_ptr<const GoalOrder> recycle) {
  return WholeMapOrder<false>(g, goal_node, row_cost, std::move(recycle));
}

std::shared_ptr<const GoalOrder> MakeSoftGoalOrder(const MotionGraph& g, int goal_node,
                                                   const std::vector<double>& row_cost,
                                                   std::shared_ptr<const GoalOrder> recycle) {
  if (row_cost.empty()) throw Error("soft goal order: row costs expected");
  return WholeMapOrder<true>(g, goal_node, row_cost, std::move(recycle));
}

double CorridorStretch(const std::vector<double>& row_cost) {
  if (row_cost.empty()) return kInf;
  const double kmin = *std::min_element(row_cost.begin(), row_cost.end());
  const double theta = MinimumFiniteTau(1.0);  // theta*, rounded up (bisection's upper end)
  return kmin > theta ? 1.0 / (1.0 - theta / kmin) : kInf;
}

CorridorReach CorridorReachFor(const std::vector<double>& cost, double margin,
                               const std::vector<double>& order_cost) {
  const std::vector<double>& k = order_cost.empty() ? cost : order_cost;
  if (k.size() != cost.size()) throw Error("corridor: one order cost per row cost expected");
  double rho = 0.0, rho_prime = 0.0;
  for (std::size_t r = 0; r < cost.size(); ++r) {
    rho = std::max(rho, k[r] / cost[r]);
    rho_prime = std::max(rho_prime, cost[r] / k[r]);
  }
  if (order_cost.empty()) rho = rho_prime = 1.0;  // exactly, not to rounding
  const double stretch = CorridorStretch(cost);
  return {rho * rho_prime * stretch, rho * margin * stretch};
}

std::shared_ptr<const GoalOrder> MakeCorridorOrder(const MotionGraph& g, int goal_node,
                                                   const std::vector<int>& start_nodes,
                                                   const std::vector<double>& row_cost,
                                                   const CorridorReach& reach_of,
                                                   CorridorReport* report) {
  CheckRowCosts(g, goal_node, row_cost);
  if (!(reach_of.stretch < kInf) || !(reach_of.slack < kInf))
    throw Error("corridor: the cheapest row cost must exceed 1.7627 (no corridor bounds V)");
  for (int s : start_nodes)
    if (s < 0 || s >= g.num_nodes()) throw Error("corridor: a start is not a free cell");
  CorridorSpace& space = ThreadCorridorSpace();
  space.Fit(g.num_nodes());
  CorridorReport local;
  CorridorReport& r = report ? *report : local;
  r = CorridorReport{};
  double largest = 0.0;
  for (int s : start_nodes) {
    double reach = kInf;
    r.start_cost.push_back(
        SearchFromStart(g, s, goal_node, row_cost, reach_of, space, &reach, &r.searched));
    r.reach.push_back(reach);
    if (reach < kInf) largest = std::max(largest, reach);
  }
  auto order = FreshOrder(g, goal_node, nullptr);
  // Room for the moves of E's cells, which lie among the cells the searches reached: reserved
  // once (no copies as they grow, and never more than a whole-map order's, as EstimateMemory
  // counts; the pages beyond what E uses are never touched).
  const std::size_t moves = std::min<std::size_t>(g.num_edges(), 8 * space.touched.size());
  Reserve(order->targets, moves);
  Reserve(order->move_kind, moves);
  // E: d_g + min over starts (d_s - D) <= 0, with room for the rounding of the sums; tested
  // with the soft key k <= d_g in d_g's place, which keeps E and some cells beside it (the
  // header's "The order of E").
  const double room = 1e-9 * largest;
  std::vector<int> touched;
  SettleByCostToGo<true>(
      g, goal_node, row_cost, space.cost.data(), order.get(),
      [&](int n, double d) { return n == goal_node || d + space.slack[n] <= room; }, &touched);
  for (int x : touched) space.cost[x] = kInf;
  for (int x : space.touched) space.slack[x] = HUGE_VALF;
  space.touched.clear();
  ResolveMoves(order.get());
  return order;
}

}  // namespace rabrl
