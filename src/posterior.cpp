#include "rabrl/posterior.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "rabrl/error.h"

namespace rabrl {

const char* LikelihoodKindToString(LikelihoodKind k) {
  return k == LikelihoodKind::kMaxEnt ? "maxent" : "paper";
}

bool StringToLikelihoodKind(const std::string& text, LikelihoodKind* k) {
  if (text == "maxent")
    *k = LikelihoodKind::kMaxEnt;
  else if (text == "paper")
    *k = LikelihoodKind::kPaper;
  else
    return false;
  return true;
}

bool PosteriorOptions::Validate(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(beta >= 0.0 && beta <= 1.0)) return fail("beta must be in [0, 1]");
  if (!(epsilon >= 0.0 && epsilon <= 1.0)) return fail("epsilon must be in [0, 1]");
  if (values.empty()) return fail("W is empty");
  if (!(max_vectors >= 1)) return fail("max_vectors must be >= 1");
  return true;
}

double NormalizedEntropy(const std::vector<double>& p) {
  if (p.size() < 2) return 0.0;
  if (std::adjacent_find(p.begin(), p.end(), std::not_equal_to<>()) == p.end()) return 1.0;
  double h = 0.0;
  for (double v : p)
    if (v > 0.0) h -= v * std::log2(v);
  return std::clamp(h / std::log2(static_cast<double>(p.size())), 0.0, 1.0);
}

namespace {
// A feature's entropy, mean and risk-averse weight from its marginal (Eqs. 14-15).
void Select(const RewardSpace& space, double epsilon, FeatureUncertainty* u) {
  u->entropy = NormalizedEntropy(u->marginal);
  u->mean = 0.0;
  for (std::size_t j = 0; j < u->marginal.size(); ++j)
    u->mean += u->marginal[j] * space.values()[j];
  if (u->entropy >= 1.0 - epsilon) {
    u->selected = space.values().front();
    u->rule = "lowest";
  } else {
    u->selected = u->mean;
    u->rule = "mean";
  }
}
}  // namespace

Posterior PosteriorFromLogTerms(const RewardSpace& space, std::vector<double> log_prior,
                                std::vector<double> log_likelihood, double epsilon,
                                const UnseenSum* unseen) {
  if (space.sums_unseen() && !unseen)
    throw Error("posterior: a space that sums unseen features out needs its prior's sums");
  const long n = space.size();
  if (static_cast<long>(log_prior.size()) != n || static_cast<long>(log_likelihood.size()) != n)
    throw Error("posterior: term count does not match the reward space");
  Posterior post;
  post.features = space.features();
  post.seen = space.seen();
  post.summed = space.summed();
  post.gauge = space.gauge();
  post.values = space.values();
  post.vectors = space.all();
  post.log_prior = std::move(log_prior);
  post.log_likelihood = std::move(log_likelihood);
  std::vector<double> joint(n);
  for (long i = 0; i < n; ++i) {
    if (post.log_prior[i] != -INFINITY &&
        (std::isnan(post.log_likelihood[i]) || post.log_likelihood[i] == INFINITY))
      throw Error("posterior: log likelihood of w = " +
                  FormatWeights(post.features, post.vectors[i]) + " is not a number");
    // Zero prior means zero posterior whatever the likelihood says.
    joint[i] =
        post.log_prior[i] == -INFINITY ? -INFINITY : post.log_prior[i] + post.log_likelihood[i];
  }
  const double z = LogSumExp(joint);
  if (!std::isfinite(z)) throw Error("posterior: every reward vector has probability zero");
  post.log_posterior.resize(n);
  post.posterior.resize(n);
  for (long i = 0; i < n; ++i) {
    post.log_posterior[i] = joint[i] - z;
    post.posterior[i] = std::exp(post.log_posterior[i]);
  }
  const int D = space.dimension(), K = space.num_values();
  post.mean_vector.assign(D, 0.0);
  std::vector<std::vector<double>> summed_marginals;
  if (space.sums_unseen()) {
    // The mode of the whole space and the summed features' marginals (unseen_sum.h).
    long block = 0;
    std::vector<int> digits;
    unseen->Mode(post.log_likelihood, &block, &digits);
    post.map_vector = post.vectors[block];
    for (int k = 0, j = 0; k < D; ++k)
      if (space.summed()[k]) post.map_vector[k] = space.values()[digits[j++]];
    summed_marginals = unseen->Marginals(post.log_likelihood);
  } else {
    long best = 0;
    for (long i = 1; i < n; ++i)
      if (post.log_posterior[i] > post.log_posterior[best]) best = i;
    post.map_vector = post.vectors[best];
  }
  for (int k = 0, j = 0; k < D; ++k) {
    FeatureUncertainty u;
    u.name = space.features()[k];
    if (space.summed()[k]) {
      u.marginal = summed_marginals[j++];
      Select(space, epsilon, &u);
      post.mean_vector[k] = u.mean;
      post.selected.push_back(u.selected);
      post.uncertainty.push_back(u);
      continue;
    }
    // Marginal in log space, then normalised: the masses span many orders of magnitude.
    std::vector<std::vector<double>> members(K);
    for (long i = 0; i < n; ++i) members[space.digit(i, k)].push_back(post.log_posterior[i]);
    std::vector<double> lm(K);
    for (int j = 0; j < K; ++j) lm[j] = LogSumExp(members[j]);
    const double lz = LogSumExp(lm);
    u.marginal.resize(K);
    const bool uniform =
        std::adjacent_find(lm.begin(), lm.end(), std::not_equal_to<>()) == lm.end();
    for (int j = 0; j < K; ++j) u.marginal[j] = uniform ? 1.0 / K : std::exp(lm[j] - lz);
    Select(space, epsilon, &u);
    post.mean_vector[k] = u.mean;
    post.selected.push_back(u.selected);
    post.uncertainty.push_back(u);
  }
  return post;
}

RewardSpace MakeRewardSpace(const FeatureMap& map, const PosteriorOptions& options) {
  const bool invariant = IsShiftInvariant(map);
  const Gauge gauge = options.gauge ? *options.gauge : (invariant ? Gauge::kSeenMax : Gauge::kNone);
  if (gauge == Gauge::kSeenMax && !invariant)
    throw Error(
        "the gauge seen-max needs a label map (every free cell's features summing to one "
        "value, so that a common shift of the weights changes no cost); use --gauge none");
  const std::vector<bool> seen = FeaturesWithCells(map);
  // The whole space's size, as RewardSpace counts it, without enumerating it.
  const double K = static_cast<double>(options.values.size());
  const int D = map.num_features();
  const int S = static_cast<int>(std::count(seen.begin(), seen.end(), true));
  const double whole = gauge == Gauge::kNone
                           ? std::pow(K, D)
                           : std::pow(K, D - S) * (std::pow(K, S) - std::pow(K - 1.0, S));
  if (whole > options.max_vectors && S < D)
    return RewardSpace::SumUnseen(map.feature_names(), options.values, seen, gauge,
                                  options.max_vectors);
  return RewardSpace(map.feature_names(), options.values, seen, gauge, options.max_vectors);
}

namespace {
double LogSumExpOf(double a, double b) {
  const double m = std::max(a, b);
  return m == -INFINITY ? m : m + std::log(std::exp(a - m) + std::exp(b - m));
}

// The log prior mass of each class for tau's posterior, -inf for classes more than 50 nats
// below the best (they add nothing a double holds; skipping them is for speed only).
std::vector<double> RelevantClassWeights(const std::vector<double>& log_prior_mass,
                                         const std::vector<double>& class_ll) {
  double top = -INFINITY;
  for (std::size_t k = 0; k < class_ll.size(); ++k)
    top = std::max(top, log_prior_mass[k] + class_ll[k]);
  std::vector<double> lw(class_ll.size(), -INFINITY);
  for (std::size_t k = 0; k < class_ll.size(); ++k)
    if (log_prior_mass[k] + class_ll[k] > top - 50.0) lw[k] = log_prior_mass[k];
  return lw;
}

// Every marginal of every prior from per-class log likelihoods, flattened (prior, feature,
// value), for the quadrature's refinement test.
std::vector<double> AllMarginals(const RewardSpace& space,
                                 const std::vector<std::vector<double>>& log_priors,
                                 const std::vector<long>& class_of,
                                 const std::vector<double>& class_ll) {
  const int D = space.dimension(), K = space.num_values();
  std::vector<double> out;
  for (const auto& lp : log_priors) {
    std::vector<double> lm(static_cast<std::size_t>(D) * K, -INFINITY);
    double z = -INFINITY;
    for (long i = 0; i < space.size(); ++i) {
      if (lp[i] == -INFINITY) continue;
      const double x = lp[i] + class_ll[class_of[i]];
      z = LogSumExpOf(z, x);
      for (int k = 0; k < D; ++k) {
        double& m = lm[static_cast<std::size_t>(k) * K + space.digit(i, k)];
        m = LogSumExpOf(m, x);
      }
    }
    for (double m : lm) out.push_back(std::exp(m - z));
  }
  return out;
}
}  // namespace

namespace {

using TauNodes = std::vector<std::pair<long, double>>;  // (class, ln tau)

// The stages of ComputeLikelihoodTable (its comment in posterior.h says what they compute).
class TauQuadrature {
 public:
  TauQuadrature(const RobotModel& model, const RewardSpace& space,
                const std::vector<Demonstration>& demos, const PosteriorOptions& options,
                const std::vector<std::vector<double>>& log_priors,
                const std::vector<const UnseenSum*>& unseen, LikelihoodTable* table)
      : model_(model),
        space_(space),
        demos_(demos),
        options_(options),
        ro_(options.rationality),
        log_priors_(log_priors),
        unseen_(unseen),
        t_(*table),
        paper_(options.likelihood == LikelihoodKind::kPaper),
        fixed_(paper_ || ro_.fixed()) {
    t_.tau_min = paper_ ? 1.0 : ro_.tau_min;
    t_.tau_max = paper_ ? 1.0 : ro_.tau_max;
    a_ = std::log(t_.tau_min);
    c_ = std::log(t_.tau_max);
    MakeClasses();
    h0_ = fixed_ ? 0.0 : (c_ - a_) / (ro_.initial_nodes - 1);
  }
  bool fixed() const { return fixed_; }
  // Whether classes can be bounded before any solve (BoundClasses): the maxent likelihood only
  // (the paper's Eq. 10 is not bounded by V).
  bool boundable() const { return !paper_; }

  // An upper bound of every class's ell over the whole range [tau_min, tau_max], from one
  // monotone pass per (class, goal) at tau_max and no sweep. Per demonstration j,
  //   ell_j(tau) = V_tau(s_j) - tau C(xi_j) <= (tau / tau_max) (V0_tau_max(s_j) - tau_max C(xi_j)),
  // since V_tau / tau is non-decreasing in tau (Z(tau)^(1/tau) is a p-norm of exp(-C(xi))) and
  // V <= V0 (the soft value over fewer paths); and ell_j <= 0. The sum over j of
  // min(0, .) times beta, largest at tau_min.
  void BoundClasses() {
    const std::size_t C = rep_.size();
    const double b = model_.options().base_cost, tau = t_.tau_max;
    std::vector<std::vector<double>> ws(C);
    std::vector<double> bases(C, tau * b);
    for (std::size_t k = 0; k < C; ++k) {
      ws[k] = space_.vector(rep_[k]);
      if (tau != 1.0)
        for (double& x : ws[k]) x *= tau;
    }
    const BatchEvaluation batch =
        EvaluateBatch(model_, ws, demos_, BatchQuantity::kLogLikelihoodBound, options_.threads, {},
                      bases, options_.shards);
    for (std::size_t k = 0; k < C; ++k) {
      double sum = 0.0;
      for (double ell : batch.log_likelihood[k]) sum += std::min(0.0, ell);
      bound_[k] = options_.beta * sum * t_.tau_min / tau;
    }
  }

  // The classes that may carry the posterior by their bounds: within prune_margin of the best
  // bound (with its log prior) under some prior. Solved first, they give the lower bound of the
  // total that bounds the others away.
  std::vector<char> Leaders() const {
    std::vector<char> lead(rep_.size(), 0);
    for (std::size_t p = 0; p < log_priors_.size(); ++p) {
      double best = -INFINITY;
      for (std::size_t k = 0; k < rep_.size(); ++k) best = std::max(best, lpc_[p][k] + bound_[k]);
      for (std::size_t k = 0; k < rep_.size(); ++k)
        if (lpc_[p][k] + bound_[k] >= best - ro_.prune_margin) lead[k] = 1;
    }
    return lead;
  }

  // The other classes that are not negligible: those whose bound with its log prior is
  // prune_margin below the solved classes' lower bound of the total under every prior are
  // bounded away, never solved (their share is below e^-30).
  std::vector<char> NotBoundedAway(const std::vector<char>& solved) {
    const std::vector<double> z_low = TotalLowerBounds();  // the unsolved add nothing to it
    std::vector<char> rest(rep_.size(), 0);
    for (std::size_t k = 0; k < rep_.size(); ++k) {
      if (solved[k]) continue;
      if (NegligibleUnderEveryPrior(k, bound_[k], z_low)) {
        pruned_[k] = true;
        ++t_.never_solved;
      } else {
        rest[k] = 1;
      }
    }
    return rest;
  }

  // Level 0: the classes `which` (all when empty) at `initial_nodes` values of ln tau, both ends
  // included (one node, the fixed tau, when tau is fixed).
  // Without the lower end tau_min at first (the dearest solves there, ~45 sweeps against ~31,
  // and rarely where the mass is); LowerEndNodes adds it where it can matter.
  TauNodes InitialNodes(const std::vector<char>& which = {}) const {
    const int K0 = fixed_ ? 1 : ro_.initial_nodes;
    TauNodes nodes;
    for (std::size_t k = 0; k < rep_.size(); ++k) {
      if (!which.empty() && !which[k]) continue;
      for (int j = fixed_ ? 0 : 1; j < K0; ++j)
        nodes.emplace_back(static_cast<long>(k), j == K0 - 1 ? c_ : a_ + j * h0_);
    }
    return nodes;
  }

  // The lower end for the classes that need it. Without a node at tau_min a class's ell is
  // still bounded on [tau_min, tau_0] (LeftPieceBound). A class whose bound over the whole range,
  // with its log prior, is prune_margin below the total's lower bound under every prior (the
  // total over the nodes' range only: a lower bound) gets no node there and is refined no
  // further: its share is below e^-30. The others get LeftNode's node: the left piece is
  // bisected toward tau_min rather than solved at tau_min at once, because the solves there are
  // the dearest (35 sweeps at 2048^2 against 17 at the midpoint) and the left piece rarely holds
  // the mass; RefinementNodes goes on while the piece could matter.
  TauNodes LowerEndNodes() {
    if (fixed_) return {};
    const std::size_t C = rep_.size();
    std::vector<double> ub(C);
    for (std::size_t k = 0; k < C; ++k) {
      const auto& u = t_.curves[k].u();
      const auto& l = t_.curves[k].ell();
      if (u.empty()) continue;  // bounded away (NotBoundedAway)
      // [tau_1, tau_max]: on each piece between nodes the Hoelder bound from its right node,
      // largest at the piece's left end.
      double right = -INFINITY;
      for (std::size_t q = 0; q + 1 < u.size(); ++q)
        right = std::max(right, l[q + 1] * std::exp(u[q]) / std::exp(u[q + 1]));
      ub[k] = std::min({0.0, std::max(LeftPieceBound(t_.curves[k]), right), bound_[k]});
    }
    const std::vector<double> z_low = TotalLowerBounds();
    TauNodes nodes;
    for (std::size_t k = 0; k < C; ++k) {
      if (t_.curves[k].u().empty()) continue;
      if (NegligibleUnderEveryPrior(k, ub[k], z_low)) {
        pruned_[k] = settled_[k] = true;
      } else {
        nodes.emplace_back(static_cast<long>(k), LeftNode(t_.curves[k]));
      }
    }
    return nodes;
  }

  // An upper bound of ell on the left piece [tau_min, tau_0] of a curve whose first node tau_0
  // is above tau_min: Hoelder's ell(tau') <= (tau' / tau_0) ell(tau_0) for tau' <= tau_0 (for
  // tau' <= tau, V(tau') <= (tau' / tau) V(tau): Z(tau)^(1/tau) is a p-norm of exp(-C(xi)),
  // non-increasing in p), and concavity's chord of the two lowest nodes extended to the left.
  // Both are lines in tau' through ell_0 at tau_0, so their minimum is one line on the piece and
  // its largest value is at an end: ell_0, or the smaller of the two at tau_min.
  double LeftPieceBound(const TauCurve& curve) const {
    const auto& u = curve.u();
    const auto& l = curve.ell();
    const double t0 = std::exp(a_), t1 = std::exp(u[0]);
    double at_min = l[0] * t0 / t1;
    if (u.size() >= 2) {
      const double t2 = std::exp(u[1]);
      at_min = std::min(at_min, l[0] + (l[1] - l[0]) / (t2 - t1) * (t0 - t1));
    }
    return std::min(0.0, std::max(l[0], at_min));
  }
  // The next node of a left piece that could matter: its midpoint in ln tau while the piece is
  // wider than a quarter of level 0's spacing, then tau_min itself (at most two bisections
  // before the dearest solve, where the mass does sit near tau_min).
  double LeftNode(const TauCurve& curve) const {
    const double u0 = curve.u().front();
    return u0 - a_ > 0.25 * h0_ * 1.001 ? 0.5 * (a_ + u0) : a_;
  }
  // Per prior, the log of an upper bound of the posterior mass the left piece of class k could
  // hold (-inf with its node at tau_min): the averaged likelihood leaves that piece out.
  double LeftPieceMass(std::size_t k, std::size_t p) const {
    const TauCurve& curve = t_.curves[k];
    if (curve.u().empty() || HasLowerEnd(curve)) return -INFINITY;
    return lpc_[p][k] + std::min(LeftPieceBound(curve), bound_[k]) +
           std::log((curve.u().front() - a_) / (c_ - a_));
  }
  // The largest share of the total that a left piece left out could hold, over the classes
  // still refined and the priors: the marginals' error from leaving those pieces out is at most
  // this.
  double LeftPiecesShare() const {
    const std::vector<double> z_low = TotalLowerBounds();
    double share = 0.0;
    for (std::size_t k = 0; k < rep_.size(); ++k) {
      if (pruned_[k]) continue;
      for (std::size_t p = 0; p < log_priors_.size(); ++p)
        share = std::max(share, std::exp(LeftPieceMass(k, p) - z_low[p]));
    }
    return share;
  }

  // One EvaluateBatch for the nodes: weights tau w with base tau b.
  void Evaluate(const TauNodes& nodes,
                const std::function<void(std::size_t, std::size_t)>& progress) {
    const double b = model_.options().base_cost;
    std::vector<std::vector<double>> ws;
    std::vector<double> bases;
    for (const auto& [k, u] : nodes) {
      const double tau = std::exp(u);
      std::vector<double> w = space_.vector(rep_[k]);
      if (!fixed_ || tau != 1.0)
        for (double& x : w) x *= tau;
      ws.push_back(std::move(w));
      bases.push_back(tau * b);
    }
    const BatchEvaluation batch = EvaluateBatch(
        model_, ws, demos_, paper_ ? BatchQuantity::kExpectedCounts : BatchQuantity::kLogLikelihood,
        options_.threads, progress, bases, options_.shards);
    t_.solves += batch.solves;
    t_.sweeps += batch.sweeps;
    t_.corridor_solves += batch.corridor_solves;
    t_.map_sweeps += batch.swept_cells / model_.graph().num_nodes();
    t_.evaluations += static_cast<long>(nodes.size());
    for (std::size_t q = 0; q < nodes.size(); ++q) {
      double sum = 0.0;
      for (std::size_t j = 0; j < demos_.size(); ++j) {
        if (paper_) {
          const auto& mu = batch.expected_features[q][j];
          for (int k = 0; k < space_.dimension(); ++k) sum += ws[q][k] * mu[k];
        } else {
          sum += batch.log_likelihood[q][j];
        }
      }
      t_.curves[nodes[q].first].Add(nodes[q].second, options_.beta * sum);
    }
  }

  // Every marginal of every prior and tau's ln median per prior, from a set of curves; the
  // classes' tau-averaged log likelihoods into *ll.
  std::vector<double> Summary(const std::vector<TauCurve>& curves, std::vector<double>* ll) const {
    for (std::size_t k = 0; k < curves.size(); ++k) (*ll)[k] = ClassAverage(curves[k]);
    std::vector<double> marg = AllMarginals(space_, log_priors_, t_.class_of, *ll);
    // The summed-out features' marginals under each prior too (their placeholders above are
    // constant): they move with the seen block's posterior where the prior couples them.
    if (!unseen_.empty()) {
      std::vector<double> vector_ll(space_.size(), NAN);
      for (long i = 0; i < space_.size(); ++i)
        if (t_.class_of[i] >= 0) vector_ll[i] = (*ll)[t_.class_of[i]];
      for (const UnseenSum* u : unseen_)
        for (const auto& m : u->Marginals(vector_ll)) marg.insert(marg.end(), m.begin(), m.end());
    }
    if (!fixed_)
      for (std::size_t p = 0; p < log_priors_.size(); ++p) {
        const auto lw = RelevantClassWeights(lpc_[p], *ll);
        marg.push_back(std::log(MakeTauPosterior(curves, lw, t_.tau_min, t_.tau_max).median));
      }
    return marg;
  }

  // The change of the last halving: the summary with every node against the one without the
  // last round's nodes at odd positions of their piece's split (twice the spacing there).
  // Marginals absolutely, tau's median relatively (its entries are ln median).
  double LastHalvingChange(const std::vector<double>& summary) const {
    std::vector<TauCurve> coarse(rep_.size());
    for (std::size_t k = 0; k < rep_.size(); ++k)
      for (std::size_t j = 0; j < t_.curves[k].u().size(); ++j)
        if (!std::binary_search(last_odd_[k].begin(), last_odd_[k].end(), t_.curves[k].u()[j]))
          coarse[k].Add(t_.curves[k].u()[j], t_.curves[k].ell()[j]);
    std::vector<double> coarse_ll(rep_.size());
    const std::vector<double> before = Summary(coarse, &coarse_ll);
    double change = 0.0;
    for (std::size_t q = 0; q < summary.size(); ++q)
      change = std::max(change, std::abs(summary[q] - before[q]));
    return change;
  }

  // Concavity's pruning: a class whose upper bound (plus its log prior) is prune_margin below a
  // lower bound of the total under every prior is refined no further.
  void Prune() {
    z_low_ = TotalLowerBounds();
    for (std::size_t p = 0; p < log_priors_.size(); ++p) {
      for (std::size_t k = 0; k < rep_.size(); ++k) {
        const TauCurve& curve = t_.curves[k];
        if (curve.u().empty()) continue;  // bounded away before any solve
        if (settled_[k]) continue;        // bounded negligible by LowerEndNodes: refined no further
        double ub = curve.UpperBound();
        if (!HasLowerEnd(curve)) ub = std::max(ub, LeftPieceBound(curve));
        const bool negligible = lpc_[p][k] + std::min(ub, bound_[k]) < z_low_[p] - ro_.prune_margin;
        pruned_[k] = (p == 0 || pruned_[k]) && negligible;
      }
    }
  }

  // The next round's nodes: the pieces that carry, or by concavity's bound could carry, more
  // than 1e-6 of the posterior under some prior (a piece below that moves no marginal by more
  // than 1e-6, however wrong its interpolant), split in 8 the first time where they hold 1e-3 of
  // it (level 0's three nodes say little more than where the mass is, and every round is a
  // round of solves), otherwise in 2.
  TauNodes RefinementNodes(int level, const std::vector<double>& class_ll) {
    const double relevant = std::log(1e-6);
    const double h_min = h0_ / std::ldexp(1.0, ro_.max_levels) * 0.999;
    TauNodes nodes;
    std::vector<std::vector<double>> odd(rep_.size());
    for (std::size_t k = 0; k < rep_.size(); ++k) {
      if (pruned_[k]) continue;
      const auto& u = t_.curves[k].u();
      const auto share = t_.curves[k].IntervalShares();
      // The interpolant of a few nodes can miss a peak between them; the bound cannot.
      const auto ub = t_.curves[k].IntervalUpperBounds();
      for (std::size_t j = 0; j < share.size(); ++j) {
        bool refine = false, heavy = false;
        for (std::size_t p = 0; p < log_priors_.size(); ++p) {
          const double has = lpc_[p][k] + class_ll[k] + std::log(share[j]);
          const double could = lpc_[p][k] + ub[j] + std::log((u[j + 1] - u[j]) / (c_ - a_));
          refine = refine || std::max(has, could) > z_low_[p] + relevant;
          heavy = heavy || has > z_low_[p] + std::log(1e-3);
        }
        if (!refine || u[j + 1] - u[j] <= h_min) continue;
        // Split in 8 only the first time and where the interpolant already puts 1e-3 of the
        // posterior; elsewhere halving tightens the bounds for less (a class that only might
        // matter is often pruned after one halving).
        const int parts = level == 0 && heavy ? 8 : 2;
        for (int q = 1; q < parts; ++q) {
          nodes.emplace_back(static_cast<long>(k), u[j] + (u[j + 1] - u[j]) * q / parts);
          if (q % 2) odd[k].push_back(nodes.back().second);
        }
      }
      // The left piece of a class without its lower end, bisected while it could matter (and
      // left out of the last halving's coarse summary, so that the change counts its mass).
      bool left_open = false;
      for (std::size_t p = 0; p < log_priors_.size(); ++p)
        left_open = left_open || LeftPieceMass(k, p) > z_low_[p] + relevant;
      if (left_open) {
        nodes.emplace_back(static_cast<long>(k), LeftNode(t_.curves[k]));
        odd[k].push_back(nodes.back().second);
      }
    }
    for (auto& o : odd) std::sort(o.begin(), o.end());
    last_odd_ = std::move(odd);
    return nodes;
  }

  // The tau-averaged likelihood over the prior's whole range: a class without its lower end
  // (LowerEndNodes) counts its nodes' range only, a lower estimate that leaves out a share below
  // e^-30 (a class bounded negligible) or below the reported change (LeftPiecesShare).
  double ClassAverage(const TauCurve& curve) const {
    if (curve.u().empty()) return -INFINITY;  // bounded away: no mass
    const double v = curve.LogAverage();
    return HasLowerEnd(curve) ? v : v + std::log((c_ - curve.u().front()) / (c_ - a_));
  }
  // A lower bound of the same (the chords; over the nodes' range only where that is partial).
  double PartialLowerBound(std::size_t k) const {
    const TauCurve& curve = t_.curves[k];
    if (curve.u().empty()) return -INFINITY;
    const double v = curve.LogAverageLowerBound();
    return HasLowerEnd(curve) ? v : v + std::log((c_ - curve.u().front()) / (c_ - a_));
  }
  // Per prior, a lower bound of the log total: the classes' lower bounds with their log priors
  // (a class without nodes adds nothing).
  std::vector<double> TotalLowerBounds() const {
    std::vector<double> z_low(log_priors_.size(), -INFINITY);
    for (std::size_t p = 0; p < log_priors_.size(); ++p)
      for (std::size_t k = 0; k < rep_.size(); ++k)
        z_low[p] = LogSumExpOf(z_low[p], lpc_[p][k] + PartialLowerBound(k));
    return z_low;
  }
  // Whether class k with an upper bound ub of its ell is prune_margin below z_low under every
  // prior: its share is below e^-30.
  bool NegligibleUnderEveryPrior(std::size_t k, double ub, const std::vector<double>& z_low) const {
    for (std::size_t p = 0; p < log_priors_.size(); ++p)
      if (!(lpc_[p][k] + ub < z_low[p] - ro_.prune_margin)) return false;
    return true;
  }
  // Whether a class has its node at tau_min (LowerEndNodes gives none to those it bounds away).
  bool HasLowerEnd(const TauCurve& curve) const {
    return !curve.u().empty() && curve.u().front() <= a_;
  }

  void Finish(const std::vector<double>& class_ll) {
    t_.pruned = static_cast<long>(std::count(pruned_.begin(), pruned_.end(), true));
    t_.log_likelihood.assign(space_.size(), NAN);
    for (long i = 0; i < space_.size(); ++i)
      if (t_.class_of[i] >= 0) t_.log_likelihood[i] = class_ll[t_.class_of[i]];
  }
  std::size_t classes() const { return rep_.size(); }

 private:
  // Likelihood classes: vectors of equal training cost field (the maxent likelihood is a
  // function of it); the log prior mass of each under each prior. The paper's Eq. 10 is not a
  // function of the cost field (w . mu changes under a shift): one class per vector there;
  // EvaluateBatch still solves each cost field once.
  void MakeClasses() {
    const long n = space_.size();
    t_.class_of.assign(n, -1);
    std::map<std::vector<double>, long> class_of_key;
    for (long i = 0; i < n; ++i) {
      bool admitted = false;
      for (const auto& lp : log_priors_) admitted |= lp[i] != -INFINITY;
      if (!admitted) continue;
      if (paper_) {
        t_.class_of[i] = static_cast<long>(rep_.size());
        rep_.push_back(i);
        continue;
      }
      double kappa;
      auto key = model_.solver().RowCosts(space_.vector(i), &kappa);
      const auto [it, inserted] =
          class_of_key.emplace(std::move(key), static_cast<long>(rep_.size()));
      if (inserted) rep_.push_back(i);
      t_.class_of[i] = it->second;
    }
    if (rep_.empty()) throw Error("posterior: every reward vector has prior probability zero");
    const std::size_t C = rep_.size();
    t_.curves.assign(C, TauCurve{});
    pruned_.assign(C, false);
    settled_.assign(C, false);
    bound_.assign(C, 0.0);
    last_odd_.assign(C, {});
    lpc_.assign(log_priors_.size(), std::vector<double>(C, -INFINITY));
    for (std::size_t p = 0; p < log_priors_.size(); ++p)
      for (long i = 0; i < n; ++i)
        if (t_.class_of[i] >= 0)
          lpc_[p][t_.class_of[i]] = LogSumExpOf(lpc_[p][t_.class_of[i]], log_priors_[p][i]);
  }

  const RobotModel& model_;
  const RewardSpace& space_;
  const std::vector<Demonstration>& demos_;
  const PosteriorOptions& options_;
  const RationalityOptions& ro_;
  const std::vector<std::vector<double>>& log_priors_;
  const std::vector<const UnseenSum*>& unseen_;
  LikelihoodTable& t_;
  const bool paper_, fixed_;
  double a_ = 0, c_ = 0, h0_ = 0;         // ln tau_min, ln tau_max, level 0's spacing
  std::vector<long> rep_;                 // a vector of each class
  std::vector<std::vector<double>> lpc_;  // log prior mass, per prior and class
  std::vector<bool> pruned_;
  std::vector<bool> settled_;  // pruned by LowerEndNodes for good
  std::vector<double> bound_;  // per class: an upper bound of ell over the range (BoundClasses)
  std::vector<double> z_low_;  // per prior: a lower bound of the log total
  std::vector<std::vector<double>> last_odd_;  // per class, sorted
};

}  // namespace

LikelihoodTable ComputeLikelihoodTable(
    const RobotModel& model, const RewardSpace& space, const std::vector<Demonstration>& demos,
    const PosteriorOptions& options, const std::vector<std::vector<double>>& log_priors,
    const std::function<void(std::size_t, std::size_t)>& progress,
    const std::vector<const UnseenSum*>& unseen) {
  std::string err;
  if (!options.Validate(&err)) throw Error("posterior options: " + err);
  if (demos.empty()) throw Error("posterior: no demonstrations");
  for (const auto& lp : log_priors)
    if (static_cast<long>(lp.size()) != space.size()) throw Error("posterior: prior size mismatch");
  if (options.likelihood != LikelihoodKind::kPaper &&
      !options.rationality.Validate(model.options().base_cost, &err))
    throw Error("rationality: " + err);
  LikelihoodTable t;
  if (space.sums_unseen() && unseen.size() != log_priors.size())
    throw Error("posterior: a space that sums unseen features out needs each prior's sums");
  TauQuadrature q(model, space, demos, options, log_priors, unseen, &t);
  if (q.boundable()) {
    // Bounds first (a monotone pass per class and goal), the leading classes solved, then the
    // rest that their lower bound does not prove negligible. Progress over both batches: the
    // first one's total counts every class, the second's what is left.
    q.BoundClasses();
    const std::vector<char> lead = q.Leaders();
    const auto leaders = static_cast<double>(std::count(lead.begin(), lead.end(), 1));
    const double share = leaders / static_cast<double>(q.classes());
    std::size_t first_done = 0;
    std::function<void(std::size_t, std::size_t)> first, second;
    if (progress) {
      first = [&](std::size_t d, std::size_t w) {
        first_done = d;
        progress(d, static_cast<std::size_t>(static_cast<double>(w) / share));
      };
      second = [&](std::size_t d, std::size_t w) { progress(first_done + d, first_done + w); };
    }
    q.Evaluate(q.InitialNodes(lead), first);
    const std::vector<char> rest = q.NotBoundedAway(lead);
    if (std::count(rest.begin(), rest.end(), 1) > 0)
      q.Evaluate(q.InitialNodes(rest), second);
    else if (progress)
      progress(first_done, first_done);  // every class bounded away: done
  } else {
    q.Evaluate(q.InitialNodes(), progress);
  }
  const TauNodes lower = q.LowerEndNodes();
  if (!lower.empty()) q.Evaluate(lower, {});
  std::vector<double> class_ll(q.classes());
  for (int level = 0;; ++level) {
    const std::vector<double> summary = q.Summary(t.curves, &class_ll);
    if (level > 0) {
      // The left pieces still left out bound the marginals' error too.
      t.change = std::max(q.LastHalvingChange(summary), q.LeftPiecesShare());
      if (t.change <= options.rationality.marginal_tolerance) break;
    }
    if (q.fixed() || level >= options.rationality.max_levels) break;
    q.Prune();
    const TauNodes nodes = q.RefinementNodes(level, class_ll);
    if (nodes.empty()) break;
    q.Evaluate(nodes, {});
    t.levels = level + 1;
  }
  q.Finish(class_ll);
  return t;
}

Posterior PosteriorFromTable(const RewardSpace& space, const std::vector<double>& log_prior,
                             const LikelihoodTable& table, double epsilon,
                             const UnseenSum* unseen) {
  Posterior post = PosteriorFromLogTerms(space, log_prior, table.log_likelihood, epsilon, unseen);
  std::vector<double> lw(table.curves.size(), -INFINITY);
  for (long i = 0; i < space.size(); ++i)
    if (table.class_of[i] >= 0 && log_prior[i] != -INFINITY)
      lw[table.class_of[i]] = LogSumExpOf(lw[table.class_of[i]], log_prior[i]);
  std::vector<double> ll(lw.size());
  for (std::size_t k = 0; k < lw.size(); ++k) ll[k] = table.curves[k].LogAverage();
  post.tau =
      MakeTauPosterior(table.curves, RelevantClassWeights(lw, ll), table.tau_min, table.tau_max);
  post.distinct_vectors = static_cast<long>(table.curves.size());
  post.solves = table.solves;
  post.sweeps = table.sweeps;
  post.corridor_solves = table.corridor_solves;
  post.map_sweeps = table.map_sweeps;
  post.tau_evaluations = table.evaluations;
  post.pruned_classes = table.pruned;
  post.never_solved_classes = table.never_solved;
  post.quadrature_levels = table.levels;
  post.quadrature_change = table.change;
  return post;
}

Posterior ComputePosterior(const RobotModel& model, const std::vector<Demonstration>& demos,
                           const PosteriorOptions& options,
                           const std::function<void(std::size_t, std::size_t)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string err;
  if (!options.Validate(&err)) throw Error("posterior options: " + err);
  if (demos.empty()) throw Error("posterior: no demonstrations");
  const RewardSpace space = MakeRewardSpace(model.map(), options);
  std::optional<UnseenSum> unseen;
  if (space.sums_unseen()) unseen.emplace(space, options.prior, options.alpha);
  const std::vector<double> log_prior =
      unseen ? unseen->LogBlockPrior() : LogPrior(space, options.prior, options.alpha);
  const LikelihoodTable table = ComputeLikelihoodTable(
      model, space, demos, options, {log_prior}, progress,
      unseen ? std::vector<const UnseenSum*>{&*unseen} : std::vector<const UnseenSum*>{});
  const auto t1 = std::chrono::steady_clock::now();
  Posterior post =
      PosteriorFromTable(space, log_prior, table, options.epsilon, unseen ? &*unseen : nullptr);
  post.seconds_likelihood = std::chrono::duration<double>(t1 - t0).count();
  post.seconds_total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return post;
}

std::string Posterior::BriefReport() const {
  std::ostringstream o;
  o << "RABRL: " << vectors.size() << " vectors (gauge " << GaugeToString(gauge) << "), selected "
    << FormatWeights(features, selected) << " in " << seconds_total << " s";
  return o.str();
}

std::string Posterior::FullReport() const {
  std::ostringstream o;
  o << BriefReport() << "\n";
  o << "  weights (mean, selected, W) in costmap units per cell length; entropy: the marginal's "
       "Shannon entropy over log |W|, 0..1\n";
  char buf[256];
  std::snprintf(buf, sizeof buf, "  %-12s %-5s %-10s %-10s %-10s %-7s %s\n", "feature", "seen",
                "entropy", "mean", "selected", "rule", "marginal over W");
  o << buf;
  for (const auto& u : uncertainty) {
    std::string m;
    for (double p : u.marginal) {
      char b[32];
      std::snprintf(b, sizeof b, "%s%.4f", m.empty() ? "" : " ", p);
      m += b;
    }
    const std::size_t k = &u - uncertainty.data();
    std::snprintf(buf, sizeof buf, "  %-12s %-5s %-10.4g %-10.4f %-10.4f %-7s %s\n", u.name.c_str(),
                  k < seen.size() && seen[k] ? "yes" : "no", u.entropy, u.mean, u.selected,
                  u.rule.c_str(), m.c_str());
    o << buf;
  }
  o << "  MAP vector  " << FormatWeights(features, map_vector) << "\n";
  o << "  mean vector " << FormatWeights(features, mean_vector) << "\n";
  o << "  " << tau.BriefReport() << "\n";
  o << "  " << distinct_vectors << " likelihood classes (vectors that share a likelihood), "
    << tau_evaluations << " (class, tau) evaluations";
  if (tau.marginalised)
    o << " over " << quadrature_levels << " refinements (last changed a marginal by "
      << quadrature_change << "), " << pruned_classes << " classes bounded negligible ("
      << never_solved_classes << " before any solve)";
  o << "; " << solves << " solves (" << corridor_solves << " in their corridor), " << sweeps
    << " sweeps (" << std::lround(map_sweeps) << " of the whole map's worth), likelihood "
    << seconds_likelihood << " s\n";
  return o.str();
}

}  // namespace rabrl
