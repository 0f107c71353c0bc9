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

std::string Report(const ExperimentResult& r, const ExperimentOptions& o, double figures_s,
                   double total_s) {
  const std::vector<std::string> feats = {"grass", "mud", "asphalt"};
  std::ostringstream md;
  md << "# rabrl reproduce: the paper's experiment on a generated village\n\n";
  md << "World: " << r.village.map.width() << " x " << r.village.map.height() << " cells at "
     << o.village.resolution << " m (" << o.village.size_m << " m square), seed " << o.seed
     << "; training area " << r.village.train_cols << " x " << r.village.train_rows
     << " cells (top-left, no mud); " << r.demos.size() << " demonstrations; " << o.runs
     << " runs per (scenario, model).\n\n";
  md << "Settings: W = {";
  for (std::size_t i = 0; i < o.values.size(); ++i) md << (i ? ", " : "") << o.values[i];
  md << "}, beta = " << o.beta << ", epsilon = " << o.epsilon << ", base cost = " << o.base_cost
     << ", Dirichlet alpha (grass, mud, asphalt) = (" << o.alpha[0] << ", " << o.alpha[1] << ", "
     << o.alpha[2] << "), demonstrator weights = (" << o.demonstrator_weights[0] << ", "
     << o.demonstrator_weights[1] << ", " << o.demonstrator_weights[2] << "), label noise "
     << o.label_noise << ", boundary flip " << o.boundary_flip << ", blobs " << o.blobs << ".\n\n";
  md << "## Table I: marginal entropy H(w_i)\n\n| Reward model | grass | mud | asphalt |\n|---|---|---|---|\n";
  for (const auto& m : r.models)
    if (m.bayesian) {
      md << "| " << m.name;
      for (const auto& u : m.posterior.uncertainty) md << " | " << Fmt(u.entropy, "%.4g");
      md << " |\n";
    }
  md << "\n## Table II: feature weight vectors\n\n| Reward model | grass | mud | asphalt |\n|---|---|---|---|\n";
  for (const auto& m : r.models) {
    md << "| " << m.name;
    for (double w : m.weights) md << " | " << Fmt(w, "%.3f");
    md << " |\n";
  }
  for (const char* metric : {"risk", "length"}) {
    const bool risk = std::string(metric) == "risk";
    md << "\n## Table " << (risk ? "III: total average risk" : "IV: average path length (m)")
       << "\n\n| Reward model |";
    for (const auto& s : r.village.scenarios) md << " " << s.name << " |";
    md << "\n|---|";
    for (std::size_t i = 0; i < r.village.scenarios.size(); ++i) md << "---|";
    md << "\n";
    for (const auto& m : r.models) {
      md << "| " << m.name;
      for (const auto& s : r.village.scenarios)
        md << " | " << Fmt(r.Mean(s.name, m.key, risk), risk ? "%.4f" : "%.1f");
      md << " |\n";
    }
  }
  md << "\n## Two-tailed Welch t-tests against MaxEnt IRL\n\n| Scenario | Model | Metric | mean | MaxEnt mean | t | df | p | note |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& c : r.comparisons)
    md << "| " << c.scenario << " | " << c.model << " | " << c.metric << " | "
       << Fmt(c.test.mean_a) << " | " << Fmt(c.test.mean_b) << " | " << Fmt(c.test.t, "%.3f")
       << " | " << Fmt(c.test.df, "%.2f") << " | " << Fmt(c.test.p, "%.6g") << " | " << c.test.note
       << " |\n";
  // The paper's pattern, stated as findings.
  const auto& uni = r.models[0];
  const auto& ent = uni.posterior.uncertainty;
  const bool mud_highest = ent[1].entropy >= ent[0].entropy && ent[1].entropy >= ent[2].entropy &&
                           r.models[1].posterior.uncertainty[1].entropy >= r.models[1].posterior.uncertainty[0].entropy &&
                           r.models[1].posterior.uncertainty[1].entropy >= r.models[1].posterior.uncertainty[2].entropy;
  const bool mud_lowest = uni.weights[1] <= uni.weights[0] && uni.weights[1] <= uni.weights[2];
  const bool maxent_zero = r.models[2].weights[1] == 0.0;
  bool risk_le = true;
  int zero_scen = 0;
  for (const auto& s : r.village.scenarios) {
    bool all_zero = true;
    for (int k = 0; k < 2; ++k) {
      risk_le &= r.Mean(s.name, r.models[k].key, true) <= r.Mean(s.name, "maxent", true);
      all_zero &= r.Mean(s.name, r.models[k].key, true) == 0.0;
    }
    zero_scen += all_zero;
  }
  auto yes = [](bool b) { return b ? "yes" : "**no**"; };
  md << "\n## The paper's pattern (findings, not targets)\n\n"
     << "- mud has the highest marginal entropy in both RABRL models: " << yes(mud_highest) << "\n"
     << "- RABRL with the uniform prior gives mud the lowest weight: " << yes(mud_lowest) << "\n"
     << "- MaxEnt IRL leaves mud at its initial 0: " << yes(maxent_zero) << "\n"
     << "- RABRL's mean risk is at most MaxEnt's in every scenario: " << yes(risk_le) << "\n"
     << "- RABRL's mean risk is exactly 0 in at least two scenarios: " << yes(zero_scen >= 2)
     << " (" << zero_scen << ")\n";
  md << "\n## MaxEnt IRL optimiser\n\n" << r.models[2].maxent.BriefReport() << "\n";
  md << "\n## Timings (s)\n\n| stage | seconds |\n|---|---|\n"
     << "| world | " << Fmt(r.seconds_world, "%.2f") << " |\n"
     << "| demonstrations | " << Fmt(r.seconds_demos, "%.2f") << " |\n"
     << "| learning: likelihood of every reward vector (shared by both RABRL models) | "
     << Fmt(r.seconds_likelihood, "%.2f") << " |\n";
  for (const auto& m : r.models)
    md << "| learning: " << m.name << " | " << Fmt(m.seconds, "%.2f") << " |\n";
  md << "| planning (" << r.runs.size() << " plans) | " << Fmt(r.seconds_planning, "%.2f") << " |\n"
     << "| figures | " << Fmt(figures_s, "%.2f") << " |\n"
     << "| total | " << Fmt(total_s, "%.2f") << " |\n";
  md << "\nFigures: fig_village.png, fig_trajectories_T1.png .. T3, fig_scatter.png, fig_marginals.png.\n";
  return md.str();
}

nlohmann::json Results(const ExperimentResult& r, const ExperimentOptions& o) {
  nlohmann::json j;
  const auto& map = r.village.map;
  j["settings"] = {{"size_m", o.village.size_m}, {"resolution", o.village.resolution},
                   {"seed", o.seed}, {"runs", o.runs}, {"W", o.values}, {"beta", o.beta},
                   {"epsilon", o.epsilon}, {"alpha", o.alpha}, {"base_cost", o.base_cost},
                   {"demonstrator_weights", o.demonstrator_weights}, {"label_noise", o.label_noise},
                   {"boundary_flip", o.boundary_flip}, {"blobs", o.blobs}, {"danger", o.danger}};
  j["features"] = {"grass", "mud", "asphalt"};
  j["map"] = {{"width", map.width()}, {"height", map.height()}, {"resolution", map.resolution()},
              {"image", "world/village.png"}, {"train_cols", r.village.train_cols},
              {"train_rows", r.village.train_rows}};
  for (const auto& s : r.village.scenarios)
    j["scenarios"].push_back({{"name", s.name}, {"start", {s.start.col, s.start.row}},
                              {"goal", {s.goal.col, s.goal.row}}, {"mud_avoidable", s.mud_avoidable}});
  for (const auto& d : r.demos) {
    nlohmann::json cells = nlohmann::json::array();
    for (int c : d.cells) cells.push_back({c % r.village.training.width(), c / r.village.training.width()});
    j["demonstrations"].push_back({{"name", d.name}, {"cells", cells}});
  }
  for (const auto& m : r.models) {
    nlohmann::json mj = {{"key", m.key}, {"name", m.name}, {"weights", m.weights}, {"seconds", m.seconds}};
    if (m.bayesian) {
      mj["W"] = m.posterior.values;
      for (const auto& u : m.posterior.uncertainty)
        mj["per_feature"][u.name] = {{"marginal", u.marginal}, {"entropy", u.entropy},
                                     {"mean", u.mean}, {"selected", u.selected}, {"rule", u.rule}};
      mj["map_vector"] = m.posterior.map_vector;
      mj["mean_vector"] = m.posterior.mean_vector;
    } else {
      mj["optimizer"] = {{"iterations", m.maxent.iterations}, {"log_likelihood", m.maxent.log_likelihood},
                         {"gradient_norm", m.maxent.gradient_norm}, {"termination", m.maxent.termination}};
    }
    j["models"].push_back(mj);
  }
  for (const auto& run : r.runs) {
    nlohmann::json path = nlohmann::json::array();
    for (int c : run.path) path.push_back({c % map.width(), c / map.width()});
    j["runs"].push_back({{"scenario", run.scenario}, {"model", run.model}, {"run", run.run},
                         {"risk", run.risk}, {"length_m", run.length}, {"path", path}});
  }
  for (const auto& c : r.comparisons)
    j["comparisons"].push_back({{"scenario", c.scenario}, {"model", c.model}, {"metric", c.metric},
                                {"t", c.test.defined ? nlohmann::json(c.test.t) : nlohmann::json(nullptr)},
                                {"df", c.test.df}, {"p", c.test.p}, {"defined", c.test.defined},
                                {"note", c.test.note}});
  j["timings"] = {{"world", r.seconds_world}, {"demonstrations", r.seconds_demos},
                  {"likelihood", r.seconds_likelihood}, {"planning", r.seconds_planning}};
  return j;
}

}  // namespace

void AddReproduce(CLI::App& root) {
  auto* app = root.add_subcommand("reproduce", "Run the paper's experiment on a generated village (report, results, figures)");
  static std::string out = "out/reproduce";
  static ExperimentOptions o;
  static bool no_figures = false;
  app->add_option("--out", out, "Output directory")->capture_default_str();
  app->add_option("--runs", o.runs, "Runs per (scenario, model)")->capture_default_str();
  app->add_option("--size", o.village.size_m, "World side in metres")->capture_default_str();
  app->add_option("--resolution", o.village.resolution, "Metres per cell")->capture_default_str();
  app->add_option("--beta", o.beta, "Confidence in the demonstrator")->capture_default_str();
  app->add_option("--epsilon", o.epsilon, "Risk threshold")->capture_default_str();
  app->add_flag("--no-figures", no_figures, "Skip the matplotlib figures");
  commands().push_back({app, [] {
    const auto t0 = std::chrono::steady_clock::now();
    o.seed = globals().seed;
    o.threads = globals().threads;
    const ExperimentResult r = RunExperiment(o, [](const std::string& s) { Note("reproduce: " + s); });
    namespace fs = std::filesystem;
    io::MakeDirs(out + "/world");
    io::WriteMap(r.village.map, out + "/world/village");
    io::WriteMap(r.village.training, out + "/world/training");
    io::WriteMap(r.observed_training, out + "/world/training_observed");
    io::WritePaths(out + "/world/demos.csv", r.village.training, r.demos);
    io::WriteTextAtomic(out + "/results.json", Results(r, o).dump(1) + "\n");
    double figures_s = 0.0;
    if (!no_figures) {
      Note("reproduce: figures");
      const auto tf = std::chrono::steady_clock::now();
      const std::string cmd = std::string(RABRL_PYTHON) + " " + RABRL_SOURCE_DIR +
                              "/scripts/figures.py '" + out + "'";
      if (std::system(cmd.c_str()) != 0) throw Error("figures: '" + cmd + "' failed");
      figures_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - tf).count();
    }
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::string report = Report(r, o, figures_s, total);
    io::WriteTextAtomic(out + "/report.md", report);
    std::printf("%s", report.c_str());
    Note("wrote " + out + "/report.md, results.json and figures");
    return 0;
  }});
}

}  // namespace rabrl::cli
