#include "rabrl/experiment.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>

#include "rabrl/cost_distribution.h"
#include "rabrl/costmap.h"
#include "rabrl/error.h"
#include "rabrl/planner.h"
#include "rabrl/random.h"
#include "rabrl/risk.h"

namespace rabrl {
namespace {

double Since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The simulated human: the best path under the demonstrator's weights, driven with a smooth
// lateral wobble (an AR(1) offset), rasterized like a recorded demonstration.
Demonstration Drive(const FeatureMap& map, const std::vector<double>& w, double base, Cell s,
                    Cell g, double wobble, Rng& rng, const std::string& name) {
  const PlanResult plan = PlanPath(MakeCostmap(map, w, base), s, g);
  for (double scale : {1.0, 0.5, 0.0}) {
    std::vector<Pose> poses;
    double ox = 0, oy = 0;
    for (std::size_t k = 0; k < plan.cells.size(); ++k) {
      ox = 0.8 * ox + 0.6 * wobble * scale * rng.normal();
      oy = 0.8 * oy + 0.6 * wobble * scale * rng.normal();
      auto xy = map.cell_to_world(map.cell(plan.cells[k]));
      if (k > 0 && k + 1 < plan.cells.size()) {
        const auto c = map.world_to_cell(xy[0] + ox, xy[1] + oy);
        if (c && !map.is_obstacle(map.index(*c))) {
          xy[0] += ox;
          xy[1] += oy;
        }
      }
      poses.push_back({xy[0], xy[1], name + " pose " + std::to_string(k)});
    }
    try {
      return MakeDemonstration(map, poses, name);
    } catch (const Error&) {
      // the wobble pushed a gap through an obstacle corner: drive steadier
    }
  }
  return Demonstration{name, plan.cells};
}

}  // namespace

bool ExperimentOptions::Validate(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (world != "village" && world != "gridworld") return fail("world must be village or gridworld");
  if (world == "village" && !village.Validate(error)) return false;
  if (runs < 2) return fail("runs must be >= 2 (the t-tests need two per sample)");
  if (!(beta >= 0 && beta <= 1) || !(epsilon >= 0 && epsilon <= 1))
    return fail("beta, epsilon in [0, 1]");
  if (!(label_noise >= 0 && label_noise < 0.5)) return fail("label_noise in [0, 0.5)");
  if (planner != "grid" && planner != "lattice") return fail("planner must be grid or lattice");
  if (!(cvar_level >= 0 && cvar_level < 1)) return fail("the CVaR level must be in [0, 1)");
  for (double a : frontier_levels)
    if (!(a >= 0 && a < 1)) return fail("the frontier's CVaR levels must be in [0, 1)");
  if (!(footprint_radius >= 0 || footprint_radius == -1.0) || !std::isfinite(footprint_radius))
    return fail("the footprint radius must be a non-negative number of metres (-1: the world's)");
  if (!(lattice_turning_radius >= 0) || !std::isfinite(lattice_turning_radius))
    return fail("the lattice turning radius must be a non-negative number of metres");
  return true;
}

double ExperimentResult::Mean(const std::string& scenario, const std::string& model,
                              bool risk) const {
  double s = 0;
  int n = 0;
  for (const auto* list : {&runs, &variant_runs})
    for (const auto& r : *list)
      if (r.scenario == scenario && r.model == model && std::isfinite(r.risk)) {
        s += risk ? r.risk : r.length;
        ++n;
      }
  return n ? s / n : NAN;
}

Findings ExperimentResult::FindPattern() const {
  Findings f;
  const int k = world.training.feature_index(world.danger);
  auto highest = [&](const Posterior& p) {
    for (const auto& u : p.uncertainty)
      if (u.entropy > p.uncertainty[k].entropy) return false;
    return true;
  };
  f.danger_highest_entropy = highest(models[0].posterior) && highest(models[1].posterior);
  f.uniform_danger_lowest = true;
  for (double w : models[0].weights) f.uniform_danger_lowest &= models[0].weights[k] <= w;
  f.maxent_danger_at_initial = models[2].weights[k] == 0.0;
  f.risk_at_most_maxent = true;
  for (const auto& s : world.scenarios) {
    bool zero = true;
    for (int m = 0; m < 2; ++m) {
      f.risk_at_most_maxent &= Mean(s.name, models[m].key, true) <= Mean(s.name, "maxent", true);
      zero &= Mean(s.name, models[m].key, true) == 0.0;
    }
    f.zero_risk_scenarios += zero;
  }
  return f;
}

ExperimentResult RunExperiment(const ExperimentOptions& o,
                               const std::function<void(const std::string&)>& stage) {
  std::string err;
  if (!o.Validate(&err)) throw Error("experiment: " + err);
  auto say = [&](const std::string& s) {
    if (stage) stage(s);
  };
  ExperimentResult res;
  auto t0 = std::chrono::steady_clock::now();
  say("world");
  if (o.world == "village") {
    VillageOptions vo = o.village;
    vo.seed = o.seed;
    res.world = MakeVillage(vo);
  } else {
    res.world = MakeGridworld(o.seed);
  }
  res.seconds_world = Since(t0);
  res.options = o;
  ExperimentOptions& opt = res.options;
  const int D = res.world.training.num_features();
  if (opt.alpha.empty()) opt.alpha = res.world.default_alpha;
  if (opt.demonstrator_weights.empty())
    opt.demonstrator_weights = res.world.default_demonstrator_weights;
  if (static_cast<int>(opt.alpha.size()) != D ||
      static_cast<int>(opt.demonstrator_weights.size()) != D)
    throw Error("experiment: alpha and demonstrator weights need one value per feature of the " +
                res.world.name + " (" + std::to_string(D) + ")");
  if (opt.blobs < 0) opt.blobs = res.world.map.num_cells() / 4000;

  // Demonstrations on the true training area, perceived through a noisy labelling.
  t0 = std::chrono::steady_clock::now();
  say("demonstrations");
  Rng rng(o.seed * 7919 + 1);
  const FeatureMap& train = res.world.training;
  int k = 0;
  for (const auto& [s, g] : res.world.demo_endpoints)
    res.demos.push_back(Drive(train, opt.demonstrator_weights, o.base_cost, s, g, o.wobble_m, rng,
                              "demo" + std::to_string(++k)));
  res.observed_training = train;
  // Mislabel among the terrain classes the training map has (never into the danger class).
  std::vector<int> present;
  {
    std::vector<long> count(train.classes().size(), 0);
    for (int i = 0; i < train.num_cells(); ++i) ++count[train.label(i)];
    for (std::size_t c = 0; c < count.size(); ++c)
      if (count[c] > 0 && !train.classes()[c].obstacle) present.push_back(static_cast<int>(c));
  }
  for (int i = 0; i < train.num_cells(); ++i) {
    const double u = rng.uniform();
    const int l = train.label(i);
    if (u >= o.label_noise || present.size() < 2 ||
        std::find(present.begin(), present.end(), l) == present.end())
      continue;
    std::vector<int> others;
    for (int c : present)
      if (c != l) others.push_back(c);
    res.observed_training.set_label(
        i, others.size() == 1 ? others[0] : others[rng.below(others.size())]);
  }
  res.seconds_demos = Since(t0);

  // Learning. Both RABRL models share one likelihood evaluation (same W, beta, demos).
  SolverOptions so;
  so.base_cost = o.base_cost;
  const RobotModel model(res.observed_training, so);
  t0 = std::chrono::steady_clock::now();
  PosteriorOptions po;
  po.values = o.values;
  po.beta = o.beta;
  po.epsilon = o.epsilon;
  po.threads = o.threads;
  po.gauge = o.gauge;
  po.rationality = o.rationality;
  const RewardSpace space = MakeRewardSpace(res.observed_training, po);
  say("likelihood of " + std::to_string(space.size()) + " reward vectors");
  std::optional<UnseenSum> unseen_uniform, unseen_dirichlet;
  if (space.sums_unseen()) {
    unseen_uniform.emplace(space, PriorKind::kUniform);
    unseen_dirichlet.emplace(space, PriorKind::kDirichlet, opt.alpha);
  }
  const std::vector<std::vector<double>> priors = {
      LogPrior(space, PriorKind::kUniform), LogPrior(space, PriorKind::kDirichlet, opt.alpha)};
  std::vector<const UnseenSum*> sums;
  if (space.sums_unseen()) sums = {&*unseen_uniform, &*unseen_dirichlet};
  const LikelihoodTable table =
      ComputeLikelihoodTable(model, space, res.demos, po, priors, {}, sums);
  res.seconds_likelihood = Since(t0);
  for (int which = 0; which < 2; ++which) {
    const auto t1 = std::chrono::steady_clock::now();
    LearnedModel m;
    m.bayesian = true;
    m.name = which == 0 ? "(i) RABRL w/ Uniform" : "(ii) RABRL w/ Dirichlet";
    m.key = which == 0 ? "rabrl_uniform" : "rabrl_dirichlet";
    const auto& unseen = which == 0 ? unseen_uniform : unseen_dirichlet;
    m.posterior =
        PosteriorFromTable(space, priors[which], table, o.epsilon, unseen ? &*unseen : nullptr);
    m.weights = m.posterior.selected;
    m.seconds = res.seconds_likelihood + Since(t1);
    res.models.push_back(m);
  }
  {
    say("MaxEnt IRL");
    const auto t1 = std::chrono::steady_clock::now();
    LearnedModel m;
    m.name = "(iii) Maximum Entropy IRL";
    m.key = "maxent";
    MaxEntIrlOptions mo;
    mo.max_iterations = o.maxent_iterations;
    mo.threads = o.threads;
    mo.learn_tau = !o.rationality.fixed();
    mo.tau_min = o.rationality.tau_min;
    mo.tau_max = o.rationality.tau_max;
    mo.initial_tau = o.rationality.tau_min;
    const auto fit = FitMaxEntIrl(model, res.demos, mo);
    m.weights = fit.weights;
    m.tau = fit.tau;
    m.maxent = fit.summary;
    m.seconds = Since(t1);
    res.models.push_back(m);
  }

  // Runs: every (scenario, model) on `runs` imperfect maps; risk and length on the true map.
  t0 = std::chrono::steady_clock::now();
  say("planning");
  MotionPrimitiveSet primitives;
  if (o.planner == "lattice") {
    PrimitiveGeneratorOptions g;
    g.resolution = res.world.map.resolution();
    g.turning_radius = o.lattice_turning_radius > 0 ? o.lattice_turning_radius : 4 * g.resolution;
    primitives = GeneratePrimitives(g);
  }
  const FeatureMap& truth = res.world.map;
  // Every scenario planned on one costmap; risk and length on the true map. With allow_fail a
  // scenario without a path gets NaN (a variant's lethal terrain may close every way).
  auto plan_scenarios = [&](const Costmap& model_costs, const std::string& key, int run,
                            bool allow_fail, std::vector<RunResult>* out) {
    const Costmap cm = FootprintCostmap(model_costs, o.FootprintRadius());
    std::optional<LatticePlanner> lattice;
    std::optional<AStarPlanner> grid;
    if (o.planner == "lattice")
      lattice.emplace(cm, primitives);
    else
      grid.emplace(cm);
    auto pose = [&](Cell c) {
      const auto xy = truth.cell_to_world(c);
      return LatticePose{xy[0], xy[1]};  // heading free
    };
    for (const auto& sc : res.world.scenarios) {
      try {
        if (lattice) {
          const LatticePlanResult p = lattice->Plan(pose(sc.start), pose(sc.goal));
          out->push_back(
              {sc.name, key, run, Risk(truth, p.cells, res.world.danger), p.length, p.cells});
        } else {
          const PlanResult p = grid->Plan(sc.start, sc.goal);
          out->push_back({sc.name, key, run, Risk(truth, p.cells, res.world.danger),
                          PathLength(truth, p.cells), p.cells});
        }
      } catch (const Error&) {
        if (!allow_fail) throw;
        out->push_back({sc.name, key, run, NAN, NAN, {}});
      }
    }
  };
  // The variants need each model's whole posterior table over the map's features.
  std::vector<const LearnedModel*> with_table;
  if (o.variants)
    for (const auto& m : res.models)
      if (m.bayesian && !m.posterior.vectors.empty() &&
          static_cast<int>(m.posterior.vectors[0].size()) == truth.num_features())
        with_table.push_back(&m);
  char level[32];
  std::snprintf(level, sizeof level, "%g", o.cvar_level);
  for (const LearnedModel* m : with_table) {
    res.variants.push_back({m->key + "_cvar", m->name + ", CVaR " + level, m->key});
    res.variants.push_back({m->key + "_lethal", m->name + ", uncertain terrain lethal", m->key});
  }
  // The imperfectly mapped copies, once: the runs, the variants and the frontier plan on them.
  std::vector<FeatureMap> observed_maps;
  for (int run = 0; run < o.runs; ++run)
    observed_maps.push_back(PerturbMap(truth, o.seed * 100003 + run, o.boundary_flip, opt.blobs));
  for (int run = 0; run < o.runs; ++run) {
    const FeatureMap& observed = observed_maps[run];
    for (const auto& m : res.models) {
      const Costmap cm = MakeCostmap(observed, m.weights, o.base_cost);
      const auto tp = std::chrono::steady_clock::now();
      plan_scenarios(cm, m.key, run, false, &res.runs);
      res.seconds_paper_plans += Since(tp);
      if (std::find(with_table.begin(), with_table.end(), &m) == with_table.end()) continue;
      const Posterior& post = m.posterior;
      RiskSpec cvar{RiskMeasure::kCVaR, o.cvar_level};
      plan_scenarios(
          PosteriorRiskCostmap(observed, post.vectors, post.posterior, cvar, o.base_cost),
          m.key + "_cvar", run, true, &res.variant_runs);
      std::vector<bool> uncertain(observed.num_features());
      for (int f = 0; f < observed.num_features(); ++f)
        uncertain[f] = post.uncertainty[f].rule == "lowest";
      Costmap lethal = cm;
      try {
        ApplyUncertainPolicy(observed, uncertain, {UncertainTerrain::kLethal, 1.0}, &lethal);
        plan_scenarios(lethal, m.key + "_lethal", run, true, &res.variant_runs);
      } catch (const Error&) {  // no free cell left
        for (const auto& sc : res.world.scenarios)
          res.variant_runs.push_back({sc.name, m.key + "_lethal", run, NAN, NAN, {}});
      }
    }
  }
  // The frontier: the uniform model over CVaR levels, every scenario and run.
  for (const LearnedModel* m : with_table) {
    if (m->key != "rabrl_uniform") continue;
    for (double a : o.frontier_levels) {
      std::vector<RunResult> runs;
      for (int run = 0; run < o.runs; ++run) {
        RiskSpec cvar{RiskMeasure::kCVaR, a};
        plan_scenarios(PosteriorRiskCostmap(observed_maps[run], m->posterior.vectors,
                                            m->posterior.posterior, cvar, o.base_cost),
                       "frontier", run, true, &runs);
      }
      FrontierPoint f{a, 0.0, 0.0, 0};
      int n = 0;
      for (const auto& r : runs) {
        if (!std::isfinite(r.risk)) {
          ++f.unreachable;
          continue;
        }
        f.risk += r.risk;
        f.length += r.length;
        ++n;
      }
      f.risk = n ? f.risk / n : NAN;
      f.length = n ? f.length / n : NAN;
      res.frontier.push_back(f);
    }
  }
  res.seconds_planning = Since(t0);
  for (const auto& sc : res.world.scenarios)
    for (const auto& m : res.models) {
      if (m.key == "maxent") continue;
      for (bool risk : {true, false}) {
        std::vector<double> a, b;
        for (const auto& r : res.runs)
          if (r.scenario == sc.name) {
            if (r.model == m.key) a.push_back(risk ? r.risk : r.length);
            if (r.model == "maxent") b.push_back(risk ? r.risk : r.length);
          }
        res.comparisons.push_back({sc.name, m.key, risk ? "risk" : "length", WelchTTest(a, b)});
      }
    }
  return res;
}

}  // namespace rabrl
