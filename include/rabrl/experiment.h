#pragma once
// The paper's experiment (Sec. IV) on the generated village: a simulated demonstrator drives
// in the training area, three models learn (RABRL uniform, RABRL Dirichlet, MaxEnt IRL), and each
// (scenario, model) is planned `runs` times on an imperfectly mapped copy of the world.
// Core only: it returns numbers; `rabrl reproduce` writes the report, files and figures.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "rabrl/lattice_planner.h"
#include "rabrl/maxent_irl.h"
#include "rabrl/posterior.h"
#include "rabrl/statistics.h"
#include "rabrl/village.h"

namespace rabrl {

struct ExperimentOptions {
  std::string world = "village";  // or "gridworld" (the paper's Fig. 1)
  VillageOptions village;
  int runs = 5;
  std::vector<double> values = {-2, -1, 0, 1};  // W
  double beta = 0.3;
  double epsilon = 0.01;
  // Dirichlet alpha and the simulated human's "true" weights, one per feature; empty = the
  // world's defaults (village: alpha (grass 2, mud 1.2, asphalt 4), weights (-1, -2, 1)).
  std::vector<double> alpha;
  std::vector<double> demonstrator_weights;
  double wobble_m = 0.35;       // lateral wobble of the driven path (std. dev., metres)
  double label_noise = 0.02;    // fraction of training cells given another terrain class
  double boundary_flip = 0.15;  // imperfect mapping of the test world
  int blobs = -1;  // random blobs per perturbed map; -1 = one per 4000 cells (40 on the village)
  double base_cost = 2.0;
  // The demonstrator's rationality (rationality.h) for RABRL and MaxEnt IRL alike, and the
  // gauge of the reward space (reward_space.h; unset: seen-max on the label maps used here).
  RationalityOptions rationality;
  std::optional<Gauge> gauge;
  int maxent_iterations = 60;
  // The planner of the runs: "grid" (8-connected A*) or "lattice" (the paper's setup: the
  // generated 16-heading primitives of turning radius lattice_turning_radius metres, 0 = 4
  // cells; start and goal headings free). docs/planning.md.
  std::string planner = "grid";
  double lattice_turning_radius = 0.0;
  // Every model's costmap is planned as the cost under a circular footprint of this radius in
  // metres (FootprintCostmap: the worst terrain under the robot, as SBPL's lattice costs its
  // footprint); 1.0 is the circumscribed radius of the paper's Clearpath Warthog (1.52 m x
  // 1.38 m), the village's default; the gridworld of Fig. 1 has a point agent (0). -1: the
  // world's default. Risk is measured at the path's cells, on the true map.
  double footprint_radius = -1.0;
  double FootprintRadius() const {
    return footprint_radius >= 0 ? footprint_radius : world == "gridworld" ? 0.0 : 1.0;
  }
  // Beyond the paper: each RABRL model also planned with its CVaR costmap at cvar_level
  // (cost_distribution.h) and with its uncertain terrain lethal (costmap.h), and the uniform
  // model's risk-length frontier over frontier_levels of CVaR (0 = the posterior mean cost).
  bool variants = true;
  double cvar_level = 0.9;
  std::vector<double> frontier_levels = {0.0, 0.5, 0.8, 0.9, 0.95, 0.99};
  int threads = 0;
  std::uint64_t seed = 1;
  bool Validate(std::string* error) const;
};

struct LearnedModel {
  std::string name;  // "(i) RABRL w/ Uniform", ...
  std::string key;   // "rabrl_uniform", "rabrl_dirichlet", "maxent"
  std::vector<double> weights;
  double tau = 1.0;  // MaxEnt IRL's fitted tau (RABRL: see posterior.tau)
  bool bayesian = false;
  Posterior posterior;      // bayesian models
  MaxEntIrlSummary maxent;  // the baseline
  double seconds = 0.0;
};

struct RunResult {
  std::string scenario, model;
  int run = 0;
  double risk = 0.0, length = 0.0;  // length: metres driven (lattice) or of the cell path
  std::vector<int> path;            // the cells the path crosses
};

// A costmap variant of a RABRL model (beyond the paper): rows after the paper's in Tables III-IV.
struct Variant {
  std::string key;    // "rabrl_uniform_cvar", "rabrl_uniform_lethal", ...
  std::string name;   // "(i) RABRL w/ Uniform, CVaR 0.9"
  std::string model;  // the LearnedModel's key
};

// The uniform model's mean risk and length over every scenario and run, planned on its CVaR
// costmap at one level.
struct FrontierPoint {
  double level = 0.0;
  double risk = 0.0, length = 0.0;
  int unreachable = 0;  // plans with no path (not in the means)
};

struct Comparison {
  std::string scenario, model, metric;  // model vs maxent on metric "risk" or "length"
  WelchResult test;
};

// The paper's pattern, as findings (never targets).
struct Findings {
  bool danger_highest_entropy = false;    // in both RABRL models
  bool uniform_danger_lowest = false;     // RABRL uniform gives the danger the lowest weight
  bool maxent_danger_at_initial = false;  // MaxEnt leaves it at exactly w0 = 0
  bool risk_at_most_maxent = false;       // both RABRL models, every scenario
  int zero_risk_scenarios = 0;            // scenarios where both RABRL models have mean risk 0
};

struct ExperimentResult {
  World world;
  ExperimentOptions options;     // as run, world defaults filled in
  FeatureMap observed_training;  // what the learner saw (label noise)
  std::vector<Demonstration> demos;
  std::vector<LearnedModel> models;
  std::vector<RunResult> runs;
  std::vector<Variant> variants;
  // Runs of the variants; risk and length NaN where the variant's costmap leaves no path.
  std::vector<RunResult> variant_runs;
  std::vector<FrontierPoint> frontier;
  std::vector<Comparison> comparisons;
  double seconds_world = 0, seconds_demos = 0, seconds_likelihood = 0, seconds_planning = 0;
  double seconds_paper_plans = 0;  // of seconds_planning: the runs of the paper's models
  // Mean of a metric over runs of (scenario, model or variant key), NaN runs left out.
  double Mean(const std::string& scenario, const std::string& model, bool risk) const;
  Findings FindPattern() const;
};

ExperimentResult RunExperiment(const ExperimentOptions& options,
                               const std::function<void(const std::string&)>& stage = {});

}  // namespace rabrl
