// `rabrl reproduce`: the paper's Section IV on a generated village (docs/experiment.md).

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "cli_common.h"
#include "rabrl/error.h"
#include "rabrl/experiment.h"
#include "rabrl/io.h"

namespace rabrl::cli {
namespace {

std::string Fmt(double v, const char* f = "%.4f") {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string Row(const std::string& name, const std::vector<double>& v, const char* f) {
  std::string row = "| " + name;
  for (double x : v) row += " | " + (std::isnan(x) ? std::string("no path") : Fmt(x, f));
  return row + " |\n";
}

std::string Report(const ExperimentResult& r, double figures_s, double total_s) {
  const ExperimentOptions& o = r.options;
  const auto& feats = r.observed_training.feature_names();
  const std::string& danger = r.world.danger;
  std::string header = "| Reward model |", rule = "|---|";
  for (const auto& f : feats) {
    header += " " + f + " |";
    rule += "---|";
  }
  std::ostringstream md;
  md << "# rabrl reproduce: the paper's experiment on the generated " << r.world.name << "\n\n";
  md << "World: " << r.world.map.width() << " x " << r.world.map.height() << " cells at "
     << r.world.map.resolution() << " m, seed " << o.seed << "; training map "
     << r.world.training.width() << " x " << r.world.training.height() << " cells"
     << (r.world.train_cols ? " (the top-left corner of the world)" : " (a separate map)")
     << " without " << danger << "; " << r.demos.size() << " demonstrations; " << o.runs
     << " runs per (scenario, model); dangerous class: " << danger << ".\n\n";
  auto list = [](const std::vector<double>& v) {
    std::string s = "(";
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + Fmt(v[i], "%g");
    return s + ")";
  };
  md << "Settings: W = " << list(o.values) << ", beta = " << o.beta << ", epsilon = " << o.epsilon
     << ", base cost = " << o.base_cost << ", Dirichlet alpha " << list(o.alpha)
     << ", demonstrator weights " << list(o.demonstrator_weights) << " (features in the order of "
     << "the tables), label noise " << o.label_noise << ", boundary flip " << o.boundary_flip
     << ", blobs " << o.blobs << ", footprint radius " << o.FootprintRadius()
     << " m (every model's costs under the robot's footprint).\n\n";
  md << "## Table I: marginal entropy H(w_i) (normalised: Shannon entropy over log |W|, 0..1)\n\n"
     << header << "\n"
     << rule << "\n";
  for (const auto& m : r.models)
    if (m.bayesian) {
      std::vector<double> h;
      for (const auto& u : m.posterior.uncertainty) h.push_back(u.entropy);
      md << Row(m.name, h, "%.4g");
    }
  md << "\n## Table II: feature weight vectors (costmap units per cell length)\n\n"
     << header << "\n"
     << rule << "\n";
  for (const auto& m : r.models) md << Row(m.name, m.weights, "%.3f");
  for (const char* metric : {"risk", "length"}) {
    const bool risk = std::string(metric) == "risk";
    md << "\n## Table "
       << (risk ? "III: total average risk (share of path cells on " + danger + ")"
                : std::string("IV: average path length (m)"))
       << "\n\n| Reward model |";
    for (const auto& s : r.world.scenarios) md << " " << s.name << " |";
    md << "\n|---|";
    for (std::size_t i = 0; i < r.world.scenarios.size(); ++i) md << "---|";
    md << "\n";
    for (const auto& m : r.models) {
      std::vector<double> v;
      for (const auto& s : r.world.scenarios) v.push_back(r.Mean(s.name, m.key, risk));
      md << Row(m.name, v, risk ? "%.4f" : "%.1f");
    }
    for (const auto& x : r.variants) {
      std::vector<double> v;
      for (const auto& s : r.world.scenarios) v.push_back(r.Mean(s.name, x.key, risk));
      md << Row(x.name + " (beyond the paper)", v, risk ? "%.4f" : "%.1f");
    }
  }
  if (!r.variants.empty()) {
    int failed = 0;
    for (const auto& run : r.variant_runs) failed += !std::isfinite(run.risk);
    md << "\nRows marked beyond the paper: the model's CVaR costmap (each cell's cost by CVaR of "
          "its posterior distribution, `--risk cvar:A`) and its uncertain terrain as obstacles "
          "(`--uncertain lethal`); "
       << failed << " of " << r.variant_runs.size()
       << " of their plans found no path and are left out of the means.\n";
  }
  if (!r.frontier.empty()) {
    md << "\n## Risk against length over CVaR levels (RABRL w/ Uniform, beyond the paper)\n\n"
          "Mean over every scenario and run of the plans on the model's CVaR costmap at each "
          "level (0: the posterior mean cost). fig_frontier.png.\n\n"
          "| CVaR level | risk | length (m) | no path |\n|---|---|---|---|\n";
    for (const auto& f : r.frontier)
      md << "| " << Fmt(f.level, "%g") << " | " << Fmt(f.risk) << " | " << Fmt(f.length, "%.1f")
         << " | " << f.unreachable << " |\n";
  }
  md << "\n## Two-tailed Welch t-tests against MaxEnt IRL\n\nrisk as in Table III, length in "
        "m.\n\n| Scenario | Model | Metric | mean | "
        "MaxEnt mean | t | df | p | note |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& c : r.comparisons)
    md << "| " << c.scenario << " | " << c.model << " | " << c.metric << " | " << Fmt(c.test.mean_a)
       << " | " << Fmt(c.test.mean_b) << " | " << Fmt(c.test.t, "%.3f") << " | "
       << Fmt(c.test.df, "%.2f") << " | " << Fmt(c.test.p, "%.6g") << " | " << c.test.note
       << " |\n";
  const Findings f = r.FindPattern();
  auto yes = [](bool b) { return b ? "yes" : "**no**"; };
  md << "\n## The paper's pattern (findings, not targets)\n\n"
     << "- " << danger
     << " has the highest marginal entropy in both RABRL models: " << yes(f.danger_highest_entropy)
     << "\n"
     << "- RABRL with the uniform prior gives " << danger
     << " the lowest weight: " << yes(f.uniform_danger_lowest) << "\n"
     << "- MaxEnt IRL leaves " << danger << " at its initial 0: " << yes(f.maxent_danger_at_initial)
     << "\n"
     << "- RABRL's mean risk is at most MaxEnt's in every scenario: " << yes(f.risk_at_most_maxent)
     << "\n"
     << "- scenarios where RABRL's mean risk is exactly 0: " << f.zero_risk_scenarios << " of "
     << r.world.scenarios.size() << "\n";
  md << "\n## The demonstrator's rationality tau\n\n"
     << "Prior log-uniform on [" << r.options.rationality.tau_min << ", "
     << r.options.rationality.tau_max
     << "] (nats per unit of path cost), marginalised (docs/model.md). Gauge: "
     << GaugeToString(r.models[0].posterior.gauge) << ".\n\n";
  for (int m = 0; m < 2; ++m)
    md << "- " << r.models[m].name << ": " << r.models[m].posterior.tau.BriefReport() << "\n";
  md << "- " << r.models[2].name << ": fitted tau " << Fmt(r.models[2].tau, "%.3f")
     << " nats per unit of path cost\n";
  md << "\n## MaxEnt IRL optimiser\n\n" << r.models[2].maxent.BriefReport() << "\n";
  md << "\n## Timings (s)\n\n| stage | seconds |\n|---|---|\n"
     << "| world | " << Fmt(r.seconds_world, "%.2f") << " |\n"
     << "| demonstrations | " << Fmt(r.seconds_demos, "%.2f") << " |\n"
     << "| learning: likelihood of every reward vector (shared by both RABRL models) | "
     << Fmt(r.seconds_likelihood, "%.2f") << " |\n";
  for (const auto& m : r.models)
    md << "| learning: " << m.name << " | " << Fmt(m.seconds, "%.2f") << " |\n";
  const std::size_t frontier_plans =
      r.frontier.size() * r.world.scenarios.size() * static_cast<std::size_t>(o.runs);
  md << "| planning (" << r.runs.size() << " plans of the paper's models, " << r.variant_runs.size()
     << " of the variants, " << frontier_plans << " for the frontier) | "
     << Fmt(r.seconds_planning, "%.2f") << " |\n"
     << "| of which the " << r.runs.size() << " plans of the paper's models | "
     << Fmt(r.seconds_paper_plans, "%.2f") << " |\n"
     << "| figures | " << Fmt(figures_s, "%.2f") << " |\n"
     << "| total | " << Fmt(total_s, "%.2f") << " |\n";
  md << "\nFigures: fig_world.png, fig_trajectories_<scenario>.png, fig_scatter.png, "
        "fig_marginals.png, fig_frontier.png.\n";
  return md.str();
}

nlohmann::json Results(const ExperimentResult& r) {
  const ExperimentOptions& o = r.options;
  nlohmann::json j;
  const auto& map = r.world.map;
  j["settings"] = {{"world", r.world.name},
                   {"size_m", o.village.size_m},
                   {"resolution", o.village.resolution},
                   {"seed", o.seed},
                   {"planner", o.planner},
                   {"runs", o.runs},
                   {"W", o.values},
                   {"beta", o.beta},
                   {"epsilon", o.epsilon},
                   {"alpha", o.alpha},
                   {"base_cost", o.base_cost},
                   {"demonstrator_weights", o.demonstrator_weights},
                   {"label_noise", o.label_noise},
                   {"boundary_flip", o.boundary_flip},
                   {"blobs", o.blobs},
                   {"footprint_radius", o.FootprintRadius()},
                   {"danger", r.world.danger}};
  j["features"] = r.observed_training.feature_names();
  j["map"] = {{"width", map.width()},
              {"height", map.height()},
              {"resolution", map.resolution()},
              {"image", "world/" + r.world.name + ".png"},
              {"training_image", "world/training.png"},
              {"train_cols", r.world.train_cols},
              {"train_rows", r.world.train_rows}};
  for (const auto& s : r.world.scenarios)
    j["scenarios"].push_back({{"name", s.name},
                              {"start", {s.start.col, s.start.row}},
                              {"goal", {s.goal.col, s.goal.row}},
                              {"danger_avoidable", s.danger_avoidable}});
  for (const auto& d : r.demos) {
    nlohmann::json cells = nlohmann::json::array();
    for (int c : d.cells)
      cells.push_back({c % r.world.training.width(), c / r.world.training.width()});
    j["demonstrations"].push_back({{"name", d.name}, {"cells", cells}});
  }
  for (const auto& m : r.models) {
    nlohmann::json mj = {
        {"key", m.key}, {"name", m.name}, {"weights", m.weights}, {"seconds", m.seconds}};
    if (m.bayesian) {
      mj["W"] = m.posterior.values;
      for (const auto& u : m.posterior.uncertainty)
        mj["per_feature"][u.name] = {{"marginal", u.marginal},
                                     {"entropy", u.entropy},
                                     {"mean", u.mean},
                                     {"selected", u.selected},
                                     {"rule", u.rule}};
      mj["map_vector"] = m.posterior.map_vector;
      mj["mean_vector"] = m.posterior.mean_vector;
      mj["gauge"] = GaugeToString(m.posterior.gauge);
      mj["tau"] = {{"median", m.posterior.tau.median},
                   {"q05", m.posterior.tau.q05},
                   {"q95", m.posterior.tau.q95},
                   {"at_upper_end", m.posterior.tau.at_upper_end},
                   {"at_lower_end", m.posterior.tau.at_lower_end}};
    } else {
      mj["tau"] = m.tau;
      mj["optimizer"] = {{"iterations", m.maxent.iterations},
                         {"log_likelihood", m.maxent.log_likelihood},
                         {"gradient_norm", m.maxent.gradient_norm},
                         {"termination", m.maxent.termination}};
    }
    j["models"].push_back(mj);
  }
  for (const auto& run : r.runs) {
    nlohmann::json path = nlohmann::json::array();
    for (int c : run.path) path.push_back({c % map.width(), c / map.width()});
    j["runs"].push_back({{"scenario", run.scenario},
                         {"model", run.model},
                         {"run", run.run},
                         {"risk", run.risk},
                         {"length_m", run.length},
                         {"path", path}});
  }
  j["variants"] = nlohmann::json::array();
  for (const auto& x : r.variants)
    j["variants"].push_back({{"key", x.key}, {"name", x.name}, {"model", x.model}});
  j["variant_runs"] = nlohmann::json::array();
  for (const auto& run : r.variant_runs) {
    nlohmann::json rr = {{"scenario", run.scenario}, {"model", run.model}, {"run", run.run}};
    rr["risk"] = std::isfinite(run.risk) ? nlohmann::json(run.risk) : nlohmann::json(nullptr);
    rr["length_m"] =
        std::isfinite(run.length) ? nlohmann::json(run.length) : nlohmann::json(nullptr);
    j["variant_runs"].push_back(rr);
  }
  j["frontier"] = nlohmann::json::array();
  for (const auto& f : r.frontier)
    j["frontier"].push_back(
        {{"cvar_level", f.level},
         {"risk", std::isfinite(f.risk) ? nlohmann::json(f.risk) : nlohmann::json(nullptr)},
         {"length_m", std::isfinite(f.length) ? nlohmann::json(f.length) : nlohmann::json(nullptr)},
         {"no_path", f.unreachable}});
  for (const auto& c : r.comparisons)
    j["comparisons"].push_back(
        {{"scenario", c.scenario},
         {"model", c.model},
         {"metric", c.metric},
         {"t", c.test.defined ? nlohmann::json(c.test.t) : nlohmann::json(nullptr)},
         {"df", c.test.df},
         {"p", c.test.p},
         {"defined", c.test.defined},
         {"note", c.test.note}});
  j["timings"] = {{"world", r.seconds_world},
                  {"demonstrations", r.seconds_demos},
                  {"likelihood", r.seconds_likelihood},
                  {"planning", r.seconds_planning},
                  {"paper_plans", r.seconds_paper_plans}};
  return j;
}

}  // namespace

void AddReproduce(CLI::App& root) {
  auto* app = root.add_subcommand(
      "reproduce", "Run the paper's experiment on a generated village (report, results, figures)");
  static std::string out = "out/reproduce";
  static ExperimentOptions o;
  app->add_option("--world", o.world, "village (the paper's Sec. IV) or gridworld (its Fig. 1)")
      ->check(CLI::IsMember({"village", "gridworld"}))
      ->capture_default_str();
  static bool no_figures = false;
  app->add_option("--out", out, "Output directory")->capture_default_str();
  app->add_option("--runs", o.runs, "Runs per (scenario, model)")->capture_default_str();
  app->add_option("--size", o.village.size_m, "Village side in metres")->capture_default_str();
  app->add_option("--resolution", o.village.resolution, "Metres per cell")->capture_default_str();
  app->add_option("--beta", o.beta, "Confidence in the demonstrator")->capture_default_str();
  app->add_option("--epsilon", o.epsilon, "Risk threshold")->capture_default_str();
  app->add_option("--footprint-radius", o.footprint_radius,
                  "Robot footprint radius in metres: each cell costs the worst terrain under it "
                  "(0: a point robot; -1: the world's, 1 m on the village, 0 on the gridworld)")
      ->capture_default_str();
  app->add_flag("--no-figures", no_figures, "Skip the matplotlib figures");
  app->add_option("--planner", o.planner,
                  "grid (8-connected A*) or lattice (16 headings, the paper's setup)")
      ->check(CLI::IsMember({"grid", "lattice"}))
      ->capture_default_str();
  app->add_option("--turning-radius", o.lattice_turning_radius,
                  "With --planner lattice: turning radius in metres (0: 4 cells)")
      ->capture_default_str();
  commands().push_back(
      {app, [] {
         const auto t0 = std::chrono::steady_clock::now();
         o.seed = globals().seed;
         o.threads = globals().threads;
         const ExperimentResult r =
             RunExperiment(o, [](const std::string& s) { Note("reproduce: " + s); });
         namespace fs = std::filesystem;
         // Every output replaces the previous run's together, or not at all (OutputBatch).
         io::OutputBatch batch;
         io::WriteMap(r.world.map, out + "/world/" + r.world.name);
         io::WriteMap(r.world.training, out + "/world/training");
         io::WriteMap(r.observed_training, out + "/world/training_observed");
         io::WritePaths(out + "/world/demos.csv", r.world.training, r.demos);
         const std::string results = Results(r).dump(1) + "\n";
         io::WriteTextAtomic(out + "/results.json", results);
         double figures_s = 0.0;
         if (!no_figures) {
           // The figures script reads results.json and writes its PNGs in a private temporary
           // folder (a name of safe characters for the shell); they join the batch from there.
           Note("reproduce: figures");
           const auto tf = std::chrono::steady_clock::now();
           const ScratchDir scratch("figures");
           const std::string& tmpl = scratch.path();
           {
             // The script's inputs, written at once (not staged): it reads them before the
             // batch commits.
             io::DirectWrites direct;
             io::WriteMap(r.world.map, tmpl + "/world/" + r.world.name);
             io::WriteTextAtomic(tmpl + "/results.json", results);
           }
           RunPlotScript("figures.py", tmpl);
           for (const auto& e : fs::directory_iterator(tmpl))
             if (e.path().extension() == ".png")
               io::WriteTextAtomic(out + "/" + e.path().filename().string(),
                                   io::ReadText(e.path().string()));
           figures_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - tf).count();
         }
         const double total =
             std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
         const std::string report = Report(r, figures_s, total);
         io::WriteTextAtomic(out + "/report.md", report);
         batch.Commit();
         std::printf("%s", report.c_str());
         Note("wrote " + out + "/report.md, results.json and figures");
         return 0;
       }});
}

}  // namespace rabrl::cli
