#include "rabrl/posterior.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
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
  post.values = space.values();
  post.vectors = space.all();
  post.log_prior = std::move(log_prior);
  post.log_likelihood = std::move(log_likelihood);
  std::vector<double> joint(n);
  for (long i = 0; i < n; ++i) {
    if (std::isnan(post.log_likelihood[i]) || post.log_likelihood[i] == INFINITY)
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

Posterior ComputePosterior(const RobotModel& model, const std::vector<Demonstration>& demos,
                           const PosteriorOptions& options,
                           const std::function<void(std::size_t, std::size_t)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string err;
  if (!options.Validate(&err)) throw Error("posterior options: " + err);
  if (demos.empty()) throw Error("posterior: no demonstrations");
  const RewardSpace space(model.map().feature_names(), options.values, options.max_vectors);
  std::vector<double> log_prior = LogPrior(space, options.prior, options.alpha);
  const auto ws = space.all();
  // Vectors of zero prior need no solve; they get zero posterior.
  std::vector<std::vector<double>> todo;
  std::vector<long> index;
  for (long i = 0; i < space.size(); ++i)
    if (log_prior[i] != -INFINITY) {
      todo.push_back(ws[i]);
      index.push_back(i);
    }
  const bool paper = options.likelihood == LikelihoodKind::kPaper;
  const BatchEvaluation batch = EvaluateBatch(model, todo, demos, paper, options.threads, progress);
  std::vector<double> log_lik(space.size(), 0.0);
  for (std::size_t t = 0; t < todo.size(); ++t) {
    double s = 0.0;
    for (std::size_t j = 0; j < demos.size(); ++j) {
      if (paper) {
        const auto& mu = batch.expected_features[t][j];
        for (int k = 0; k < space.dimension(); ++k) s += todo[t][k] * mu[k];
      } else {
        s += batch.log_likelihood[t][j];
      }
    }
    log_lik[index[t]] = options.beta * s;
  }
  const auto t1 = std::chrono::steady_clock::now();
  Posterior post =
      PosteriorFromLogTerms(space, std::move(log_prior), std::move(log_lik), options.epsilon);
  post.solves = batch.solves;
  post.distinct_vectors = batch.distinct_vectors;
  post.sweeps = batch.sweeps;
  post.seconds_likelihood = std::chrono::duration<double>(t1 - t0).count();
  post.seconds_total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return post;
}

std::string Posterior::BriefReport() const {
  std::ostringstream o;
  o << "RABRL: " << vectors.size() << " vectors, selected " << FormatWeights(features, selected)
    << " in " << seconds_total << " s";
  return o.str();
}

std::string Posterior::FullReport() const {
  std::ostringstream o;
  o << BriefReport() << "\n";
  char buf[256];
  std::snprintf(buf, sizeof buf, "  %-12s %-10s %-10s %-10s %-7s %s\n", "feature", "entropy",
                "mean", "selected", "rule", "marginal over W");
  o << buf;
  for (const auto& u : uncertainty) {
    std::string m;
    for (double p : u.marginal) {
      char b[32];
      std::snprintf(b, sizeof b, "%s%.4f", m.empty() ? "" : " ", p);
      m += b;
    }
    std::snprintf(buf, sizeof buf, "  %-12s %-10.4g %-10.4f %-10.4f %-7s %s\n", u.name.c_str(),
                  u.entropy, u.mean, u.selected, u.rule.c_str(), m.c_str());
    o << buf;
  }
  o << "  MAP vector  " << FormatWeights(features, map_vector) << "\n";
  o << "  mean vector " << FormatWeights(features, mean_vector) << "\n";
  o << "  " << distinct_vectors << " distinct cost fields, " << solves << " solves, " << sweeps
    << " sweeps, likelihood " << seconds_likelihood << " s\n";
  return o.str();
}

}  // namespace rabrl
