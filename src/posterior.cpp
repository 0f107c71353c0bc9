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

Posterior PosteriorFromLogTerms(const RewardSpace& space, std::vector<double> log_prior,
                                std::vector<double> log_likelihood, double epsilon) {
  const long n = space.size();
  if (static_cast<long>(log_prior.size()) != n || static_cast<long>(log_likelihood.size()) != n)
    throw Error("posterior: term count does not match the reward space");
  Posterior post;
  post.features = space.features();
  post.seen = space.seen();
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
  long best = 0;
  for (long i = 1; i < n; ++i)
    if (post.log_posterior[i] > post.log_posterior[best]) best = i;
  post.map_vector = post.vectors[best];
  for (int k = 0; k < D; ++k) {
    FeatureUncertainty u;
    u.name = space.features()[k];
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
    u.entropy = NormalizedEntropy(u.marginal);
    for (int j = 0; j < K; ++j) u.mean += u.marginal[j] * space.values()[j];
    if (u.entropy >= 1.0 - epsilon) {
      u.selected = space.values().front();
      u.rule = "lowest";
    } else {
      u.selected = u.mean;
      u.rule = "mean";
    }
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
  return RewardSpace(map.feature_names(), options.values, FeaturesWithCells(map), gauge,
                     options.max_vectors);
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

LikelihoodTable ComputeLikelihoodTable(
    const RobotModel& model, const RewardSpace& space, const std::vector<Demonstration>& demos,
    const PosteriorOptions& options, const std::vector<std::vector<double>>& log_priors,
    const std::function<void(std::size_t, std::size_t)>& progress) {
  std::string err;
  if (!options.Validate(&err)) throw Error("posterior options: " + err);
  if (demos.empty()) throw Error("posterior: no demonstrations");
  const long n = space.size();
  for (const auto& lp : log_priors)
    if (static_cast<long>(lp.size()) != n) throw Error("posterior: prior size mismatch");
  const bool paper = options.likelihood == LikelihoodKind::kPaper;
  const RationalityOptions& ro = options.rationality;
  const double b = model.options().base_cost;
  if (!paper && !ro.Validate(b, &err)) throw Error("rationality: " + err);
  const bool fixed = paper || ro.fixed();
  LikelihoodTable t;
  t.tau_min = paper ? 1.0 : ro.tau_min;
  t.tau_max = paper ? 1.0 : ro.tau_max;

  // Likelihood classes: vectors of equal training cost field (the maxent likelihood is a
  // function of it). The paper's Eq. 10 is not (w . mu changes under a shift): one class per
  // vector there; EvaluateBatch still solves each cost field once.
  t.class_of.assign(n, -1);
  std::vector<long> rep;
  std::map<std::vector<double>, long> class_of_key;
  for (long i = 0; i < n; ++i) {
    bool admitted = false;
    for (const auto& lp : log_priors) admitted |= lp[i] != -INFINITY;
    if (!admitted) continue;
    if (paper) {
      t.class_of[i] = static_cast<long>(rep.size());
      rep.push_back(i);
      continue;
    }
    double kappa;
    auto key = model.solver().RowCosts(space.vector(i), &kappa);
    const auto [it, inserted] = class_of_key.emplace(std::move(key), static_cast<long>(rep.size()));
    if (inserted) rep.push_back(i);
    t.class_of[i] = it->second;
  }
  if (rep.empty()) throw Error("posterior: every reward vector has prior probability zero");
  const std::size_t C = rep.size();
  t.curves.assign(C, TauCurve{});
  // log prior mass of each class under each prior
  std::vector<std::vector<double>> lpc(log_priors.size(), std::vector<double>(C, -INFINITY));
  for (std::size_t p = 0; p < log_priors.size(); ++p)
    for (long i = 0; i < n; ++i)
      if (t.class_of[i] >= 0)
        lpc[p][t.class_of[i]] = LogSumExpOf(lpc[p][t.class_of[i]], log_priors[p][i]);

  // One EvaluateBatch for a list of (class, u) pairs: weights tau w, base tau b.
  auto evaluate = [&](const std::vector<std::pair<long, double>>& pairs, bool with_progress) {
    std::vector<std::vector<double>> ws;
    std::vector<double> bases;
    for (const auto& [c, u] : pairs) {
      const double tau = std::exp(u);
      std::vector<double> w = space.vector(rep[c]);
      if (!fixed || tau != 1.0)
        for (double& x : w) x *= tau;
      ws.push_back(std::move(w));
      bases.push_back(tau * b);
    }
    const BatchEvaluation batch = EvaluateBatch(
        model, ws, demos, paper, options.threads,
        with_progress ? progress : std::function<void(std::size_t, std::size_t)>{}, bases);
    t.solves += batch.solves;
    t.sweeps += batch.sweeps;
    t.evaluations += static_cast<long>(pairs.size());
    for (std::size_t q = 0; q < pairs.size(); ++q) {
      double sum = 0.0;
      for (std::size_t j = 0; j < demos.size(); ++j) {
        if (paper) {
          const auto& mu = batch.expected_features[q][j];
          for (int k = 0; k < space.dimension(); ++k) sum += ws[q][k] * mu[k];
        } else {
          sum += batch.log_likelihood[q][j];
        }
      }
      t.curves[pairs[q].first].Add(pairs[q].second, options.beta * sum);
    }
  };

  const double a = std::log(t.tau_min), c = std::log(t.tau_max);
  const int K0 = fixed ? 1 : ro.initial_nodes;
  const double h0 = fixed ? 0.0 : (c - a) / (K0 - 1);
  {
    std::vector<std::pair<long, double>> pairs;
    for (std::size_t k = 0; k < C; ++k)
      for (int j = 0; j < K0; ++j)
        pairs.emplace_back(static_cast<long>(k), j == K0 - 1 ? c : a + j * h0);
    evaluate(pairs, true);
  }
  std::vector<double> class_ll(C);
  std::vector<bool> pruned(C, false);
  // Every marginal of every prior and tau's ln median per prior, from a set of curves.
  auto summary = [&](const std::vector<TauCurve>& curves, std::vector<double>* ll) {
    for (std::size_t k = 0; k < C; ++k) (*ll)[k] = curves[k].LogAverage();
    std::vector<double> marg = AllMarginals(space, log_priors, t.class_of, *ll);
    if (!fixed)
      for (std::size_t p = 0; p < log_priors.size(); ++p) {
        const auto lw = RelevantClassWeights(lpc[p], *ll);
        marg.push_back(std::log(MakeTauPosterior(curves, lw, t.tau_min, t.tau_max).median));
      }
    return marg;
  };
  // The nodes of the last round at odd positions of their piece's split: without them the
  // refined pieces have twice the spacing, so the change they make is the last halving's.
  std::vector<std::vector<double>> last_odd(C);
  for (int level = 0;; ++level) {
    const std::vector<double> marg = summary(t.curves, &class_ll);
    if (level > 0) {
      std::vector<TauCurve> coarse(C);
      for (std::size_t k = 0; k < C; ++k)
        for (std::size_t j = 0; j < t.curves[k].u().size(); ++j)
          if (!std::binary_search(last_odd[k].begin(), last_odd[k].end(), t.curves[k].u()[j]))
            coarse[k].Add(t.curves[k].u()[j], t.curves[k].ell()[j]);
      std::vector<double> coarse_ll(C);
      const std::vector<double> before = summary(coarse, &coarse_ll);
      double change = 0.0;
      // Marginals absolutely, tau's median relatively (its entries are ln median).
      for (std::size_t q = 0; q < marg.size(); ++q)
        change = std::max(change, std::abs(marg[q] - before[q]));
      t.change = change;
      if (change <= ro.marginal_tolerance) break;
    }
    if (fixed || level >= ro.max_levels) break;
    // Prune by concavity: a class whose upper bound cannot reach e^-margin of the total.
    std::vector<double> z_low(log_priors.size(), -INFINITY);
    for (std::size_t p = 0; p < log_priors.size(); ++p) {
      for (std::size_t k = 0; k < C; ++k)
        z_low[p] = LogSumExpOf(z_low[p], lpc[p][k] + t.curves[k].LogAverageLowerBound());
      for (std::size_t k = 0; k < C; ++k) {
        const bool negligible = lpc[p][k] + t.curves[k].UpperBound() < z_low[p] - ro.prune_margin;
        // pruned only if negligible under every prior: start true at p = 0
        if (p == 0)
          pruned[k] = negligible;
        else
          pruned[k] = pruned[k] && negligible;
      }
    }
    // Refine the pieces that carry, or by concavity's bound could carry, more than 1e-6 of the
    // posterior under some prior (a piece below that moves no marginal by more than 1e-6,
    // however wrong its interpolant): the first time each such piece is split in 8 (level 0's
    // three nodes say little more than where the mass is, and every level costs a round of
    // solves), then halved level by level.
    const double relevant = std::log(1e-6);
    const double h_min = h0 / std::ldexp(1.0, ro.max_levels) * 0.999;
    const int parts = level == 0 ? 8 : 2;
    std::vector<std::pair<long, double>> pairs;
    std::vector<std::vector<double>> odd(C);
    for (std::size_t k = 0; k < C; ++k) {
      if (pruned[k]) continue;
      const auto& u = t.curves[k].u();
      const auto share = t.curves[k].IntervalShares();
      // The interpolant of a few nodes can miss a peak between them; the bound cannot.
      const auto ub = t.curves[k].IntervalUpperBounds();
      for (std::size_t j = 0; j < share.size(); ++j) {
        bool refine = false;
        for (std::size_t p = 0; p < log_priors.size() && !refine; ++p) {
          const double has = lpc[p][k] + class_ll[k] + std::log(share[j]);
          const double could = lpc[p][k] + ub[j] + std::log((u[j + 1] - u[j]) / (c - a));
          refine = std::max(has, could) > z_low[p] + relevant;
        }
        if (refine && u[j + 1] - u[j] > h_min)
          for (int q = 1; q < parts; ++q) {
            pairs.emplace_back(static_cast<long>(k), u[j] + (u[j + 1] - u[j]) * q / parts);
            if (q % 2) odd[k].push_back(pairs.back().second);
          }
      }
    }
    if (pairs.empty()) break;
    evaluate(pairs, false);
    for (auto& o : odd) std::sort(o.begin(), o.end());
    last_odd = std::move(odd);
    t.levels = level + 1;
  }
  t.pruned = static_cast<long>(std::count(pruned.begin(), pruned.end(), true));
  t.log_likelihood.assign(n, NAN);
  for (long i = 0; i < n; ++i)
    if (t.class_of[i] >= 0) t.log_likelihood[i] = class_ll[t.class_of[i]];
  return t;
}

Posterior PosteriorFromTable(const RewardSpace& space, const std::vector<double>& log_prior,
                             const LikelihoodTable& table, double epsilon) {
  Posterior post = PosteriorFromLogTerms(space, log_prior, table.log_likelihood, epsilon);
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
  post.tau_evaluations = table.evaluations;
  post.pruned_classes = table.pruned;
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
  const std::vector<double> log_prior = LogPrior(space, options.prior, options.alpha);
  const LikelihoodTable table =
      ComputeLikelihoodTable(model, space, demos, options, {log_prior}, progress);
  const auto t1 = std::chrono::steady_clock::now();
  Posterior post = PosteriorFromTable(space, log_prior, table, options.epsilon);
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
  o << "  " << distinct_vectors << " likelihood classes (distinct training cost fields), "
    << tau_evaluations << " (class, tau) evaluations";
  if (tau.marginalised)
    o << " over " << quadrature_levels << " refinements (last changed a marginal by "
      << quadrature_change << "), " << pruned_classes << " classes bounded negligible";
  o << "; " << solves << " solves, " << sweeps << " sweeps, likelihood " << seconds_likelihood
    << " s\n";
  return o.str();
}

}  // namespace rabrl
