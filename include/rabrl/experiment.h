#pragma once
// The paper's experiment (Sec. IV) on the generated village: a simulated demonstrator drives
// in the training area, three models learn (RABRL uniform, RABRL Dirichlet, MaxEnt IRL), and each
// (scenario, model) is planned `runs` times on an imperfectly mapped copy of the world.
// Core only: it returns numbers; `rabrl reproduce` writes the report, files and figures.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "rabrl/maxent_irl.h"
#include "rabrl/posterior.h"
#include "rabrl/statistics.h"
#include "rabrl/village.h"

namespace rabrl {

struct ExperimentOptions {
  VillageOptions village;
  int runs = 5;
  std::vector<double> values = {-2, -1, 0, 1};  // W
  double beta = 0.3;
  double epsilon = 0.01;
  std::vector<double> alpha = {2.0, 1.2, 4.0};  // Dirichlet: grass, mud, asphalt (prefers asphalt)
  // The simulated human's "true" weights (grass, mud, asphalt): asphalt over grass.
  std::vector<double> demonstrator_weights = {-1.0, -2.0, 1.0};
  double wobble_m = 0.35;        // lateral wobble of the driven path (std. dev., metres)
  double label_noise = 0.02;     // fraction of training cells mislabelled (grass <-> asphalt)
  double boundary_flip = 0.15;   // imperfect mapping of the test world
  int blobs = 40;
  double base_cost = 2.0;
  int maxent_iterations = 60;
  int threads = 0;
  std::uint64_t seed = 1;
  std::string danger = "mud";
  bool Validate(std::string* error) const;
};

struct LearnedModel {
  std::string name;  // "(i) RABRL w/ Uniform", ...
  std::string key;   // "rabrl_uniform", "rabrl_dirichlet", "maxent"
  std::vector<double> weights;
  bool bayesian = false;
  Posterior posterior;        // bayesian models
  MaxEntIrlSummary maxent;    // the baseline
  double seconds = 0.0;
};

struct RunResult {
  std::string scenario, model;
  int run = 0;
  double risk = 0.0, length = 0.0;
  std::vector<int> path;
};

struct Comparison {
  std::string scenario, model, metric;  // model vs maxent on metric "risk" or "length"
  WelchResult test;
};

struct ExperimentResult {
  Village village;
  FeatureMap observed_training;  // what the learner saw (label noise)
  std::vector<Demonstration> demos;
  std::vector<LearnedModel> models;
  std::vector<RunResult> runs;
  std::vector<Comparison> comparisons;
  double seconds_world = 0, seconds_demos = 0, seconds_likelihood = 0, seconds_planning = 0;
  // Mean of a metric over runs of (scenario, model).
  double Mean(const std::string& scenario, const std::string& model, bool risk) const;
};

ExperimentResult RunExperiment(const ExperimentOptions& options,
                               const std::function<void(const std::string&)>& stage = {});

}  // namespace rabrl
