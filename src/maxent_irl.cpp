#include "rabrl/maxent_irl.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <memory>
#include <sstream>

#include "rabrl/error.h"

namespace rabrl {
bool MaxEntIrlOptions::Validate(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (max_iterations < 0) return fail("max_iterations must be >= 0");
  if (!(gradient_tolerance > 0)) return fail("gradient_tolerance must be > 0");
  if (!(l2 >= 0)) return fail("l2 must be >= 0");
  if (memory < 1) return fail("memory must be >= 1");
  for (double v : initial_weights)
    if (!std::isfinite(v)) return fail("initial weights must be finite");
  if (!(tau_min > 0) || !(tau_max >= tau_min) || !std::isfinite(tau_max))
    return fail("tau range must satisfy 0 < tau_min <= tau_max < inf");
  if (!(initial_tau >= tau_min && initial_tau <= tau_max))
    return fail("initial tau must lie in [tau_min, tau_max]");
  return true;
}

std::string MaxEntIrlSummary::BriefReport() const {
  std::ostringstream o;
  o << "MaxEnt IRL: " << termination << " after " << iterations << " iterations, log-likelihood "
    << log_likelihood << " nats, |grad| " << gradient_norm << " nats per unit weight, tau " << tau
    << " nats per unit of path cost" << (tau_at_bound ? " (at a bound of its range)" : "");
  return o.str();
}

std::string MaxEntIrlSummary::FullReport() const {
  std::ostringstream o;
  o << BriefReport() << "\n  objective evaluations " << evaluations << "\n  converged "
    << (converged ? "yes" : "no") << "\n";
  return o.str();
}

namespace {
// The sweep orders of FitMaxEntIrl's evaluations, one per goal, kept while the iterates' costs
// stay close to those an order was built for. An order is a Dijkstra order under the cost
// field's distinct row costs, and depends only on their ratios; any order gives the same fixed
// point to the solver's tolerance, a closer one fewer sweeps. The late iterates of a fit differ
// by 1e-3 in w, and building each one's order took 30% of a 512^2 fit.
struct MaxEntOrders {
  // The largest relative change of a cost ratio for which an order is kept. At 512^2 (125
  // solves): 1% built 65 orders, 3% 50, 5% 40 and was the fastest; at 10% the extra sweeps cost
  // more than the 30 builds saved (docs/benchmarks.md).
  static constexpr double kReuse = 0.05;
  struct Entry {
    std::shared_ptr<const GoalOrder> order;
    std::vector<double> key;  // row costs (kCost: / their minimum), when it was built
  };
  std::map<int, Entry> by_goal;  // goal cell -> entry; every goal present before the solves
};

std::shared_ptr<const GoalOrder> OrderOf(const RobotModel& model, const std::vector<double>& ws,
                                         double base, int goal, MaxEntOrders* cache) {
  if (!cache || model.options().sweep_order == SweepOrder::kGeometric)
    return model.OrderFor(ws, goal, base);
  double kappa;
  std::vector<double> cost = model.solver().RowCosts(ws, &kappa, base);
  // A cost order depends on the costs' ratios only, a soft order on the costs themselves.
  if (model.options().sweep_order == SweepOrder::kCost) {
    const double cmin = *std::min_element(cost.begin(), cost.end());
    for (double& c : cost) c /= cmin;
  }
  MaxEntOrders::Entry& e = cache->by_goal.at(goal);
  bool close = e.order && e.key.size() == cost.size();
  for (std::size_t k = 0; close && k < cost.size(); ++k)
    close = std::abs(cost[k] / e.key[k] - 1.0) <= MaxEntOrders::kReuse;
  if (!close) {
    e.order = model.OrderFor(ws, goal, base, std::move(e.order));  // in the old one's memory
    e.key = std::move(cost);
  }
  return e.order;
}

double Objective(const RobotModel& model, const std::vector<Demonstration>& demos,
                 const std::vector<double>& w, std::vector<double>* gradient, int threads,
                 double tau, bool tau_gradient, MaxEntOrders* orders) {
  const std::vector<std::vector<int>> by_goal = DemonstrationsByGoal(demos);
  std::vector<int> goals;
  for (const auto& group : by_goal) goals.push_back(demos[group[0]].goal());
  if (orders)
    for (int g : goals) orders->by_goal[g];  // the map's shape is fixed before the threads
  // The cost field tau (kappa_w - r_w): weights tau w with base tau b (rationality.h).
  std::vector<double> ws = w;
  for (double& x : ws) x *= tau;
  const std::vector<double> base{tau * model.options().base_cost};
  std::vector<DemoEvaluation> evals(demos.size());
  std::vector<double> expected_cost(demos.size(), 0.0);
  std::string error;
  if (threads <= 0) threads = omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (std::size_t gi = 0; gi < goals.size(); ++gi) {
    try {
      std::vector<SoftValues> sv;
      model.solver().SolveBatch(OrderOf(model, ws, base[0], goals[gi], orders), {ws}, &sv, nullptr,
                                &base);
      // The goal's demonstrations together: their flows share the solution (and lanes).
      std::vector<const Demonstration*> group;
      for (int j : by_goal[gi]) group.push_back(&demos[j]);
      std::vector<DemoEvaluation> ev = model.Evaluate(sv[0], group);
      for (std::size_t c = 0; c < group.size(); ++c) {
        const std::size_t j = by_goal[gi][c];
        evals[j] = std::move(ev[c]);
        // E[tau C_w] = E[L] tau kappa_w - tau w . mu
        double e = evals[j].expected_length * sv[0].kappa;
        for (std::size_t k = 0; k < w.size(); ++k) e -= ws[k] * evals[j].expected_feature_counts[k];
        expected_cost[j] = e;
      }
    } catch (const std::exception& e) {
#pragma omp critical
      if (error.empty()) error = e.what();
    }
  }
  if (!error.empty()) throw Error(error);
  double f = 0.0;
  if (gradient) gradient->assign(w.size() + (tau_gradient ? 1 : 0), 0.0);
  for (std::size_t j = 0; j < evals.size(); ++j) {
    const auto& e = evals[j];
    f += e.log_likelihood;
    if (!gradient) continue;
    // e.gradient is d/d(tau w); the chain rule gives tau times it for d/dw.
    for (std::size_t k = 0; k < w.size(); ++k) (*gradient)[k] += tau * e.gradient[k];
    if (tau_gradient) (*gradient)[w.size()] += expected_cost[j] - e.cost;
  }
  return f;
}

}  // namespace

double MaxEntObjective(const RobotModel& model, const std::vector<Demonstration>& demos,
                       const std::vector<double>& w, std::vector<double>* gradient, int threads,
                       double tau, bool tau_gradient) {
  return Objective(model, demos, w, gradient, threads, tau, tau_gradient, nullptr);
}

MaxEntIrlResult FitMaxEntIrl(const RobotModel& model, const std::vector<Demonstration>& demos,
                             const MaxEntIrlOptions& options) {
  std::string err;
  if (!options.Validate(&err)) throw Error("maxent options: " + err);
  if (demos.empty()) throw Error("maxent: no demonstrations");
  const int D = model.graph().num_features;
  std::vector<double> w0 = options.initial_weights;
  if (w0.empty()) w0.assign(D, 0.0);
  if (static_cast<int>(w0.size()) != D) throw Error("maxent: initial weights have the wrong size");

  MaxEntIrlResult res;
  MaxEntIrlSummary& s = res.summary;
  // Parameters x = (w, t), t = ln tau in [lo, hi] when tau is learned: a bound constraint,
  // handled by projection and an active set (below). A logistic map onto the range, tried
  // first, flattens the objective as tau nears a bound (s' -> 0): with the optimum at
  // tau_max, as on the benchmark maps, L-BFGS then spent most of its iterations creeping
  // toward it (51 iterations against 23 at 512^2, docs/benchmarks.md).
  const bool learn = options.learn_tau && options.tau_max > options.tau_min;
  const double lo = std::log(options.tau_min), hi = std::log(options.tau_max);
  auto tau_of = [&](const std::vector<double>& x) {
    return learn ? std::exp(x[D]) : options.initial_tau;
  };
  MaxEntOrders orders;
  // Minimise F(x) = -L(w, tau) + l2/2 |w - w0|^2.
  auto eval = [&](const std::vector<double>& x, std::vector<double>& grad) {
    ++s.evaluations;
    const std::vector<double> w(x.begin(), x.begin() + D);
    const double ll = Objective(model, demos, w, &grad, options.threads, tau_of(x), learn, &orders);
    double f = -ll;
    for (int k = 0; k < D; ++k) {
      grad[k] = -grad[k] + options.l2 * (w[k] - w0[k]);
      f += 0.5 * options.l2 * (w[k] - w0[k]) * (w[k] - w0[k]);
    }
    if (learn) grad[D] = -grad[D];
    return std::make_pair(f, ll);
  };
  const int P = D + (learn ? 1 : 0);
  std::vector<double> w = w0, g(P), gn(P), wn(P);
  if (learn) w.push_back(std::clamp(std::log(options.initial_tau), lo, hi));
  // t is active when it sits on a bound and descent would leave the range: it is then held
  // there, and the step, the gradient's norm and L-BFGS's products see only the free
  // parameters (the projected gradient).
  std::vector<double> free_mask(P, 1.0);
  auto update_active = [&](const std::vector<double>& x, const std::vector<double>& grad) {
    if (!learn) return;
    const bool active = (x[D] <= lo && grad[D] > 0.0) || (x[D] >= hi && grad[D] < 0.0);
    free_mask[D] = active ? 0.0 : 1.0;
  };
  auto dot_free = [&](const std::vector<double>& u, const std::vector<double>& v) {
    double r = 0.0;
    for (int k = 0; k < P; ++k) r += free_mask[k] * u[k] * v[k];
    return r;
  };
  auto [f, ll] = eval(w, g);
  std::deque<std::pair<std::vector<double>, std::vector<double>>> hist;  // (s, y)
  update_active(w, g);
  const double gtol = options.gradient_tolerance * static_cast<double>(demos.size());
  s.termination = "iteration limit";
  for (s.iterations = 0; s.iterations < options.max_iterations; ++s.iterations) {
    if (std::sqrt(dot_free(g, g)) <= gtol) {
      s.converged = true;
      s.termination = "gradient tolerance reached";
      break;
    }
    // L-BFGS two-loop recursion on the free parameters: direction p = -H g.
    std::vector<double> q = g;
    for (int k = 0; k < P; ++k) q[k] *= free_mask[k];
    std::vector<double> alpha(hist.size());
    for (int i = static_cast<int>(hist.size()) - 1; i >= 0; --i) {
      alpha[i] = dot_free(hist[i].first, q) / dot_free(hist[i].second, hist[i].first);
      for (int k = 0; k < P; ++k) q[k] -= free_mask[k] * alpha[i] * hist[i].second[k];
    }
    double gamma = 1.0;
    if (!hist.empty())
      gamma = dot_free(hist.back().first, hist.back().second) /
              dot_free(hist.back().second, hist.back().second);
    else
      gamma = 1.0 / std::max(1.0, std::sqrt(dot_free(g, g)));
    for (auto& v : q) v *= gamma;
    for (std::size_t i = 0; i < hist.size(); ++i) {
      const double beta = dot_free(hist[i].second, q) / dot_free(hist[i].second, hist[i].first);
      for (int k = 0; k < P; ++k) q[k] += free_mask[k] * hist[i].first[k] * (alpha[i] - beta);
    }
    std::vector<double> p(P);
    for (int k = 0; k < P; ++k) p[k] = -free_mask[k] * q[k];
    double slope = dot_free(p, g);
    if (!(slope < 0)) {  // not a descent direction: restart with steepest descent
      hist.clear();
      const double gn2 = std::sqrt(dot_free(g, g));
      for (int k = 0; k < P; ++k) p[k] = -free_mask[k] * g[k] / std::max(1.0, gn2);
      slope = dot_free(p, g);
    }
    // Backtracking along the projected path x(step) = clamp(x + step p), with Armijo's
    // condition on the step actually taken.
    double step = 1.0, fn = 0.0, lln = 0.0;
    bool accepted = false;
    for (int ls = 0; ls < 40; ++ls) {
      for (int k = 0; k < P; ++k) wn[k] = w[k] + step * p[k];
      if (learn) wn[D] = std::clamp(wn[D], lo, hi);
      double taken = 0.0;
      for (int k = 0; k < P; ++k) taken += g[k] * (wn[k] - w[k]);
      try {
        std::tie(fn, lln) = eval(wn, gn);
      } catch (const Error&) {
        fn = INFINITY;  // a step into a divergent model: shrink it
      }
      if (fn <= f + 1e-4 * taken) {
        accepted = true;
        break;
      }
      step *= 0.5;
    }
    if (!accepted) {
      s.converged = true;
      s.termination = "line search made no progress (optimum to numerical precision)";
      break;
    }
    std::vector<double> sv(P), yv(P);
    for (int k = 0; k < P; ++k) {
      sv[k] = wn[k] - w[k];
      yv[k] = gn[k] - g[k];
    }
    const double rel = std::abs(f - fn) / std::max(1.0, std::abs(f));
    w = wn;
    g = gn;
    f = fn;
    ll = lln;
    update_active(w, g);  // the pairs stay: their products are over the free parameters
    if (dot_free(sv, yv) > 1e-12) {
      hist.emplace_back(sv, yv);
      if (static_cast<int>(hist.size()) > options.memory) hist.pop_front();
    }
    if (rel < 1e-12) {
      s.converged = true;
      s.termination = "objective change below 1e-12 relative";
      ++s.iterations;
      break;
    }
  }
  res.tau = tau_of(w);
  res.weights.assign(w.begin(), w.begin() + D);
  s.tau = res.tau;
  s.tau_at_bound = learn && (std::log(res.tau) - lo < 0.01 * (hi - lo) ||
                             hi - std::log(res.tau) < 0.01 * (hi - lo));
  s.log_likelihood = ll;
  s.gradient_norm = std::sqrt(dot_free(g, g));  // projected: 0 along an active bound
  return res;
}

}  // namespace rabrl
