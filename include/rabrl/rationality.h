#pragma once
// The demonstrator's rationality tau (docs/model.md, "Rationality"): an inverse temperature of
// the robot model,
//   P(xi | w, tau) = exp(-tau C_w(xi)) / Z_{w,tau}(start, goal),
// with C_w the costmap's cost (kappa_w - r_w per cell length; b stays the planning scale, so
// costmaps and A* paths do not depend on tau). tau has a log-uniform prior on
// [tau_min, tau_max] and is marginalised out of the likelihood:
//   L(w) = 1 / (u_max - u_min) * integral exp(ell_w(u)) du,   u = ln tau,
//   ell_w(u) = beta sum_i log P(xi_i | w, e^u).
// A cost field tau (kappa_w - r_w) is the weights tau w with base cost tau b, so every
// (w, tau) is one ordinary solve.
//
// Quadrature. ell_w is smooth and concave in tau (-tau C(xi) is linear in tau and log Z a
// log-sum-exp of affine functions of tau, hence convex). It is evaluated at nodes in u and
// interpolated between them by a not-a-knot cubic spline in u, clamped to concavity's bounds;
// the integral of exp(ell) is taken by Simpson's rule on 16 sub-intervals of each piece. Concavity
// bounds ell between nodes from above (the neighbouring chords, extended) and from below (the
// chord), which lets the posterior skip vectors that cannot carry mass (posterior.h).
#include <string>
#include <vector>

namespace rabrl {

struct RationalityOptions {
  // The prior's range. tau_min * b must be at least 1.7627 (MinimumFiniteTau), where
  // 4 e^-x + 4 e^-(sqrt2 x) = 1: then every move's weight sums to less than 1 per cell and Z is
  // finite on every map. tau_min = tau_max fixes tau (tau = 1 is the model without tau).
  double tau_min = 1.0;
  double tau_max = 64.0;
  int initial_nodes = 3;             // equally spaced in u, both ends included (>= 3)
  double marginal_tolerance = 1e-3;  // refine until no marginal changes by more than this
  int max_levels = 10;               // halvings of the node spacing
  double prune_margin = 30.0;        // nats; see posterior.h
  bool fixed() const { return tau_min == tau_max; }
  bool Validate(double base_cost, std::string* error) const;
};

// The smallest tau with a finite Z on every map for base cost b: 1.7627 / b.
double MinimumFiniteTau(double base_cost);

// ell at nodes u (sorted, distinct), its interpolant and bounds.
class TauCurve {
 public:
  void Add(double u, double ell);  // keeps the nodes sorted; a repeated u replaces
  const std::vector<double>& u() const { return u_; }
  const std::vector<double>& ell() const { return ell_; }
  // The interpolant at u (u_min <= u <= u_max of the nodes; a single node is a constant).
  double operator()(double u) const;
  // log of (1 / (b - a)) * integral over [a, b] of exp(interpolant): the tau-averaged likelihood.
  // [a, b] must be the nodes' range (a single node: its value; no node: -inf, no mass).
  double LogAverage() const;
  // The same with the chords in tau (a lower bound of a concave ell).
  double LogAverageLowerBound() const;
  // An upper bound of ell over the nodes' range from concavity in tau (and ell <= 0); +0 when
  // fewer than three nodes bound nothing.
  double UpperBound() const;
  // The same per piece between nodes j and j + 1.
  std::vector<double> IntervalUpperBounds() const;
  // The share of the average that falls between nodes j and j + 1.
  std::vector<double> IntervalShares() const;

 private:
  void Fit() const;  // the spline's second derivatives, cached until a node is added
  std::vector<double> u_, ell_;
  mutable std::vector<double> m_;
  mutable bool fitted_ = false;
};

// tau's posterior on a grid of u, given the log weight of each curve (log prior + nothing else).
struct TauPosterior {
  bool marginalised = false;  // false: tau was fixed
  double tau_min = 1, tau_max = 1;
  std::vector<double> tau, density;  // density per unit of ln tau, on an even grid in ln tau
  double mean = 1, median = 1, mode = 1, q05 = 1, q95 = 1;
  bool at_lower_end = false, at_upper_end = false;  // density there >= 10% of its maximum
  std::string BriefReport() const;
};
TauPosterior MakeTauPosterior(const std::vector<TauCurve>& curves,
                              const std::vector<double>& log_weight, double tau_min,
                              double tau_max);

}  // namespace rabrl
