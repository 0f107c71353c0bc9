#include <cmath>
#include <cstdio>
#include <optional>

#include "cli_common.h"
#include "rabrl/cvar_planner.h"
#include "rabrl/error.h"
#include "rabrl/io.h"
#include "rabrl/lattice_planner.h"
#include "rabrl/planner.h"
#include "rabrl/risk.h"

namespace rabrl::cli {
namespace {

// "x,y" or "x,y,yaw" (metres, radians); yaw NaN when absent.
LatticePose ParsePose(const std::string& spec, const std::string& option) {
  const auto v = io::ParseNumberList(spec, option);
  if (v.size() != 2 && v.size() != 3)
    throw Error(option + " must be x,y or x,y,yaw (metres, radians), got '" + spec + "'");
  return {v[0], v[1], v.size() == 3 ? v[2] : std::nan("")};
}

// Whether --planner plans these ends on the lattice: `auto` does when either has a yaw.
bool UsesLattice(const std::string& planner, const LatticePose& start, const LatticePose& goal) {
  return planner == "lattice" ||
         (planner == "auto" && (!std::isnan(start.yaw) || !std::isnan(goal.yaw)));
}

// The cell under a pose (the grid planner ignores a yaw); an Error naming `what` off the map.
Cell PoseCell(const FeatureMap& map, const LatticePose& p, const std::string& what) {
  const auto c = map.world_to_cell(p.x, p.y);
  if (!c) throw Error(what + " is outside the map");
  return *c;
}

struct LatticeFlags {
  std::string primitives;
  double turning_radius = 0.0;
  int headings = 16;
  LatticePlannerOptions options;
};

void AddLatticeOptions(CLI::App* app, LatticeFlags* f) {
  app->add_option("--primitives", f->primitives,
                  "Lattice: motion primitives (nav2 Smac JSON or SBPL .mprim); default: generated "
                  "for the map's resolution");
  app->add_option("--turning-radius", f->turning_radius,
                  "Lattice without --primitives: minimum turning radius in metres (default 4 "
                  "cells)");
  app->add_option("--headings", f->headings, "Lattice without --primitives: number of headings")
      ->capture_default_str();
  auto& o = f->options;
  app->add_option("--robot-radius", o.robot_radius,
                  "Lattice: circular footprint radius in metres (obstacle inflation)")
      ->capture_default_str();
  app->add_option("--turn-penalty", o.turn_penalty, "Lattice: cost factor of a turn (>= 1)")
      ->capture_default_str();
  app->add_option("--reverse-penalty", o.reverse_penalty,
                  "Lattice: cost factor of driving backwards (>= 1)")
      ->capture_default_str();
  app->add_option("--change-penalty", o.change_penalty,
                  "Lattice: cost factor of a turn opposite to the last (>= 1)")
      ->capture_default_str();
  app->add_flag("--reverse", o.allow_reverse, "Lattice: the primitives may be driven backwards");
  app->add_option("--goal-tolerance", o.goal_tolerance, "Lattice: goal position tolerance, metres")
      ->capture_default_str();
  app->add_option("--yaw-tolerance", o.yaw_tolerance, "Lattice: goal heading tolerance, radians")
      ->capture_default_str();
  app->add_option("--heuristic-weight", o.heuristic_weight,
                  "Lattice: weighted A*; the path costs at most this times the cheapest (1: the "
                  "cheapest)")
      ->capture_default_str();
}

MotionPrimitiveSet LatticePrimitives(const LatticeFlags& f, double resolution) {
  if (!f.primitives.empty()) return io::ReadPrimitives(f.primitives);
  PrimitiveGeneratorOptions g;
  g.resolution = resolution;
  g.turning_radius = f.turning_radius > 0 ? f.turning_radius : 4.0 * resolution;
  g.num_headings = f.headings;
  return GeneratePrimitives(g);
}

void PrintFractions(const FeatureMap& map, const std::vector<int>& cells) {
  std::printf("fraction:");
  for (const auto& name : TerrainNames(map))
    std::printf(" %s=%.4f", name.c_str(), ClassFraction(map, cells, name));
  std::printf("  # share of the path's cells on each class\n");
}

// plan --pairs: every pair on one costmap; a pair that fails gets its error in `status` and the
// batch goes on.
int PlanPairs(const FeatureMap& map, const Costmap& cm, const std::string& pairs_path,
              const std::string& results, const std::string& paths_out, const std::string& planner,
              const LatticeFlags& lattice) {
  if (results.empty()) throw Error("--pairs needs --results (the results CSV)");
  const auto pairs = io::ReadPlanPairs(pairs_path);
  std::vector<std::string> header{"name", "status", "planner",   "length_m",
                                  "cost", "cells",  "expansions"};
  const auto names = TerrainNames(map);
  for (const auto& n : names) header.push_back(std::string("fraction_").append(n));
  std::vector<std::vector<std::string>> rows;
  std::vector<Demonstration> grid_paths;
  std::vector<std::pair<std::string, std::vector<LatticePose>>> pose_paths;
  std::optional<LatticePlanner> lp;
  std::optional<AStarPlanner> grid;
  auto num = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.6f", v);
    return std::string(b);
  };
  int ok = 0;
  for (const io::PlanPair& p : pairs) {
    const bool use_lattice = UsesLattice(planner, p.start, p.goal);
    std::vector<std::string> row{p.name, "ok", use_lattice ? "lattice" : "grid"};
    try {
      std::vector<int> cells;
      if (use_lattice) {
        if (!lp) lp.emplace(cm, LatticePrimitives(lattice, map.resolution()), lattice.options);
        const LatticePlanResult r = lp->Plan(p.start, p.goal);
        cells = r.cells;
        row.insert(row.end(), {num(r.length), num(r.cost), std::to_string(r.cells.size()),
                               std::to_string(r.expansions)});
        pose_paths.push_back({p.name, r.poses});
      } else {
        if (!grid) grid.emplace(cm);
        const Cell s = PoseCell(map, p.start, "start"), g = PoseCell(map, p.goal, "goal");
        if (s == g) throw Error("start and goal are the same cell");
        const PlanResult r = grid->Plan(s, g);
        cells = r.cells;
        row.insert(row.end(), {num(r.length), num(PathCost(cm, r.cells)),
                               std::to_string(r.cells.size()), std::to_string(r.expansions)});
        grid_paths.push_back({p.name, r.cells});
      }
      for (const auto& n : names) row.push_back(num(ClassFraction(map, cells, n)));
      ++ok;
    } catch (const Error& e) {
      row[1] = e.what();
      row.resize(header.size());
    }
    rows.push_back(row);
  }
  io::OutputBatch batch;
  io::WriteCsvTable(results, header, rows);
  if (!paths_out.empty()) {
    if (!pose_paths.empty() && !grid_paths.empty())
      throw Error("--out: a batch with both grid and lattice pairs (give --planner)");
    if (!pose_paths.empty()) io::WritePosePaths(paths_out, pose_paths);
    if (!grid_paths.empty()) io::WritePaths(paths_out, map, grid_paths);
  }
  batch.Commit();
  std::printf("pairs: %zu\nplanned: %d\nfailed: %zu  # their status column says why\n",
              pairs.size(), ok, pairs.size() - static_cast<std::size_t>(ok));
  std::printf("results: %s\n", results.c_str());
  return 0;
}

}  // namespace

void AddPlan(CLI::App& root) {
  auto* app = root.add_subcommand(
      "plan", "Plan a path on a costmap: 8-connected A* or a kinematic state lattice");
  static std::string map_path, weights, costmap, model, start, goal, out,
      name = "plan", uncertain = "lowest", risk = "rabrl", planner = "auto";
  static LatticeFlags lattice;
  static double base = 2.0, footprint = 0.0;
  app->add_option("--map", map_path, "Map file")->required();
  auto* w = app->add_option("--weights", weights, "Weights name=value,...");
  auto* c =
      app->add_option("--costmap", costmap, "Costmap .npy or .yaml written by `rabrl costmap`")
          ->excludes(w);
  app->add_option("--model", model, "model.json from `rabrl learn`")->excludes(w)->excludes(c);
  AddModelCostOptions(app, &uncertain, &risk, &footprint);
  static CLI::Option* base_opt;
  base_opt = app->add_option("--base-cost", base, "Base cost")->check(CLI::PositiveNumber);
  auto* start_opt =
      app->add_option("--start", start, "Start x,y or x,y,yaw (world metres, radians)");
  app->add_option("--goal", goal, "Goal x,y or x,y,yaw (world metres, radians)");
  static std::string pairs, results;
  app->add_option("--pairs", pairs,
                  "A batch: CSV of start_x,start_y,goal_x,goal_y[,name,start_yaw,goal_yaw]; one "
                  "map and costmap for all")
      ->excludes(start_opt);
  app->add_option("--results", results, "With --pairs: the results CSV, one row per pair");
  app->add_option("--planner", planner,
                  "grid (8-connected A*) or lattice (x, y, heading); auto: lattice when --start "
                  "or --goal has a yaw")
      ->check(CLI::IsMember({"auto", "grid", "lattice"}))
      ->capture_default_str();
  AddLatticeOptions(app, &lattice);
  app->add_option("--out", out, "Path CSV to write");
  app->add_option("--name", name, "The path's name in the CSV")->capture_default_str();
  static int cvar_iterations = 50;
  app->add_option("--cvar-iterations", cvar_iterations,
                  "With --risk path-cvar:A: rounds of the path-CVaR search (one A* each)")
      ->capture_default_str();
  commands().push_back(
      {app, [] {
         const FeatureMap map = io::ReadMap(map_path);
         if (risk.rfind("path-cvar:", 0) == 0) {
           if (!pairs.empty()) throw Error("--risk path-cvar:A plans one pair (--start, --goal)");
           // The path of least CVaR_A of its cost under the posterior, with the bounds that
           // certify it (cvar_planner.h).
           if (model.empty()) throw Error("--risk path-cvar:A needs --model");
           if (planner == "lattice") throw Error("--risk path-cvar:A plans on the grid only");
           if (footprint > 0)
             throw Error(
                 "--footprint-radius does not apply to --risk path-cvar:A (it costs paths, "
                 "not cells)");
           CvarPlanOptions po;
           po.alpha = io::ParseNumber(risk.substr(10), "--risk path-cvar:A");
           po.iterations = cvar_iterations;
           std::vector<std::vector<double>> vectors;
           std::vector<double> posterior;
           PosteriorForMap(model, map, &vectors, &posterior);
           const double b = base_opt->count() > 0 ? base : io::ReadModelWeights(model).base_cost;
           const LatticePose sp = ParsePose(start, "--start"), gp = ParsePose(goal, "--goal");
           const CvarPlanResult r =
               PlanMinCvar(map, vectors, posterior, b, PoseCell(map, sp, "--start " + start),
                           PoseCell(map, gp, "--goal " + goal), po);
           if (!out.empty()) io::WritePaths(out, map, {Demonstration{name, r.cells}});
           std::printf("planner: path-cvar\nlength_m: %.6f\n", PathLength(map, r.cells));
           std::printf("cvar: %.6f  # CVaR_%g of C(xi) under the posterior (costmap units)\n",
                       r.cvar, po.alpha);
           std::printf("mean: %.6f  # E[C(xi)] under the posterior\n", r.mean);
           std::printf("lower_bound: %.6f  # no path (nor randomised path) has a lower CVaR\n",
                       r.lower_bound);
           std::printf("gap: %.6g  # (cvar - lower_bound) / cvar\n",
                       (r.cvar - r.lower_bound) / r.cvar);
           std::printf("randomised_cvar: %.6f  # best mixture of the paths found\n", r.mixed_cvar);
           std::printf("iterations: %d\ndistinct_paths: %d\ncells: %zu\n", r.iterations,
                       r.distinct_paths, r.cells.size());
           PrintFractions(map, r.cells);
           return 0;
         }
         Costmap cm;
         if (!costmap.empty()) {
           cm = io::ReadCostmap(costmap);
           if (cm.width != map.width() || cm.height != map.height())
             throw Error(costmap + ": costmap size differs from the map's");
           cm.resolution = map.resolution();
           cm.origin = map.origin();
         } else if (!CostmapFromOptions(map, weights, model, base, base_opt->count() > 0, &cm,
                                        uncertain, risk)) {
           cm = UniformCostmap(map);
         }
         if (footprint > 0) cm = FootprintCostmap(cm, footprint);
         if (!pairs.empty()) return PlanPairs(map, cm, pairs, results, out, planner, lattice);
         if (start.empty() || goal.empty())
           throw Error("plan needs --start and --goal, or --pairs");
         const LatticePose sp = ParsePose(start, "--start"), gp = ParsePose(goal, "--goal");
         if (UsesLattice(planner, sp, gp)) {
           LatticePlanner lp(cm, LatticePrimitives(lattice, map.resolution()), lattice.options);
           const LatticePlanResult plan = lp.Plan(sp, gp);
           if (!out.empty()) io::WritePosePath(out, name, plan.poses);
           std::printf("planner: lattice\nlength_m: %.6f  # along the primitives\n", plan.length);
           std::printf(
               "cost: %.6f  # C(xi): integral of the cost along the path in cell lengths, times "
               "the penalties (costmap units; nats for a demonstrator at tau = 1)\n",
               plan.cost);
           std::printf("primitives: %zu\nposes: %zu\ncells: %zu  # cells the path crosses\n",
                       plan.steps.size(), plan.poses.size(), plan.cells.size());
           std::printf("expansions: %ld  # search states closed\n", plan.expansions);
           PrintFractions(map, plan.cells);
           return 0;
         }
         const Cell s = PoseCell(map, sp, "--start " + start),
                    g = PoseCell(map, gp, "--goal " + goal);
         // A path file holds at least two cells (evaluate and learn read it back).
         if (s == g)
           throw Error("--start and --goal are the same cell " + CellName(map, s) +
                       ": nothing to plan");
         const PlanResult plan = PlanPath(cm, s, g);
         if (!out.empty()) {
           io::WritePaths(out, map, {Demonstration{name, plan.cells}});
         }
         // YAML: one figure per key, its unit in the key or a comment.
         std::printf("length_m: %.6f\n", plan.length);
         std::printf(
             "cost: %.6f  # C(xi): sum over moves of length in cells x the entered cell's cost "
             "(costmap units; nats for a demonstrator at tau = 1)\n",
             PathCost(cm, plan.cells));
         std::printf("cells: %zu\nexpansions: %ld  # search nodes closed\n", plan.cells.size(),
                     plan.expansions);
         PrintFractions(map, plan.cells);
         return 0;
       }});
}

}  // namespace rabrl::cli
