#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "cli_common.h"
#include "mpi_shards.h"
#include "rabrl/error.h"
#include "rabrl/io.h"
#include "rabrl/maxent_irl.h"
#include "rabrl/posterior.h"

namespace rabrl::cli {
namespace {

// One row per vector of the space; where the unseen features are summed out (a space over
// --max-vectors), one row per seen-block vector with only the seen features' columns, and
// log_prior the seen block's prior (docs/formats.md).
std::string PosteriorCsv(const Posterior& p) {
  std::ostringstream o;
  o.precision(17);
  for (std::size_t k = 0; k < p.features.size(); ++k)
    if (!p.summed[k]) o << p.features[k] << ",";
  o << "log_prior,log_likelihood,log_posterior,posterior\n";
  for (std::size_t i = 0; i < p.vectors.size(); ++i) {
    for (std::size_t k = 0; k < p.vectors[i].size(); ++k)
      if (!p.summed[k]) o << p.vectors[i][k] << ",";
    o << p.log_prior[i] << ",";
    // Empty: not computed (no prior admits the vector, or its class was bounded away).
    if (std::isfinite(p.log_likelihood[i])) o << p.log_likelihood[i];
    o << "," << p.log_posterior[i] << "," << p.posterior[i] << "\n";
  }
  return o.str();
}

}  // namespace

void AddLearn(CLI::App& root) {
  auto* app =
      root.add_subcommand("learn", "Learn weights from demonstrations (RABRL or MaxEnt IRL)");
  static std::string map_path, demos_path, method = "rabrl", prior = "uniform", alpha,
                                           values = "-2,-1,0,1", likelihood = "maxent", features,
                                           out, init;
  static double beta = 0.3, epsilon = 0.01, base = 2.0, max_vectors = 1e6, l2 = 0.0;
  static double tau_min = 1.0, tau_max = 64.0, tau_fixed = 0.0;
  static std::string gauge = "auto";
  // auto: cost orders for the posterior (its batches at 512^2 took 8.0-8.4 s against 13.1-14.1
  // s in the geometric order; soft orders take fewer sweeps there but cost more to build than
  // they save), soft orders for MaxEnt IRL (3.2-3.3 s against 4.5-4.6 s at 512^2;
  // docs/benchmarks.md "Soft orders").
  static std::string sweep_order = "auto";
  static int max_orders = SolverOptions{}.max_orders;
  static double corridor_stretch = SolverOptions{}.corridor_stretch;
  static int iterations = 200;
  app->add_option("--map", map_path, "Training map")->required();
  static MapEditFlags region;
  AddRegionOptions(app, &region);
  app->add_option("--demos", demos_path, "Demonstrations CSV")->required();
  app->add_option("--method", method, "rabrl or maxent")
      ->capture_default_str()
      ->check(CLI::IsMember({"rabrl", "maxent"}));
  app->add_option("--prior", prior, "uniform, dirichlet or flat")
      ->capture_default_str()
      ->check(CLI::IsMember({"uniform", "dirichlet", "flat"}));
  app->add_option("--alpha", alpha, "Dirichlet alpha per feature, e.g. grass=2,mud=1.2,asphalt=4");
  app->add_option("--values", values, "The value set W (each weight takes one of these)")
      ->capture_default_str();
  static std::string values_alias;
  app->add_option("--weights", values_alias,
                  "Deprecated name of --values (in costmap and plan --weights are the weights)");
  app->add_option("--features", features, "Features to learn, in order (default: the map's)");
  app->add_option("--likelihood", likelihood, "maxent or paper (Eq. 10 as printed)")
      ->capture_default_str()
      ->check(CLI::IsMember({"maxent", "paper"}));
  app->add_option("--beta", beta, "Confidence in the demonstrator")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  app->add_option("--epsilon", epsilon, "Risk threshold: lowest weight when H >= 1 - epsilon")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  app->add_option("--sweep-order", sweep_order,
                  "Position order of the solves: geometric (one per goal), cost (the "
                  "posterior's vectors clustered by how their costs rank the classes, an order "
                  "each by cost-to-go; MaxEnt IRL's iterates each in their own), soft (as "
                  "cost, each order by the soft cost-to-go of its costs: the fewest sweeps) or "
                  "auto (cost for rabrl, soft for maxent; docs/scale.md)")
      ->capture_default_str()
      ->check(CLI::IsMember({"geometric", "cost", "soft", "auto"}));
  app->add_option("--max-orders", max_orders,
                  "The posterior's most sweep orders per goal and batch with --sweep-order "
                  "cost or soft: more orders fit the vectors better (fewer sweeps) but each "
                  "costs a pass over the map to build")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  app->add_option("--corridor-stretch", corridor_stretch,
                  "The posterior solves a vector whose corridor's stretch 1 / alpha is at most "
                  "this (high rationalities) in that corridor alone, the cells its likelihood "
                  "depends on to 1e-13 nats; 0: every solve on the whole map (docs/model.md)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e6));
  app->add_option("--base-cost", base, "Base cost b")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app->add_option("--max-vectors", max_vectors,
                  "Largest space enumerated: above it the unseen features are summed out "
                  "exactly, and the seen block alone must fit")
      ->capture_default_str();
  app->add_option("--gauge", gauge,
                  "seen-max (one vector per shift class: the best seen feature at max W), none "
                  "(the paper's W^D) or auto (seen-max on label maps)")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "seen-max", "none"}));
  app->add_option("--tau-min", tau_min,
                  "Lower end of the demonstrator rationality's log-uniform prior")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app->add_option("--tau-max", tau_max, "Upper end of that prior")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app->add_option("--tau", tau_fixed, "Fix the rationality tau instead (1: the model without tau)")
      ->check(CLI::PositiveNumber);
  app->add_option("--init", init, "MaxEnt initial weights name=value,... (default 0)");
  app->add_option("--l2", l2, "MaxEnt ridge toward the initial weights")->capture_default_str();
  app->add_option("--iterations", iterations, "MaxEnt iteration limit")->capture_default_str();
  app->add_option("--out", out, "Output directory (model.json, posterior.csv)")->required();
  commands().push_back(
      {app, [] {
         const auto t0 = std::chrono::steady_clock::now();
         // Under mpirun the ranks meet in the posterior's gathers: an error before then is
         // announced to the others (mpi_shards.h).
         ExpectCollectives(method == "rabrl");
         // model.json and posterior.csv replace the previous ones together, or not at all; --out
         // is created only then.
         io::OutputBatch batch;
         FeatureMap map = ApplyMapEdits(io::ReadMap(map_path), map_path, region);
         if (!features.empty()) {
           // Select and order features: rebuild the layers in the requested order.
           std::vector<std::string> names;
           std::stringstream ss(features);
           for (std::string f; std::getline(ss, f, ',');) names.push_back(f);
           map = SelectFeatures(map, names);
         }
         const auto demos = io::ReadDemonstrations(demos_path, map);
         SolverOptions so;
         so.base_cost = base;
         // Memory, before anything large is allocated. MaxEnt IRL keeps every goal's order (the
         // model caches them) and solves in full. The posterior keeps the goals' orders across
         // its batches where they fit, and otherwise builds each per batch and drops it.
         const int goals = DistinctGoals(demos), lanes = FlowLanes(demos);
         const MotionGraphSize size = MotionGraph::SizeOf(map);
         StringToSweepOrder(sweep_order, method == "maxent", &so.sweep_order);
         so.max_orders = max_orders;
         so.corridor_stretch = corridor_stretch;
         // Without --threads, a job that does not fit on every core runs on fewer.
         if (method == "maxent") {
           CheckMemoryOrFewerThreads(
               [&](int t) { return EstimateMemory(map, size, 1, goals, true, true, t, lanes); },
               "learn --method maxent");
         } else {
           const bool full = likelihood == "paper";
           if (so.sweep_order != SweepOrder::kGeometric) {
             // An order per (goal, cluster), built per batch and dropped after its last group.
             CheckMemoryOrFewerThreads(
                 [&](int t) {
                   return EstimateMemory(map, size, 1L << 40, goals * so.max_orders, full, false, t,
                                         lanes);
                 },
                 "learn");
           } else {
             const MemoryEstimate kept =
                 EstimateMemory(map, size, 1L << 40, goals, full, true, ThreadCount(), lanes);
             so.keep_goal_orders = FitsInMemory(kept);
             if (!so.keep_goal_orders)
               Note("goal orders are built per batch and dropped: keeping them would need " +
                    kept.Report());
             if (so.keep_goal_orders)
               CheckMemory(kept, "learn");
             else
               CheckMemoryOrFewerThreads(
                   [&](int t) {
                     return EstimateMemory(map, size, 1L << 40, goals, full, false, t, lanes);
                   },
                   "learn");
           }
         }
         const RobotModel model(map, so);
         nlohmann::json j;
         j["method"] = method;
         j["features"] = map.feature_names();
         j["settings"] = {{"map", map_path},
                          {"demos", demos_path},
                          {"base_cost", base},
                          {"demonstrations", demos.size()},
                          {"threads", globals().threads}};
         RationalityOptions ro;
         ro.tau_min = tau_fixed > 0 ? tau_fixed : tau_min;
         ro.tau_max = tau_fixed > 0 ? tau_fixed : tau_max;
         {
           std::string err;
           if (!ro.Validate(base, &err)) throw Error("--tau-min/--tau-max/--tau: " + err);
         }
         j["settings"]["tau_prior"] = {{"kind", ro.fixed() ? "fixed" : "log-uniform"},
                                       {"min", ro.tau_min},
                                       {"max", ro.tau_max}};
         const std::vector<bool> seen = FeaturesWithCells(map);
         j["seen"] = seen;
         if (method == "maxent") {
           if (globals().rank > 0) return 0;  // not sharded: rank 0 runs it alone
           MaxEntIrlOptions mo;
           mo.max_iterations = iterations;
           mo.l2 = l2;
           mo.threads = globals().threads;
           mo.learn_tau = !ro.fixed();
           mo.tau_min = ro.tau_min;
           mo.tau_max = ro.tau_max;
           mo.initial_tau = ro.tau_min;
           if (!init.empty())
             mo.initial_weights = io::ParseNamedValues(init, map.feature_names(), "--init");
           const auto r = FitMaxEntIrl(model, demos, mo);
           j["weights"] = r.weights;
           j["selected"] = r.weights;
           j["tau"] = {{"fitted", r.tau}, {"at_bound", r.summary.tau_at_bound}};
           j["settings"]["l2"] = l2;
           j["settings"]["initial_weights"] = mo.initial_weights.empty()
                                                  ? std::vector<double>(map.num_features(), 0.0)
                                                  : mo.initial_weights;
           j["optimizer"] = {{"iterations", r.summary.iterations},
                             {"evaluations", r.summary.evaluations},
                             {"log_likelihood", r.summary.log_likelihood},
                             {"gradient_norm", r.summary.gradient_norm},
                             {"converged", r.summary.converged},
                             {"termination", r.summary.termination}};
           Note(r.summary.BriefReport());
           std::printf("weights: %s  (costmap units per cell length)\n",
                       FormatWeights(map.feature_names(), r.weights).c_str());
         } else {
           PosteriorOptions po;
           if (!values_alias.empty()) {
             Note("learn --weights is deprecated: the value set is --values");
             values = values_alias;
           }
           po.values = io::ParseNumberList(values, "--values");
           StringToPriorKind(prior, &po.prior);
           StringToLikelihoodKind(likelihood, &po.likelihood);
           if (po.prior == PriorKind::kDirichlet) {
             if (alpha.empty()) throw Error("--prior dirichlet needs --alpha");
             po.alpha = io::ParseNamedValues(alpha, map.feature_names(), "--alpha");
           }
           po.beta = beta;
           po.epsilon = epsilon;
           po.max_vectors = max_vectors;
           po.threads = ThreadCount();
           po.shards = globals().shards;
           po.rationality = ro;
           if (gauge != "auto") {
             Gauge g;
             StringToGauge(gauge, &g);
             po.gauge = g;
           }
           Progress bar("posterior");
           const Posterior p = ComputePosterior(model, demos, po, std::ref(bar));
           ExpectCollectives(false);
           if (globals().rank > 0) return 0;  // rank 0 writes the outputs
           j["settings"].update({{"prior", prior},
                                 {"alpha", po.alpha},
                                 {"likelihood", likelihood},
                                 {"beta", beta},
                                 {"epsilon", epsilon}});
           j["W"] = p.values;
           // The posterior table: every vector, or the seen block with the unseen summed out.
           j["posterior_table"] =
               std::find(p.summed.begin(), p.summed.end(), true) != p.summed.end()
                   ? "seen block, unseen features summed out"
                   : "every vector";
           j["gauge"] = GaugeToString(p.gauge);
           j["tau"] = {{"marginalised", p.tau.marginalised},
                       {"median", p.tau.median},
                       {"mean", p.tau.mean},
                       {"mode", p.tau.mode},
                       {"q05", p.tau.q05},
                       {"q95", p.tau.q95},
                       {"at_lower_end", p.tau.at_lower_end},
                       {"at_upper_end", p.tau.at_upper_end},
                       {"quadrature",
                        {{"evaluations", p.tau_evaluations},
                         {"refinements", p.quadrature_levels},
                         {"last_change", p.quadrature_change},
                         {"classes_bounded_negligible", p.pruned_classes},
                         {"classes_never_solved", p.never_solved_classes}}}};
           for (const auto& u : p.uncertainty)
             j["per_feature"][u.name] = {
                 {"seen", static_cast<bool>(seen[&u - p.uncertainty.data()])},
                 {"marginal", u.marginal},
                 {"entropy", u.entropy},
                 {"mean", u.mean},
                 {"selected", u.selected},
                 {"rule", u.rule}};
           j["weights"] = p.selected;
           j["selected"] = p.selected;
           j["map_vector"] = p.map_vector;
           j["mean_vector"] = p.mean_vector;
           j["solves"] = p.solves;
           j["distinct_vectors"] = p.distinct_vectors;
           j["sweeps"] = p.sweeps;
           j["corridor_solves"] = p.corridor_solves;
           j["map_sweeps"] = p.map_sweeps;
           // How this run went: the only part of model.json that differs between runs of one job.
           j["timings"]["ranks"] = globals().shards ? globals().shards->size() : 1;
           j["timings"]["likelihood_s"] = p.seconds_likelihood;
           j["timings"]["posterior_s"] = p.seconds_total;
           io::WriteTextAtomic(out + "/posterior.csv", PosteriorCsv(p));  // staged (batch)
           std::printf("%s", p.FullReport().c_str());
         }
         j["timings"]["total_s"] =
             std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
         io::WriteTextAtomic(out + "/model.json", j.dump(2) + "\n");
         batch.Commit();
         Note("wrote " + out + "/model.json");
         return 0;
       }});
}

}  // namespace rabrl::cli
