#include <cstdio>
#include <filesystem>
#include <sstream>

#include "cli_common.h"
#include "rabrl/cost_distribution.h"
#include "rabrl/error.h"
#include "rabrl/io.h"
#include "rabrl/risk.h"

namespace rabrl::cli {

void AddEvaluate(CLI::App& root) {
  auto* app = root.add_subcommand(
      "evaluate", "Risk (fraction of path cells on a dangerous class) and length of a path");
  static std::string map_path, path, danger, model, csv;
  app->add_option("--map", map_path, "Map file")->required();
  app->add_option("--path", path, "Path CSV (x,y columns; as written by `rabrl plan`)")->required();
  app->add_option("--danger", danger,
                  "Dangerous classes, comma-separated (default: the uncertain classes of --model)");
  app->add_option("--model", model,
                  "model.json from `rabrl learn`: its uncertain classes (H >= 1 - epsilon) are "
                  "the dangerous ones unless --danger names them");
  app->add_option("--csv", csv,
                  "Also write one results row per path of --path (a batch) to this CSV");
  commands().push_back(
      {app, [] {
         const FeatureMap map = io::ReadMap(map_path);
         std::vector<std::string> classes;
         if (!danger.empty()) {
           std::stringstream ss(danger);
           for (std::string c; std::getline(ss, c, ',');)
             if (!c.empty()) classes.push_back(c);
         } else if (!model.empty()) {
           classes = io::ReadModelWeights(model).uncertain;
           if (classes.empty())
             throw Error(model + ": the model has no uncertain class; name one with --danger");
         } else {
           throw Error("evaluate needs --danger CLASS[,CLASS...] or --model model.json");
         }
         for (const auto& c : classes)
           if ((map.has_labels() ? map.class_index(c) : map.feature_index(c)) < 0)
             throw Error("--danger: the map " + map_path + " has no class '" + c + "'");
         const auto paths = io::ReadPaths(path, map);
         // With --model and its posterior.csv: the distribution of each path's cost.
         std::vector<std::vector<double>> vectors;
         std::vector<double> posterior;
         double base_cost = 2.0;
         if (!model.empty() && std::filesystem::exists(io::DirName(model) + "/posterior.csv")) {
           PosteriorForMap(model, map, &vectors, &posterior);
           base_cost = io::ReadModelWeights(model).base_cost;
         }
         std::vector<std::string> header{"path", "risk"};
         for (const auto& c : classes) header.push_back(std::string("risk_").append(c));
         header.insert(header.end(), {"length_m", "cells"});
         if (!vectors.empty())
           header.insert(header.end(), {"cost_mean", "cost_std", "cost_var_0.9", "cost_cvar_0.9",
                                        "cost_var_0.95", "cost_cvar_0.95"});
         std::vector<std::vector<std::string>> rows;
         auto num = [](double v) {
           char b[32];
           std::snprintf(b, sizeof b, "%.6f", v);
           return std::string(b);
         };
         for (const auto& p : paths) {
           std::vector<std::string> row{p.name};
           // risk: the fraction of the path's cells on any dangerous class (Eq. 16); per class too.
           double total = 0.0;
           for (const auto& c : classes) total += Risk(map, p.cells, c);
           // YAML: one figure per key, its unit in the key or a comment.
           std::printf("path: %s\nrisk: %.6f  # share of the path's cells on a dangerous class\n",
                       p.name.c_str(), total);
           row.push_back(num(total));
           for (const auto& c : classes) {
             std::printf("risk_%s: %.6f  # share on %s\n", c.c_str(), Risk(map, p.cells, c),
                         c.c_str());
             row.push_back(num(Risk(map, p.cells, c)));
           }
           std::printf("length_m: %.6f\ncells: %zu\n", PathLength(map, p.cells), p.cells.size());
           row.insert(row.end(), {num(PathLength(map, p.cells)), std::to_string(p.cells.size())});
           if (!vectors.empty()) {
             // The path's cost C_w(xi) under the posterior: its distribution over the vectors.
             const auto costs = PathCosts(map, vectors, p.cells, base_cost);
             auto measure = [&](const char* spec) {
               RiskSpec r;
               ParseRiskSpec(spec, &r, nullptr);
               return ApplyRisk(r, costs, posterior);
             };
             const double mean = measure("mean");
             const char* unit = "  # C(xi) under the posterior (costmap units)";
             std::printf("cost_mean: %.6f%s\ncost_std: %.6f%s\n", mean, unit,
                         measure("mean-std:1") - mean, unit);
             row.insert(row.end(), {num(mean), num(measure("mean-std:1") - mean)});
             for (const char* level : {"0.9", "0.95"}) {
               const double var = measure((std::string("var:") + level).c_str());
               const double cvar = measure((std::string("cvar:") + level).c_str());
               std::printf("cost_var_%s: %.6f%s\ncost_cvar_%s: %.6f%s\n", level, var, unit, level,
                           cvar, unit);
               row.insert(row.end(), {num(var), num(cvar)});
             }
           }
           rows.push_back(std::move(row));
         }
         if (!csv.empty()) io::WriteCsvTable(csv, header, rows);
         return 0;
       }});
}

}  // namespace rabrl::cli
