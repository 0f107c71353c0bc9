#include "rabrl/lattice_planner.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "rabrl/dubins.h"
#include "rabrl/error.h"
#include "rabrl/reeds_shepp.h"

namespace rabrl {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kSqrt2 = 1.4142135623730951;

double AngleDiff(double a, double b) { return std::remainder(b - a, 2.0 * kPi); }

using SweptCell = LatticePlanner::SweptCell;

// Exact grid traversal (Amanatides and Woo) of the polyline through `points`, in grid units
// where cell (c, r) is [c, c+1) x [r, r+1): the cells crossed in order with the length inside
// each (consecutive pieces in one cell merged). A segment through a cell corner touches both
// side cells: they are listed with length 0 (the collision check sees them, the cost does not).
std::vector<SweptCell> Traverse(const std::vector<std::array<double, 2>>& points) {
  std::vector<SweptCell> out;
  auto add = [&](int c, int r, double len) {
    if (!out.empty() && out.back().dcol == c && out.back().drow == r) {
      out.back().length += len;
      return;
    }
    out.push_back({c, r, len});
  };
  for (std::size_t k = 1; k < points.size(); ++k) {
    const double x0 = points[k - 1][0], y0 = points[k - 1][1];
    const double dx = points[k][0] - x0, dy = points[k][1] - y0;
    const double len = std::hypot(dx, dy);
    // The cell the segment leaves its start into (a start on a boundary going back is in the
    // cell before it).
    int c = static_cast<int>(std::floor(x0)), r = static_cast<int>(std::floor(y0));
    if (dx < 0 && x0 == std::floor(x0)) --c;
    if (dy < 0 && y0 == std::floor(y0)) --r;
    if (len == 0.0) {
      add(c, r, 0.0);
      continue;
    }
    const int sx = dx > 0 ? 1 : -1, sy = dy > 0 ? 1 : -1;
    const double inf = std::numeric_limits<double>::infinity();
    double tx = dx == 0 ? inf : (dx > 0 ? c + 1 - x0 : x0 - c) / std::abs(dx);
    double ty = dy == 0 ? inf : (dy > 0 ? r + 1 - y0 : y0 - r) / std::abs(dy);
    const double ddx = dx == 0 ? inf : 1.0 / std::abs(dx), ddy = dy == 0 ? inf : 1.0 / std::abs(dy);
    double t = 0.0;
    while (true) {
      const double next = std::min({tx, ty, 1.0});
      add(c, r, (next - t) * len);
      if (next >= 1.0) break;
      t = next;
      if (std::abs(tx - ty) <= 1e-12) {  // through a corner
        add(c + sx, r, 0.0);
        add(c, r + sy, 0.0);
        c += sx;
        r += sy;
        tx += ddx;
        ty += ddy;
      } else if (tx < ty) {
        c += sx;
        tx += ddx;
      } else {
        r += sy;
        ty += ddy;
      }
    }
  }
  return out;
}

// The 2-D graph of the heuristic: free cells; steps to the 16 cells of the 5 x 5 ring that
// are not multiples of others (orthogonal, diagonal, knight's moves: the directions of a
// 16-heading lattice), a step of length l (1, sqrt 2, sqrt 5 cells) costing l times the cheapest
// free cell of its step cells (StepCells: the cells its straight segment between the centres
// crosses or touches at a corner).
//
// A motion's cells of positive length, in order, give walks on it: from chain cell j to a later
// chain cell j' (up to 4 on) whose offset is a step and whose cells j..j' are all among the
// step's cells. The walk's steps are intervals of the chain that share their end cells. alpha
// is the largest factor with
//   sum_j len_j c_j >= alpha * sum_steps l_k * min over the step's cells of c
// for every non-negative cost field: sufficient is to charge each step's alpha * l_k to its
// chain cells within their lengths len_j; the walk is chosen by dynamic programming, each step
// charging its earliest cells first. Bisection on alpha to 1e-9.
struct GridStep {
  int dcol, drow;
  double length;
  int num_cells;
  int cells[4][2];  // offsets from the step's first cell
};
std::vector<GridStep> MakeGridSteps() {
  std::vector<GridStep> out;
  for (int dr = -2; dr <= 2; ++dr)
    for (int dc = -2; dc <= 2; ++dc) {
      const int ac = std::abs(dc), ar = std::abs(dr);
      if ((ac == 0 && ar == 0) || (ac == 2 && ar != 1) || (ar == 2 && ac != 1)) continue;
      const int sc = dc > 0 ? 1 : (dc < 0 ? -1 : 0), sr = dr > 0 ? 1 : (dr < 0 ? -1 : 0);
      GridStep st{dc, dr, std::sqrt(static_cast<double>(dc * dc + dr * dr)), 0, {}};
      auto add = [&](int c, int r) {
        st.cells[st.num_cells][0] = c;
        st.cells[st.num_cells][1] = r;
        ++st.num_cells;
      };
      add(0, 0);
      if (ac == 1 && ar == 1) {
        add(dc, 0);
        add(0, dr);
      } else if (ac == 2) {
        add(sc, 0);
        add(sc, sr);
      } else if (ar == 2) {
        add(0, sr);
        add(sc, sr);
      }
      add(dc, dr);
      out.push_back(st);
    }
  return out;
}
const std::vector<GridStep>& GridSteps() {
  static const std::vector<GridStep> steps = MakeGridSteps();
  return steps;
}

double MotionChainFactor(const std::vector<SweptCell>& swept) {
  std::vector<SweptCell> chain;
  for (const SweptCell& s : swept)
    if (s.length > 0.0) chain.push_back(s);
  if (chain.size() < 2) return 1.0;
  // The steps from j to j' that the walk may take, as (j', length).
  std::vector<std::vector<std::pair<std::size_t, double>>> moves(chain.size());
  for (std::size_t j = 0; j + 1 < chain.size(); ++j)
    for (std::size_t to = j + 1; to <= std::min(j + 4, chain.size() - 1); ++to)
      for (const GridStep& st : GridSteps()) {
        if (chain[to].dcol - chain[j].dcol != st.dcol || chain[to].drow - chain[j].drow != st.drow)
          continue;
        bool inside = true;
        for (std::size_t k = j + 1; k < to && inside; ++k) {
          bool found = false;
          for (int q = 0; q < st.num_cells; ++q)
            found |= chain[k].dcol - chain[j].dcol == st.cells[q][0] &&
                     chain[k].drow - chain[j].drow == st.cells[q][1];
          inside = found;
        }
        if (inside) moves[j].push_back({to, st.length});
      }
  // For a given alpha, best[j] = the most length left in cell j over the walks that reach it
  // (-1: none is feasible); later steps use only cells >= j, so more left there is better.
  auto feasible = [&](double alpha) {
    std::vector<double> best(chain.size(), -1.0);
    best[0] = chain[0].length;
    for (std::size_t j = 0; j + 1 < chain.size(); ++j) {
      if (best[j] < 0.0) continue;
      for (const auto& [to, length] : moves[j]) {
        double load = alpha * length, left = 0.0;
        for (std::size_t k = j; k <= to; ++k) {
          const double cap = k == j ? best[j] : chain[k].length;
          const double take = std::min(load, cap);
          load -= take;
          left = cap - take;
        }
        if (load <= 1e-15) best[to] = std::max(best[to], left);
      }
    }
    return best.back() >= 0.0;
  };
  double lo = 0.0, hi = 2.0;
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    (feasible(mid) ? lo : hi) = mid;
  }
  return std::min(lo, 1.0);
}

// calloc'd array, freed on scope exit.
template <typename T>
struct ZeroArray {
  explicit ZeroArray(std::size_t n) : p(static_cast<T*>(std::calloc(n, sizeof(T)))) {
    if (!p) throw Error("out of memory for the lattice search (" + std::to_string(n) + " states)");
  }
  ~ZeroArray() { std::free(p); }
  ZeroArray(const ZeroArray&) = delete;
  ZeroArray& operator=(const ZeroArray&) = delete;
  T& operator[](std::size_t i) { return p[i]; }
  T* p;
};

struct Node {
  double f, g;
  unsigned rank;  // Edge::rank: ties last
  // The state (bits 0-30) and, bit 31, whether f includes the curve bound (lazy: computed when
  // the node is first popped).
  unsigned state_full;
  int state() const { return static_cast<int>(state_full & 0x7fffffffu); }
  bool full() const { return state_full >> 31; }
  double key() const { return f; }
  bool operator<(const Node& o) const {  // the heap's top is the largest: larger = better
    if (f != o.f) return f > o.f;
    if (g != o.g) return g < o.g;
    return rank > o.rank;
  }
};
Node MakeNode(double f, double g, unsigned rank, int state, bool full) {
  return {f, g, rank, static_cast<unsigned>(state) | (full ? 0x80000000u : 0u)};
}

// A*'s open list: buckets of width `width` in f, the current one a binary heap, later ones
// unsorted until they become current. Pops come in exactly the order of one binary heap of
// every node (a bucket holds a range of f, and a node pushed below the current bucket, as an
// inconsistent weighted heuristic can, joins the current heap), but each heap stays small: on a
// 1024^2 search the global heap held millions of nodes, and its sift-downs missed the cache.
// T: a key() and an operator< that orders the heap (the top is the largest).
template <typename T>
class BucketQueue {
 public:
  BucketQueue(double f0, double width) : f0_(f0), width_(width), buckets_(1) {}
  void push(const T& n) {
    const double x = (n.key() - f0_) / width_;
    const std::size_t b =
        x < static_cast<double>(cur_ + 1) ? cur_ : static_cast<std::size_t>(std::min(x, kLast));
    if (b == cur_) {
      buckets_[cur_].push_back(n);
      std::push_heap(buckets_[cur_].begin(), buckets_[cur_].end());
      return;
    }
    if (b >= buckets_.size()) buckets_.resize(b + 1);
    buckets_[b].push_back(n);
  }
  // False when every bucket is empty; else the current bucket holds the next node.
  bool NonEmpty() {
    while (buckets_[cur_].empty()) {
      std::vector<T>().swap(buckets_[cur_]);
      if (++cur_ >= buckets_.size()) {
        cur_ = buckets_.size() - 1;
        return false;
      }
      std::make_heap(buckets_[cur_].begin(), buckets_[cur_].end());
    }
    return true;
  }
  T Pop() {  // after NonEmpty() returned true
    std::vector<T>& h = buckets_[cur_];
    std::pop_heap(h.begin(), h.end());
    const T n = h.back();
    h.pop_back();
    return n;
  }

 private:
  static constexpr double kLast = 1 << 20;  // f beyond the last bucket's start goes there
  double f0_, width_;
  std::vector<std::vector<T>> buckets_;
  std::size_t cur_ = 0;
};

// The 2-D Dijkstra's items, popped nearest first (ties: the lower cell).
struct GridItem {
  double d;
  int cell;
  double key() const { return d; }
  bool operator<(const GridItem& o) const { return d != o.d ? d > o.d : cell > o.cell; }
};

// The heading-free bound's items, popped by f = d + distance bound to the start (ties: the
// lower cell).
struct BoundItem {
  double f, g;
  int cell;
  double key() const { return f; }
  bool operator<(const BoundItem& o) const { return f != o.f ? f > o.f : cell > o.cell; }
};

}  // namespace

void ValidateLatticePlannerOptions(const LatticePlannerOptions& o) {
  auto penalty = [](double v, const char* name) {
    if (!(v >= 1.0) || !std::isfinite(v))
      throw Error(std::string(name) + " must be a number >= 1 (1 = no penalty)");
  };
  penalty(o.turn_penalty, "--turn-penalty");
  penalty(o.reverse_penalty, "--reverse-penalty");
  penalty(o.change_penalty, "--change-penalty");
  if (!(o.heuristic_weight >= 1.0) || !std::isfinite(o.heuristic_weight))
    throw Error("--heuristic-weight must be a number >= 1 (1 = a cheapest path)");
  auto nonneg = [](double v, const char* name) {
    if (!(v >= 0.0) || !std::isfinite(v))
      throw Error(std::string(name) + " must be a non-negative number");
  };
  nonneg(o.robot_radius, "--robot-radius");
  nonneg(o.goal_tolerance, "--goal-tolerance");
  nonneg(o.yaw_tolerance, "--yaw-tolerance");
}

Costmap InflateObstacles(const Costmap& cm, double radius) {
  if (!(radius >= 0.0) || !std::isfinite(radius))
    throw Error("--robot-radius must be a non-negative number of metres");
  Costmap out = cm;
  const double r = radius / cm.resolution;
  const int reach = static_cast<int>(std::floor(r + 1e-9));
  if (reach < 1) return out;
  // Only obstacle cells with a free 4-neighbour can be the nearest obstacle of a free cell.
  for (int row = 0; row < cm.height; ++row)
    for (int col = 0; col < cm.width; ++col) {
      if (!cm.is_lethal(row * cm.width + col)) continue;
      bool border = false;
      for (auto [dc, dr] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
        const int c = col + dc, w = row + dr;
        if (c >= 0 && w >= 0 && c < cm.width && w < cm.height && !cm.is_lethal(w * cm.width + c))
          border = true;
      }
      if (!border) continue;
      for (int dr = -reach; dr <= reach; ++dr)
        for (int dc = -reach; dc <= reach; ++dc) {
          const int c = col + dc, w = row + dr;
          if (c < 0 || w < 0 || c >= cm.width || w >= cm.height) continue;
          if (dc * dc + dr * dr <= r * r + 1e-9) out.cost[w * cm.width + c] = Costmap::kLethal;
        }
    }
  if (out.finite_range().first == Costmap::kLethal)
    throw Error("--robot-radius " + std::to_string(radius) + " m leaves no free cell");
  return out;
}

LatticePlanner::LatticePlanner(const Costmap& costmap, const MotionPrimitiveSet& set,
                               LatticePlannerOptions options)
    : set_(set), options_(options) {
  ValidateLatticePlannerOptions(options_);
  ValidatePrimitives(set_, "primitives");
  if (std::abs(set_.grid_resolution - costmap.resolution) > 1e-6 * costmap.resolution)
    throw Error("the primitives are for a grid of " + std::to_string(set_.grid_resolution) +
                " m, the costmap's is " + std::to_string(costmap.resolution) +
                " m: generate them with `rabrl primitives --resolution " +
                std::to_string(costmap.resolution) + "`");
  cm_ = InflateObstacles(costmap, options_.robot_radius);
  headings_ = set_.num_headings();
  turns_ = options_.change_penalty != 1.0 ? 3 : 1;
  tiles_x_ = (cm_.width + kTile - 1) / kTile;
  const int tiles_y = (cm_.height + kTile - 1) / kTile;
  const double states =
      static_cast<double>(tiles_x_) * tiles_y * kTile * kTile * headings_ * turns_;
  if (states > 2147483647.0)
    throw Error("the lattice has " + std::to_string(static_cast<long long>(states)) +
                " states, more than 2^31: use fewer headings or a smaller map");
  num_states_ = static_cast<int>(states);
  min_cost_ = cm_.finite_range().first;
  CompileMotions(set_);
}

void LatticePlanner::CompileMotions(const MotionPrimitiveSet& set) {
  const bool reverse = options_.allow_reverse || set.allow_reverse;
  const int n = headings_;
  if (reverse) {
    if (n % 2 != 0) throw Error("reverse needs an even number of headings");
    for (int k = 0; k < n; ++k)
      if (std::abs(AngleDiff(set.heading_angles[k] + kPi, set.heading_angles[(k + n / 2) % n])) >
          1e-6)
        throw Error("reverse needs opposite headings: heading " + std::to_string(k) +
                    " has no heading at +pi");
  }
  const double res = set.grid_resolution;
  by_heading_.assign(n, {});
  // Backwards along p: a robot at heading k drives p's curve of heading k + N/2 facing away.
  for (int pass = 0; pass < (reverse ? 2 : 1); ++pass)
    for (const MotionPrimitive& p : set.primitives) {
      Motion m;
      m.primitive = p.id;
      m.reverse = pass == 1;
      m.start_heading = m.reverse ? (p.start_heading + n / 2) % n : p.start_heading;
      m.end_heading = m.reverse ? (p.end_heading + n / 2) % n : p.end_heading;
      const PrimitivePose& end = p.poses.back();
      m.dcol = static_cast<int>(std::lround(end.x / res));
      m.drow = -static_cast<int>(std::lround(end.y / res));
      const double turn =
          AngleDiff(set.heading_angles[m.start_heading], set.heading_angles[m.end_heading]);
      m.turn = !p.is_turn() && p.start_heading == p.end_heading ? 0 : (turn >= 0.0 ? 1 : 2);
      m.multiplier = p.cost_multiplier * (m.turn != 0 ? options_.turn_penalty : 1.0) *
                     (m.reverse ? options_.reverse_penalty : 1.0);
      m.length = p.length;
      std::vector<std::array<double, 2>> pts{{0.5, 0.5}};
      for (PrimitivePose q : p.poses) {
        pts.push_back({0.5 + q.x / res, 0.5 - q.y / res});
        if (m.reverse) q.yaw = std::remainder(q.yaw + kPi, 2.0 * kPi);
        if (q.yaw < 0.0) q.yaw += 2.0 * kPi;
        m.poses.push_back(q);
      }
      pts.back() = {0.5 + m.dcol, 0.5 + m.drow};  // the cell centre, exactly
      m.swept = Traverse(pts);
      for (const SweptCell& s : m.swept) {
        m.polyline += s.length;
        m.min_dcol = std::min(m.min_dcol, s.dcol);
        m.max_dcol = std::max(m.max_dcol, s.dcol);
        m.min_drow = std::min(m.min_drow, s.drow);
        m.max_drow = std::max(m.max_drow, s.drow);
      }
      alpha_ = std::min(alpha_, MotionChainFactor(m.swept));
      if (m.length > 0.0) polyline_ratio_ = std::min(polyline_ratio_, m.polyline * res / m.length);
      by_heading_[m.start_heading].push_back(static_cast<int>(motions_.size()));
      motions_.push_back(std::move(m));
    }
  // The heading-free bound's edges: each distinct motion shape once (offset and swept cells;
  // the cheapest multiplier among motions of one shape).
  shapes_.clear();
  for (int k = 0; k < static_cast<int>(motions_.size()); ++k) {
    const Motion& m = motions_[k];
    bool dup = false;
    for (int& j : shapes_) {
      const Motion& o = motions_[j];
      if (o.dcol != m.dcol || o.drow != m.drow || o.swept.size() != m.swept.size()) continue;
      bool same = true;
      for (std::size_t q = 0; q < m.swept.size() && same; ++q)
        same = o.swept[q].dcol == m.swept[q].dcol && o.swept[q].drow == m.swept[q].drow &&
               o.swept[q].length == m.swept[q].length;
      if (!same) continue;
      if (m.multiplier < o.multiplier) j = k;
      dup = true;
      break;
    }
    if (!dup) shapes_.push_back(k);
  }
  // Dubins' bound holds for forward curves of curvature <= 1 / R that leave and reach each
  // lattice state along its heading: the arcs and straights of an ackermann set; Reeds-Shepp's
  // for the same curves driven either way.
  bool curves = set.motion_model == "ackermann" && set.turning_radius > 0.0;
  for (const MotionPrimitive& p : set.primitives)
    if (p.radius < set.turning_radius * (1.0 - 1e-6) && p.arc_length > 0.0) curves = false;
  curve_bound_ =
      !curves ? CurveBound::kNone : (reverse ? CurveBound::kReedsShepp : CurveBound::kDubins);
}

int LatticePlanner::NearestHeading(double yaw) const {
  int best = 0;
  for (int k = 1; k < headings_; ++k)
    if (std::abs(AngleDiff(yaw, set_.heading_angles[k])) <
        std::abs(AngleDiff(yaw, set_.heading_angles[best])))
      best = k;
  return best;
}

bool LatticePlanner::EdgeCost(int col, int row, const Motion& m, double* cost) const {
  if (col + m.min_dcol < 0 || col + m.max_dcol >= cm_.width || row + m.min_drow < 0 ||
      row + m.max_drow >= cm_.height)
    return false;
  double c = 0.0;
  for (const SweptCell& s : m.swept) {
    const double v = cm_.cost[(row + s.drow) * cm_.width + col + s.dcol];
    if (v == Costmap::kLethal) return false;
    c += s.length * v;
  }
  *cost = c * m.multiplier;
  return true;
}

void LatticePlanner::Successors(int state, std::vector<Edge>* out) const {
  out->clear();
  const int cell = cell_of(state), heading = heading_of(state), last = state % turns_;
  const int col = cell % cm_.width, row = cell / cm_.width;
  for (int k : by_heading_[heading]) {
    const Motion& m = motions_[k];
    double c;
    if (!EdgeCost(col, row, m, &c)) continue;
    int next_turn = 0;
    if (turns_ > 1) {
      if (m.turn != 0 && last != 0 && m.turn != last) c *= options_.change_penalty;
      next_turn = m.turn != 0 ? m.turn : last;
    }
    const int to_col = col + m.dcol, to_row = row + m.drow;
    const int to_cell = to_row * cm_.width + to_col;
    out->push_back(
        {(SlotOf(to_col, to_row) * headings_ + m.end_heading) * turns_ + next_turn, to_cell, c, k,
         static_cast<unsigned>((to_cell * headings_ + m.end_heading) * turns_ + next_turn)});
  }
}

// Dijkstra from the goal cells on the 2-D graph of MotionChainFactor: times alpha, a lower
// bound on every lattice path's cost to a goal cell (docs/planning.md).
std::vector<double> LatticePlanner::GridHeuristic(const std::vector<int>& goal_cells) const {
  const int w = cm_.width, h = cm_.height;
  std::vector<double> d(cm_.cost.size(), Costmap::kLethal);
  BucketQueue<GridItem> open(0.0, 0.02 * std::max(min_cost_, 1e-300));
  for (int t : goal_cells) {
    d[t] = 0.0;
    open.push({0.0, t});
  }
  const auto& steps = GridSteps();
  // The steps as linear offsets, for cells two or more from the map's edge (no bounds checks).
  struct LinearStep {
    int to, num_cells, cells[4];
    double length;
  };
  std::vector<LinearStep> linear;
  for (const GridStep& st : steps) {
    LinearStep ls{st.drow * w + st.dcol, st.num_cells, {}, st.length};
    for (int q = 0; q < st.num_cells; ++q) ls.cells[q] = st.cells[q][1] * w + st.cells[q][0];
    linear.push_back(ls);
  }
  const double* cost = cm_.cost.data();
  auto relax = [&](double dist, int nb, double m, double length) {
    const double nd = dist + length * m;
    if (nd < d[nb]) {
      d[nb] = nd;
      open.push({nd, nb});
    }
  };
  while (open.NonEmpty()) {
    const auto [dist, cell] = open.Pop();
    if (dist > d[cell]) continue;
    const int col = cell % w, row = cell / w;
    if (col >= 2 && row >= 2 && col < w - 2 && row < h - 2) {
      for (const LinearStep& st : linear) {
        const int nb = cell + st.to;
        // A step adds >= 0: a neighbour already this near cannot improve.
        if (d[nb] <= dist || cost[nb] == Costmap::kLethal) continue;
        double m = Costmap::kLethal;
        for (int q = 0; q < st.num_cells; ++q) m = std::min(m, cost[cell + st.cells[q]]);
        relax(dist, nb, m, st.length);
      }
      continue;
    }
    for (const GridStep& st : steps) {
      const int c = col + st.dcol, r = row + st.drow;
      if (c < 0 || r < 0 || c >= w || r >= h) continue;
      const int nb = r * w + c;
      if (d[nb] <= dist || cost[nb] == Costmap::kLethal) continue;
      // The step's cells lie inside the box of its two ends, on the map; lethal is +inf.
      double m = Costmap::kLethal;
      for (int q = 0; q < st.num_cells; ++q)
        m = std::min(m, cost[(row + st.cells[q][1]) * w + col + st.cells[q][0]]);
      relax(dist, nb, m, st.length);
    }
  }
  return d;
}

// A* from the goal cells toward the start cell on the lattice with its headings dropped (the
// heading-free graph): an edge from cell c to c + (dcol, drow) for every compiled motion, costing
// what that motion costs from c (EdgeCost: exact, with every penalty but the state-dependent
// change penalty). Every lattice path projects to a walk of no greater cost on it, so a cell's
// distance d(c) to the goal cells bounds the cost-to-go of every state there from below, and is
// consistent along every lattice edge.
//
// The search runs toward the start, ordered by d + r(c), r(c) = alpha x the 2-D graph's
// distance from the start cell to c (every motion costs at least alpha x a walk on that graph
// between its ends, and the 2-D graph is undirected: r is consistent), and stops once that order
// passes F = (1 + kSlack) d(start): cells settled by then have their exact d, and every other
// cell has d + r >= F. The bound is b(c) = d(c) where settled, else max(0, F - r(c)): both
// consistent, a minimum of the two. A lattice state at an unsettled cell has g >= r(c), so f >=
// F: as long as the cheapest path costs at most F, the search expands exactly what it would with
// d everywhere, and settles only an ellipse about the start and goal instead of the map.
std::vector<double> LatticePlanner::HeadingFreeBound(int start_cell,
                                                     const std::vector<int>& goal_cells) const {
  constexpr double kSlack = 0.01;
  const int w = cm_.width;
  const std::vector<double> from_start = GridHeuristic({start_cell});
  auto to_start = [&](int c) { return alpha_ * from_start[c]; };
  std::vector<double> d(cm_.cost.size(), Costmap::kLethal);
  std::vector<char> settled(cm_.cost.size(), 0);
  BucketQueue<BoundItem> open(0.0, 0.02 * std::max(min_cost_, 1e-300));
  for (int t : goal_cells) {
    d[t] = 0.0;
    if (from_start[t] != Costmap::kLethal) open.push({to_start(t), 0.0, t});
  }
  // Each shape as linear cell offsets from the predecessor cell (EdgeCost's sum, without its
  // bounds checks, for cells far enough from the map's edge for every shape): the cells of
  // positive length, summed in EdgeCost's order (a lethal one makes the sum +inf), and those
  // touched at a corner (length 0: checked for lethal only). The same bits as EdgeCost.
  struct Shape {
    int offset;  // from = cell - offset
    double multiplier;
    std::vector<int> cells, corners;
    std::vector<double> lengths;
  };
  std::vector<Shape> shapes;
  int margin_lo_c = 0, margin_hi_c = 0, margin_lo_r = 0, margin_hi_r = 0;
  for (const int k : shapes_) {
    const Motion& m = motions_[k];
    Shape sh{m.drow * w + m.dcol, m.multiplier, {}, {}, {}};
    for (const SweptCell& c : m.swept) {
      (c.length > 0.0 ? sh.cells : sh.corners).push_back(c.drow * w + c.dcol);
      if (c.length > 0.0) sh.lengths.push_back(c.length);
    }
    margin_lo_c = std::max(margin_lo_c, m.dcol - m.min_dcol);
    margin_hi_c = std::max(margin_hi_c, m.max_dcol - m.dcol);
    margin_lo_r = std::max(margin_lo_r, m.drow - m.min_drow);
    margin_hi_r = std::max(margin_hi_r, m.max_drow - m.drow);
    shapes.push_back(std::move(sh));
  }
  const double* cost = cm_.cost.data();
  double stop = Costmap::kLethal;
  bool exhausted = true;
  while (open.NonEmpty()) {
    const BoundItem it = open.Pop();
    if (it.f > stop) {
      exhausted = false;
      break;
    }
    if (settled[it.cell] || it.g > d[it.cell]) continue;
    settled[it.cell] = 1;
    if (it.cell == start_cell) stop = (1.0 + kSlack) * it.g;
    const int col = it.cell % w, row = it.cell / w;
    auto relax = [&](int from, double c) {
      const double nd = it.g + c;
      // A cell the 2-D graph cannot reach from the start is on no path from it (the 2-D graph
      // joins every pair of cells a motion joins): it is not queued.
      if (nd < d[from] && from_start[from] != Costmap::kLethal) {
        d[from] = nd;
        open.push({nd + to_start(from), nd, from});
      }
    };
    if (col >= margin_lo_c && col < w - margin_hi_c && row >= margin_lo_r &&
        row < cm_.height - margin_hi_r) {
      for (const Shape& sh : shapes) {
        const int from = it.cell - sh.offset;
        if (settled[from]) continue;  // final already: the order is consistent
        double c = 0.0;
        for (std::size_t q = 0; q < sh.cells.size(); ++q)
          c += sh.lengths[q] * cost[from + sh.cells[q]];
        bool blocked = !(c < Costmap::kLethal);
        for (const int q : sh.corners) blocked |= cost[from + q] == Costmap::kLethal;
        if (!blocked) relax(from, c * sh.multiplier);
      }
      continue;
    }
    for (const int k : shapes_) {
      const Motion& m = motions_[k];
      const int pc = col - m.dcol, pr = row - m.drow;
      if (pc < 0 || pr < 0 || pc >= w || pr >= cm_.height) continue;
      const int from = pr * w + pc;
      if (settled[from]) continue;
      double c;
      if (EdgeCost(pc, pr, m, &c)) relax(from, c);
    }
  }
  for (std::size_t c = 0; c < d.size(); ++c)
    if (!settled[c])
      // After an exhausted search, a cell the start reaches but the search did not reaches no
      // goal (+inf); a cell the start cannot reach is never searched (0 is a bound there).
      d[c] = !exhausted ? std::max(0.0, stop - to_start(static_cast<int>(c)))
             : from_start[c] == Costmap::kLethal ? 0.0
                                                 : Costmap::kLethal;
  return d;
}

std::vector<double> LatticePlanner::CellCostToGoBound(int start_cell,
                                                      const std::vector<int>& goal_cells) const {
  if (uses_heading_free_bound()) return HeadingFreeBound(start_cell, goal_cells);
  std::vector<double> grid = GridHeuristic(goal_cells);
  for (double& v : grid) v *= alpha_;
  return grid;
}

LatticePlanResult LatticePlanner::Plan(const LatticePose& start, const LatticePose& goal) {
  const double res = cm_.resolution;
  auto to_cell = [&](const LatticePose& p, const char* what) {
    const double fc = (p.x - cm_.origin.x) / res, fr = (p.y - cm_.origin.y) / res;
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || fc < 0 || fr < 0 || fc >= cm_.width ||
        fr >= cm_.height)
      throw Error(std::string(what) + " (" + std::to_string(p.x) + ", " + std::to_string(p.y) +
                  ") m is off the map");
    const Cell c{static_cast<int>(fc), cm_.height - 1 - static_cast<int>(fr)};
    if (cm_.is_lethal(cm_.index(c)))
      throw Error(std::string(what) + " (" + std::to_string(p.x) + ", " + std::to_string(p.y) +
                  ") m is in an obstacle (col " + std::to_string(c.col) + ", row " +
                  std::to_string(c.row) + ")" +
                  (options_.robot_radius > 0 ? " or within --robot-radius of one" : ""));
    return c;
  };
  const Cell s = to_cell(start, "start"), t = to_cell(goal, "goal");
  auto centre = [&](int cell) {
    return std::array<double, 2>{cm_.origin.x + (cell % cm_.width + 0.5) * res,
                                 cm_.origin.y + (cm_.height - 1 - cell / cm_.width + 0.5) * res};
  };
  // Goal cells and headings.
  const int goal_cell = cm_.index(t);
  std::vector<int> goal_cells{goal_cell};
  const double tol = options_.goal_tolerance / res;
  if (tol > 0)
    for (int dr = -static_cast<int>(tol); dr <= static_cast<int>(tol); ++dr)
      for (int dc = -static_cast<int>(tol); dc <= static_cast<int>(tol); ++dc) {
        const int c = t.col + dc, r = t.row + dr;
        if ((dc || dr) && c >= 0 && r >= 0 && c < cm_.width && r < cm_.height &&
            dc * dc + dr * dr <= tol * tol + 1e-9 && !cm_.is_lethal(r * cm_.width + c))
          goal_cells.push_back(r * cm_.width + c);
      }
  std::vector<char> goal_heading(headings_, 0);
  const bool any_goal_heading = std::isnan(goal.yaw);
  for (int k = 0; k < headings_; ++k)
    goal_heading[k] = any_goal_heading || std::abs(AngleDiff(goal.yaw, set_.heading_angles[k])) <=
                                              options_.yaw_tolerance + 1e-12;
  if (!any_goal_heading) goal_heading[NearestHeading(goal.yaw)] = 1;
  std::vector<char> is_goal_cell(cm_.cost.size(), 0);
  for (int c : goal_cells) is_goal_cell[c] = 1;

  // Heuristic: max(the cell bound, curve or straight-line bound), each consistent.
  const int start_cell = cm_.index(s);
  const std::vector<double> grid = CellCostToGoBound(start_cell, goal_cells);
  const bool curve = curve_bound_ != CurveBound::kNone && !any_goal_heading && tol == 0 &&
                     options_.yaw_tolerance == 0;
  const int goal_k = any_goal_heading ? 0 : NearestHeading(goal.yaw);
  const auto gxy = centre(goal_cell);
  const double kappa = min_cost_ * polyline_ratio_ / res;  // cost per metre of curve length
  // The cheap part (2-D and straight-line bounds) when a state is pushed; the curve bound
  // (Dubins, or Reeds-Shepp with reverse) only when it is popped (lazy A*: a node whose f rises
  // is pushed again), so it is computed about once per expansion instead of once per successor.
  // Both parts are consistent, so is their max. Per cell: the cheap part, and whether the curve
  // bound can exceed it there at all (Reeds-Shepp <= Dubins <= d + (2 + 4 pi) R, the LSL path's
  // arcs and straight; where even that is below the cheap part, the lazy evaluation is skipped).
  std::vector<double> cheap(cm_.cost.size());
  std::vector<char> curve_may_bind(cm_.cost.size(), 0);
  const double lsl = (2.0 + 4.0 * kPi) * set_.turning_radius;
  for (std::size_t cell = 0; cell < cheap.size(); ++cell) {
    const auto xy = centre(static_cast<int>(cell));
    const double d = std::hypot(xy[0] - gxy[0], xy[1] - gxy[1]);
    cheap[cell] = options_.heuristic_weight * std::max(grid[cell], min_cost_ * (d / res - tol));
    curve_may_bind[cell] = curve && options_.heuristic_weight * kappa * (d + lsl) > cheap[cell];
  }
  const bool reeds_shepp = curve_bound_ == CurveBound::kReedsShepp;
  auto curve_heuristic = [&](int st) {
    const auto xy = centre(cell_of(st));
    const double yaw = set_.heading_angles[heading_of(st)], goal_yaw = set_.heading_angles[goal_k];
    return options_.heuristic_weight * kappa *
           (reeds_shepp
                ? ReedsSheppLength(xy[0], xy[1], yaw, gxy[0], gxy[1], goal_yaw, set_.turning_radius)
                : DubinsLength(xy[0], xy[1], yaw, gxy[0], gxy[1], goal_yaw, set_.turning_radius));
  };

  // A*.
  // Per state, in one record (a successor costs one cache miss, not two): g, valid once
  // reached; parent + 1 (s + 1 for a start), 0 = not reached. Whether a state is closed is a
  // bit of its own (2 MiB for a 1024^2 search, so it stays in the cache): a closed successor is
  // skipped without touching its record. A pop reads no record either: a state's entries carry
  // the same h, so the one of least g has the least f and is popped first, and the costlier
  // ones popped later find the state closed. (Two g that round to the same f are equal to
  // within rounding; reading the record to tell them apart cost 13% of the 1024^2 search.)
  struct __attribute__((packed)) Record {  // 12 bytes: more records per cache line
    double g;
    int parent1;
  };
  std::vector<std::uint64_t> closed((static_cast<std::size_t>(num_states_) + 63) / 64, 0);
  auto is_closed = [&closed](int st) { return (closed[st >> 6] >> (st & 63)) & 1u; };
  ZeroArray<Record> rec(num_states_);
  BucketQueue<Node> open(cheap[start_cell], 0.02 * std::max(min_cost_, 1e-300));
  if (grid[start_cell] == Costmap::kLethal)
    throw Error("goal (" + std::to_string(goal.x) + ", " + std::to_string(goal.y) +
                ") m is unreachable from start (" + std::to_string(start.x) + ", " +
                std::to_string(start.y) + ") m");
  for (int k = 0; k < headings_; ++k) {
    if (!std::isnan(start.yaw) && k != NearestHeading(start.yaw)) continue;
    const int st = state(start_cell, k, 0);
    rec[st].g = 0.0;
    rec[st].parent1 = st + 1;
    open.push(MakeNode(cheap[start_cell], 0.0,
                       static_cast<unsigned>((start_cell * headings_ + k) * turns_), st,
                       !curve_may_bind[start_cell]));
  }
  LatticePlanResult out;
  int reached = -1;
  std::vector<Edge> edges;
  while (open.NonEmpty()) {
    const Node n = open.Pop();
    const int st = n.state();
    if (is_closed(st)) continue;  // a costlier entry of a closed state
    if (!n.full()) {
      const double f = n.g + curve_heuristic(st);
      if (f > n.f) {
        open.push(MakeNode(f, n.g, n.rank, st, true));
        continue;
      }
    }
    closed[st >> 6] |= std::uint64_t{1} << (st & 63);
    ++out.expansions;
    const int cell = static_cast<int>(n.rank) / (headings_ * turns_);
    if (is_goal_cell[cell] && goal_heading[heading_of(st)]) {
      reached = st;
      break;
    }
    Successors(st, &edges);
    for (const Edge& e : edges) {
      if (is_closed(e.to)) continue;
      Record& r = rec[e.to];
      const double cost = n.g + e.cost;
      if (r.parent1 == 0 || cost < r.g) {
        r.g = cost;
        r.parent1 = st + 1;
        open.push(MakeNode(cost + cheap[e.cell], cost, e.rank, e.to, !curve_may_bind[e.cell]));
      }
    }
  }
  if (reached < 0)
    throw Error("goal (" + std::to_string(goal.x) + ", " + std::to_string(goal.y) +
                ") m is unreachable from start (" + std::to_string(start.x) + ", " +
                std::to_string(start.y) + ") m on the lattice (its headings and turning radius)");
  out.cost = rec[reached].g;
  if (!std::isfinite(out.cost))
    throw Error("the path's cost overflows a double: the costs are too large (lower the weights)");

  // The path: the motion between each state and its parent (the cheapest one that matches).
  std::vector<int> chain;
  for (int st = reached;; st = rec[st].parent1 - 1) {
    chain.push_back(st);
    if (rec[st].parent1 - 1 == st) break;
  }
  std::reverse(chain.begin(), chain.end());
  const int first = chain.front();
  const auto sxy = centre(cell_of(first));
  out.poses.push_back({sxy[0], sxy[1], set_.heading_angles[heading_of(first)]});
  out.cells.push_back(cell_of(first));
  for (std::size_t k = 1; k < chain.size(); ++k) {
    Successors(chain[k - 1], &edges);
    const Edge* best = nullptr;
    for (const Edge& e : edges)
      if (e.to == chain[k] && (!best || e.cost < best->cost)) best = &e;
    const Motion& m = motions_[best->motion];
    out.steps.push_back({m.primitive, m.reverse});
    out.length += m.length;
    const int from = cell_of(chain[k - 1]);
    const auto o = centre(from);
    for (const PrimitivePose& q : m.poses) out.poses.push_back({o[0] + q.x, o[1] + q.y, q.yaw});
    for (const SweptCell& sc : m.swept) {
      if (sc.length <= 0.0) continue;
      const int c = from + sc.drow * cm_.width + sc.dcol;
      if (c != out.cells.back()) out.cells.push_back(c);
    }
  }
  return out;
}

}  // namespace rabrl
