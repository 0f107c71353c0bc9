#include "rabrl/reeds_shepp.h"

#include <algorithm>
#include <cmath>
#include <limits>

// Written from the geometry of the turning circles, not from the families' closed forms: in
// units of R, a pose at p with heading u has a turning circle of each side s (+1 left, -1 right)
// centred at p + s n(u), n(u) the left normal. On the circle of centre c and side s the heading
// u is reached at the point c - s n(u), so a car on a circle can reach any heading and the arc
// between headings u and v is the angle between them, either way round (a cusp turns it back):
// the shorter is |atan2(u x v, u . v)|. Each family is a chain of circles joined where they touch
// (centres 2 apart, opposite sides) or by a common tangent; the few chains of each family whose
// junction headings follow from the ends are enumerated. Each chain's length is an admissible
// path's, and the chains include every sufficient family's shortest (Reeds and Shepp 1990): the
// shortest of them is the Reeds-Shepp length. The tests check it against the families' closed
// forms (tests/reeds_shepp_oracle.h).
namespace rabrl {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Vec {
  double x, y;
};
Vec operator+(Vec a, Vec b) { return {a.x + b.x, a.y + b.y}; }
Vec operator-(Vec a, Vec b) { return {a.x - b.x, a.y - b.y}; }
Vec operator*(double k, Vec a) { return {k * a.x, k * a.y}; }
double Dot(Vec a, Vec b) { return a.x * b.x + a.y * b.y; }
double Cross(Vec a, Vec b) { return a.x * b.y - a.y * b.x; }
double Norm(Vec a) { return std::sqrt(a.x * a.x + a.y * a.y); }
Vec Left(Vec u) { return {-u.y, u.x}; }                             // u turned by +pi/2: n(u)
Vec Right(Vec u) { return {u.y, -u.x}; }                            // u turned by -pi/2
Vec Turned(Vec u, double s) { return s > 0 ? Left(u) : Right(u); }  // by s pi/2
Vec HeadingOfNormal(Vec n) { return Right(n); }                     // the u with n(u) = n

// The shorter arc between headings a and b (radians of arc = length in units of R).
double Arc(Vec a, Vec b) { return std::abs(std::atan2(Cross(a, b), Dot(a, b))); }
// The chord |a - b| <= Arc(a, b), without a libm call: candidates whose chords already reach the
// shortest so far are dropped before their arcs are computed.
double Chord(Vec a, Vec b) { return Norm(a - b); }

// sqrt of x, with x slightly below 0 (rounding at a family's boundary) taken as 0; -1 when x is
// clearly negative.
double SqrtAtBoundary(double x) {
  if (x >= 0) return std::sqrt(x);
  return x > -1e-9 ? 0.0 : -1.0;
}

struct Pose {
  Vec p, u;
};
Vec Centre(const Pose& q, double side) { return q.p + side * Left(q.u); }

struct Shortest {
  double length = kInf;
  void Offer(double l) { length = std::min(length, l); }
};

// The headings u with n(u) . delta = k (|delta| = D > 0): D sin(psi - theta) = k, two solutions
// theta = psi - beta and psi - pi + beta with sin beta = k / D. Returns how many (0 or 2); the
// straight between the two tangent points then has length |u . delta| = D cos beta.
int TangentHeadings(Vec delta, double k, Vec out[2]) {
  const double d = Norm(delta);
  const double r = k / d, c = SqrtAtBoundary(1.0 - r * r);
  if (c < 0) return 0;
  const Vec e = (1.0 / d) * delta;
  out[0] = {e.x * c + e.y * r, -e.x * r + e.y * c};       // e turned by -beta
  out[1] = {-(e.x * c - e.y * r), -(e.x * r + e.y * c)};  // -(e turned by +beta)
  return 2;
}

// Circles c[0..n) of alternating sides, c[0] of side s, each touching the next: the heading at
// the contact of c[i] (side s_i) and c[i+1] satisfies n(u) = s_i (c[i] - c[i+1]) / 2.
// Stops at `bound` (the shortest so far): each arc only adds, so a longer prefix cannot win.
double ChainLength(const Pose& a, const Pose& b, const Vec* c, int n, double s, double bound) {
  Vec h[4];
  double chords = 0.0;
  for (int i = 0; i + 1 < n; ++i, s = -s) {
    h[i] = HeadingOfNormal((0.5 * s) * (c[i] - c[i + 1]));
    chords += Chord(i ? h[i - 1] : a.u, h[i]);
  }
  if (chords + Chord(h[n - 2], b.u) >= bound) return kInf;
  double length = 0.0;
  Vec u = a.u;
  for (int i = 0; i + 1 < n && length < bound; ++i) {
    length += Arc(u, h[i]);
    u = h[i];
  }
  return length < bound ? length + Arc(u, b.u) : kInf;
}

// CSC: the straight on a common tangent of a's circle A (side sa) and b's circle B (side sb).
// Tangent points A - sa n(u) and B - sb n(u) differ along u only: n(u) . (B - A) = sb - sa.
void Csc(const Pose& a, const Pose& b, double sa, double sb, Shortest* best) {
  const Vec delta = Centre(b, sb) - Centre(a, sa);
  Vec u[2];
  for (int k = 0, n = TangentHeadings(delta, sb - sa, u); k < n; ++k) {
    const double straight = std::abs(Dot(u[k], delta));
    if (straight + Chord(a.u, u[k]) + Chord(u[k], b.u) >= best->length) continue;
    const double arc1 = Arc(a.u, u[k]);
    if (straight + arc1 < best->length) best->Offer(straight + arc1 + Arc(u[k], b.u));
  }
}

// C|C|C, CC|C, C|CC: A and B of side s, a middle circle M touching both (|M - A| = |M - B| = 2),
// on either side of AB.
void Ccc(const Pose& a, const Pose& b, double s, Shortest* best) {
  const Vec A = Centre(a, s), B = Centre(b, s), delta = B - A;
  const double d = Norm(delta), h = SqrtAtBoundary(4.0 - 0.25 * d * d);
  if (h < 0) return;
  const Vec w = (1.0 / d) * Left(delta), mid = 0.5 * (A + B);
  for (double side : {1.0, -1.0}) {
    const Vec c[3] = {A, mid + (side * h) * w, B};
    best->Offer(ChainLength(a, b, c, 3, s, best->length));
  }
}

// CC_u|C_uC and C|C_uC_u|C: A (side s), M1, M2, B (side -s) each touching the next, the two
// middle arcs of equal length. Equal arcs make the triangles A M1 M2 and M1 M2 B congruent, so
// B is A's image under the mirror across M1M2's bisector (M1M2 parallel to AB) or under the
// half turn about M1M2's midpoint (which is then AB's midpoint).
void Cccc(const Pose& a, const Pose& b, double s, Shortest* best) {
  const Vec A = Centre(a, s), B = Centre(b, -s), delta = B - A;
  const double d = Norm(delta);
  const Vec e = (1.0 / d) * delta, w = Left(e);
  for (double g : {1.0, -1.0}) {  // mirror: M2 - M1 = 2 g e, M1 = A + t e + h w
    const double t = 0.5 * (d - 2.0 * g), h = SqrtAtBoundary(4.0 - t * t);
    if (h < 0) continue;
    for (double side : {1.0, -1.0}) {
      const Vec m1 = A + t * e + (side * h) * w;
      const Vec c[4] = {A, m1, m1 + (2.0 * g) * e, B};
      best->Offer(ChainLength(a, b, c, 4, s, best->length));
    }
  }
  // Half turn: M1 = O + v, M2 = O - v, |v| = 1; |M1 - A| = 2 gives v . delta = 3 - d^2 / 4.
  const double cg = (3.0 - 0.25 * d * d) / d, sg = SqrtAtBoundary(1.0 - cg * cg);
  if (sg < 0) return;
  const Vec o = 0.5 * (A + B);
  for (double side : {1.0, -1.0}) {
    const Vec v = cg * e + (side * sg) * w;
    const Vec c[4] = {A, o + v, o - v, B};
    best->Offer(ChainLength(a, b, c, 4, s, best->length));
  }
}

// C|C_pi/2 SC: A (side sa), M1 (side -sa) touching it at heading u1, a quarter turn on M1 to
// heading u2 = u1 turned by sigma pi/2, the straight along u2 tangent to M1 and to B (side sb).
// With M1 = A - 2 sa n(u1) and n(u2) . n(u1) = 0 the tangency is n(u2) . (B - A) = sa + sb, and
// the straight is |u2 . (B - M1)| = |u2 . (B - A) + 2 sa sigma|. The family's mirror CSC_pi/2|C
// is this one driven from b to a.
void CcSc(const Pose& a, const Pose& b, double sa, double sb, Shortest* best) {
  const Vec delta = Centre(b, sb) - Centre(a, sa);
  Vec u2[2];
  for (int k = 0, n = TangentHeadings(delta, sa + sb, u2); k < n; ++k) {
    const double along = Dot(u2[k], delta);
    const Vec u1 = Turned(u2[k], -1.0);
    if (0.5 * kPi + Chord(u2[k], b.u) +
            std::min(std::abs(along + 2.0 * sa) + Chord(a.u, u1),
                     std::abs(along - 2.0 * sa) + Chord(a.u, -1.0 * u1)) >=
        best->length)
      continue;
    // u1 for sigma = -1 is the opposite of u1 for sigma = +1: its arc from a.u is pi less it.
    const double arc1 = Arc(a.u, u1), rest = 0.5 * kPi + Arc(u2[k], b.u);
    best->Offer(arc1 + std::abs(along + 2.0 * sa) + rest);
    best->Offer(kPi - arc1 + std::abs(along - 2.0 * sa) + rest);
  }
}

// C|C_pi/2 SC_pi/2|C: as CcSc at both ends, M2 (side -sb) touching B at heading u3 = u2 turned by
// -sigma2 pi/2. Tangency: n(u2) . (B - A) = sa - sb; straight |u2 . (B - A) - 2 sb sigma2 + 2 sa
// sigma1|.
void CcScc(const Pose& a, const Pose& b, double sa, double sb, Shortest* best) {
  const Vec delta = Centre(b, sb) - Centre(a, sa);
  Vec u2[2];
  for (int k = 0, n = TangentHeadings(delta, sa - sb, u2); k < n; ++k) {
    const double along = Dot(u2[k], delta);
    // The straight is |along + {0, +-4}|: at least |along| - 4.
    const Vec v = Turned(u2[k], -1.0);
    const double ends = std::min(Chord(a.u, v), Chord(a.u, -1.0 * v)) +
                        std::min(Chord(v, b.u), Chord(-1.0 * v, b.u));
    if (kPi + std::max(0.0, std::abs(along) - 4.0) + ends >= best->length) continue;
    // As in CcSc, sigma = -1 turns each end's arc into pi less it.
    const double arc1 = Arc(a.u, v), arc3 = Arc(v, b.u);
    for (double s1 : {1.0, -1.0})
      for (double s2 : {1.0, -1.0})
        best->Offer((s1 > 0 ? arc1 : kPi - arc1) + kPi +
                    std::abs(along - 2.0 * sb * s2 + 2.0 * sa * s1) + (s2 > 0 ? arc3 : kPi - arc3));
  }
}

// The smallest distance between a turning circle's centre of a and one of b.
double ClosestCentres(const Pose& a, const Pose& b) {
  double d = kInf;
  for (double sa : {1.0, -1.0})
    for (double sb : {1.0, -1.0}) d = std::min(d, Norm(Centre(b, sb) - Centre(a, sa)));
  return d;
}

double UnitLength(const Pose& a, const Pose& b) {
  Shortest best;
  for (double sa : {1.0, -1.0})  // CSC first: it is most often the shortest, and prunes the rest
    for (double sb : {1.0, -1.0}) Csc(a, b, sa, sb, &best);
  for (double sa : {1.0, -1.0}) {
    Ccc(a, b, sa, &best);
    Cccc(a, b, sa, &best);
    for (double sb : {1.0, -1.0}) {
      CcSc(a, b, sa, sb, &best);
      CcSc(b, a, sb, sa, &best);
      CcScc(a, b, sa, sb, &best);
    }
  }
  return best.length;
}

}  // namespace

double ReedsSheppLength(double x0, double y0, double yaw0, double x1, double y1, double yaw1,
                        double radius) {
  const Pose a{{x0 / radius, y0 / radius}, {std::cos(yaw0), std::sin(yaw0)}};
  Pose b{{x1 / radius, y1 / radius}, {std::cos(yaw1), std::sin(yaw1)}};
  // Coincident circles leave a family's chain undetermined (a continuum of them): move b along
  // its heading by eps instead, a straight of length eps, so by the triangle inequality the
  // length from a to the moved b, less eps, is a lower bound within eps.
  constexpr double kDegenerate = 1e-6, kEps = 1e-5;
  if (ClosestCentres(a, b) >= kDegenerate) return radius * UnitLength(a, b);
  for (int k = 1;; ++k) {
    const double eps = (k % 2 ? 1.0 : -1.0) * kEps * ((k + 1) / 2);
    Pose moved = b;
    moved.p = b.p + eps * b.u;
    if (ClosestCentres(a, moved) >= kDegenerate || k == 8)
      return radius * std::max(0.0, UnitLength(a, moved) - std::abs(eps));
  }
}

}  // namespace rabrl
