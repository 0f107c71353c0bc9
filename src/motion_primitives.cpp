#include "rabrl/motion_primitives.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>

#include "rabrl/error.h"

namespace rabrl {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;

double WrapTwoPi(double a) {
  a = std::fmod(a, kTwoPi);
  if (a < 0.0) a += kTwoPi;
  return a >= kTwoPi ? 0.0 : a;
}

// Signed difference b - a in (-pi, pi].
double AngleDiff(double a, double b) {
  double d = std::fmod(b - a, kTwoPi);
  if (d <= -kPi) d += kTwoPi;
  if (d > kPi) d -= kTwoPi;
  return d;
}

double Cross(double ax, double ay, double bx, double by) { return ax * by - ay * bx; }

// The integer direction of heading k of the first quadrant (k < N/4) on the square of half-side
// m = N/8: (m, 0), (m, 1), ..., (m, m), (m - 1, m), ..., (1, m).
std::pair<int, int> QuadrantDirection(int k, int m) {
  if (k <= m) return {m, k};
  return {2 * m - k, m};
}

// One curve of the generator: straight then arc, or arc then straight, in metres.
struct Curve {
  double straight_before = 0.0, radius = 0.0, turn = 0.0, straight_after = 0.0;
  double length() const { return straight_before + radius * std::abs(turn) + straight_after; }
};

// nav2's construction: lines through the start (heading a) and the end point p (heading b) meet
// at I; the arc is tangent to both at distance min(|I|, |p - I|) from I, a straight segment makes
// up the rest. Empty when I is behind the start or past the end.
std::optional<Curve> ArcAndStraight(double a, double b, double px, double py) {
  const double ux = std::cos(a), uy = std::sin(a), vx = std::cos(b), vy = std::sin(b);
  const double det = Cross(ux, uy, vx, vy);
  if (std::abs(det) < 1e-12) return std::nullopt;
  const double d1 = Cross(px, py, vx, vy) / det;  // I = d1 u
  const double d2 = Cross(ux, uy, px, py) / det;  // I = p - d2 v
  if (d1 <= 1e-12 || d2 <= 1e-12) return std::nullopt;
  Curve c;
  c.turn = AngleDiff(a, b);
  const double d = std::min(d1, d2);
  c.radius = d / std::tan(std::abs(c.turn) / 2.0);
  c.straight_before = d1 - d;
  c.straight_after = d2 - d;
  return c;
}

// Pose at arc length s along the curve from the origin with heading a.
PrimitivePose PoseAt(const Curve& c, double a, double s) {
  const double ux = std::cos(a), uy = std::sin(a);
  if (s <= c.straight_before) return {s * ux, s * uy, a};
  const double ax = c.straight_before * ux, ay = c.straight_before * uy;
  const double arc = c.radius * std::abs(c.turn);
  const double sign = c.turn > 0 ? 1.0 : -1.0;
  // Centre to the left (left turn) or right of the heading.
  const double cx = ax - sign * c.radius * uy, cy = ay + sign * c.radius * ux;
  const double phi = std::min(s - c.straight_before, arc) / c.radius;
  const double h = a + sign * phi;
  const double x = cx + sign * c.radius * std::sin(h), y = cy - sign * c.radius * std::cos(h);
  if (s <= c.straight_before + arc) return {x, y, h};
  const double rest = s - c.straight_before - arc;
  return {x + rest * std::cos(h), y + rest * std::sin(h), h};
}

MotionPrimitive SampledPrimitive(const Curve& c, double a, int start, int end, double end_yaw,
                                 double end_x, double end_y, double spacing) {
  MotionPrimitive p;
  p.start_heading = start;
  p.end_heading = end;
  p.left_turn = c.turn >= 0.0;
  p.radius = c.radius;
  p.arc_length = c.radius * std::abs(c.turn);
  p.straight_length = c.straight_before + c.straight_after;
  p.length = c.length();
  const int n = std::max(1, static_cast<int>(std::ceil(p.length / spacing - 1e-9)));
  for (int k = 1; k < n; ++k) {
    PrimitivePose q = PoseAt(c, a, p.length * k / n);
    q.yaw = WrapTwoPi(q.yaw);
    p.poses.push_back(q);
  }
  p.poses.push_back({end_x, end_y, end_yaw});  // exact, not the curve's rounding
  return p;
}

}  // namespace

void ValidatePrimitiveGeneratorOptions(const PrimitiveGeneratorOptions& o) {
  if (!(o.turning_radius > 0.0) || !std::isfinite(o.turning_radius))
    throw Error("--turning-radius must be a positive number of metres");
  if (!(o.resolution > 0.0) || !std::isfinite(o.resolution))
    throw Error("--resolution must be a positive number of metres per cell");
  if (o.num_headings < 8 || o.num_headings > 128 || o.num_headings % 8 != 0)
    throw Error("--headings must be a multiple of 8 from 8 to 128, got " +
                std::to_string(o.num_headings));
  if (o.max_heading_change < 1 || o.max_heading_change > o.num_headings / 4)
    throw Error("--max-heading-change must be 1 to a quarter of the headings");
  if (!(o.pose_spacing > 0.0) || o.pose_spacing > 1.0)
    throw Error("--pose-spacing must be in (0, 1] cells");
  if (o.turning_radius / o.resolution > 1000.0)
    throw Error("--turning-radius is more than 1000 cells: use a coarser --resolution");
}

std::vector<double> LatticeHeadings(int n) {
  const int m = n / 8;
  std::vector<double> out;
  for (int i = -m; i <= m; ++i) {
    out.push_back(std::atan2(-m, i));
    out.push_back(std::atan2(m, i));
    if (i != -m && i != m) {
      out.push_back(std::atan2(i, -m));
      out.push_back(std::atan2(i, m));
    }
  }
  for (double& a : out) a = WrapTwoPi(a);
  std::sort(out.begin(), out.end());
  return out;
}

MotionPrimitiveSet GeneratePrimitives(const PrimitiveGeneratorOptions& o) {
  ValidatePrimitiveGeneratorOptions(o);
  const int n = o.num_headings, m = n / 8, quarter = n / 4;
  MotionPrimitiveSet set;
  set.motion_model = "ackermann";
  set.turning_radius = o.turning_radius;
  set.grid_resolution = o.resolution;
  set.heading_angles = LatticeHeadings(n);
  set.allow_reverse = o.allow_reverse;
  const double res = o.resolution, spacing = o.pose_spacing * res;
  const auto& ang = set.heading_angles;
  // End points searched in a square big enough for a turn of max_heading_change at the radius.
  const int reach = static_cast<int>(std::ceil(2.5 * o.turning_radius / res)) + 2 * m + 2;
  if (static_cast<double>(reach) * reach * o.num_headings * o.max_heading_change > 4e9)
    throw Error("the primitive search is too large: lower --turning-radius / --resolution");
  std::vector<MotionPrimitive> first_quadrant;
  for (int s = 0; s < quarter; ++s) {
    auto [dx, dy] = QuadrantDirection(s, m);
    const int g = std::gcd(dx, dy);
    dx /= g;
    dy /= g;
    first_quadrant.push_back(SampledPrimitive({std::hypot(dx, dy) * res, 0.0, 0.0, 0.0}, ang[s], s,
                                              s, ang[s], dx * res, dy * res, spacing));
    for (int delta = -o.max_heading_change; delta <= o.max_heading_change; ++delta) {
      if (delta == 0) continue;
      const int e = (s + delta + n) % n;
      // Two curves per heading change: the shortest, and the tightest (radius nearest R, then
      // shortest), which follows a Dubins arc of radius R best.
      std::optional<Curve> shortest, tightest;
      int sx = 0, sy = 0, tx = 0, ty = 0;
      for (int ex = -reach; ex <= reach; ++ex)
        for (int ey = -reach; ey <= reach; ++ey) {
          const auto c = ArcAndStraight(ang[s], ang[e], ex * res, ey * res);
          if (!c || c->radius < o.turning_radius * (1.0 - 1e-12)) continue;
          // Ties go to the first end point in (x, y) order: the same file each run.
          if (!shortest || c->length() < shortest->length() - 1e-12) {
            shortest = c;
            sx = ex;
            sy = ey;
          }
          if (!tightest || c->radius < tightest->radius - 1e-12 ||
              (c->radius < tightest->radius + 1e-12 && c->length() < tightest->length() - 1e-12)) {
            tightest = c;
            tx = ex;
            ty = ey;
          }
        }
      if (!shortest)
        throw Error("no primitive from heading " + std::to_string(s) + " to " + std::to_string(e) +
                    " within " + std::to_string(reach) + " cells");
      first_quadrant.push_back(
          SampledPrimitive(*shortest, ang[s], s, e, ang[e], sx * res, sy * res, spacing));
      if (tx != sx || ty != sy)
        first_quadrant.push_back(
            SampledPrimitive(*tightest, ang[s], s, e, ang[e], tx * res, ty * res, spacing));
    }
  }
  // The other quadrants: rotations by 90 degrees, (x, y) -> (-y, x), heading + N/4.
  for (int q = 0; q < 4; ++q)
    for (const MotionPrimitive& p0 : first_quadrant) {
      MotionPrimitive p = p0;
      p.start_heading = (p0.start_heading + q * quarter) % n;
      p.end_heading = (p0.end_heading + q * quarter) % n;
      for (PrimitivePose& pose : p.poses) {
        for (int k = 0; k < q; ++k) pose = {-pose.y, pose.x, pose.yaw};
        pose.yaw = WrapTwoPi(pose.yaw + q * kPi / 2.0);
      }
      // Rotating exact cell offsets by 90 degrees keeps them exact; snap the last pose.
      PrimitivePose& last = p.poses.back();
      last.x = std::round(last.x / res) * res;
      last.y = std::round(last.y / res) * res;
      last.yaw = ang[p.end_heading];
      set.primitives.push_back(std::move(p));
    }
  std::stable_sort(set.primitives.begin(), set.primitives.end(),
                   [](const MotionPrimitive& a, const MotionPrimitive& b) {
                     return a.start_heading < b.start_heading;
                   });
  for (std::size_t k = 0; k < set.primitives.size(); ++k)
    set.primitives[k].id = static_cast<int>(k);
  return set;
}

void ValidatePrimitives(const MotionPrimitiveSet& set, const std::string& where) {
  const int n = set.num_headings();
  if (n < 1) throw Error(where + ": no heading angles");
  if (!(set.grid_resolution > 0.0) || !std::isfinite(set.grid_resolution))
    throw Error(where + ": grid_resolution must be a positive number of metres");
  if (!(set.turning_radius >= 0.0) || !std::isfinite(set.turning_radius))
    throw Error(where + ": turning_radius must be a non-negative number of metres");
  for (int k = 0; k < n; ++k) {
    const double a = set.heading_angles[k];
    if (!std::isfinite(a) || a < 0.0 || a >= kTwoPi + 1e-9)
      throw Error(where + ": heading angle " + std::to_string(k) + " is not in [0, 2 pi)");
    if (k > 0 && !(a > set.heading_angles[k - 1]))
      throw Error(where + ": heading angles must increase (angle " + std::to_string(k) + ")");
  }
  if (set.primitives.empty()) throw Error(where + ": no primitives");
  const double res = set.grid_resolution;
  for (const MotionPrimitive& p : set.primitives) {
    const std::string at = where + ": primitive " + std::to_string(p.id);
    if (p.start_heading < 0 || p.start_heading >= n || p.end_heading < 0 || p.end_heading >= n)
      throw Error(at + ": heading index out of range 0.." + std::to_string(n - 1));
    if (p.poses.empty()) throw Error(at + ": no poses");
    if (!(p.cost_multiplier >= 1.0) || !std::isfinite(p.cost_multiplier))
      throw Error(at + ": cost multiplier must be a number >= 1");
    double polyline = 0.0, px = 0.0, py = 0.0;
    for (const PrimitivePose& q : p.poses) {
      if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.yaw))
        throw Error(at + ": a pose is not finite");
      polyline += std::hypot(q.x - px, q.y - py);
      px = q.x;
      py = q.y;
    }
    const PrimitivePose& e = p.poses.back();
    const double cx = e.x / res, cy = e.y / res;
    if (std::abs(cx - std::round(cx)) > 1e-3 || std::abs(cy - std::round(cy)) > 1e-3)
      throw Error(at + ": ends at (" + std::to_string(e.x) + ", " + std::to_string(e.y) +
                  ") m, not on a cell centre of resolution " + std::to_string(res) + " m");
    if (std::abs(AngleDiff(e.yaw, set.heading_angles[p.end_heading])) > 1e-3)
      throw Error(at + ": its last yaw differs from its end heading's angle");
    if (!std::isfinite(p.length) || p.length < polyline * (1.0 - 1e-3) - 1e-4)
      throw Error(at + ": trajectory_length " + std::to_string(p.length) +
                  " m is shorter than its poses' polyline (" + std::to_string(polyline) + " m)");
  }
}

}  // namespace rabrl
