// `rabrl plot`: a picture of a map, costmaps or uncertainty maps with paths overlaid, drawn by
// scripts/plot.py (matplotlib) from a spec this command validates and writes.
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "rabrl/error.h"
#include "rabrl/io.h"

namespace rabrl::cli {
namespace {

// The classes of the picture and each cell's class: a label map's own, or for a layered map its
// features (the largest per cell) and one obstacle class.
nlohmann::json MapSpec(const FeatureMap& map) {
  nlohmann::json m;
  m["width"] = map.width();
  m["height"] = map.height();
  m["resolution"] = map.resolution();
  m["origin"] = {map.origin().x, map.origin().y};
  nlohmann::json classes = nlohmann::json::array();
  std::vector<int> labels(map.num_cells());
  if (map.has_labels()) {
    for (const TerrainClass& c : map.classes())
      classes.push_back({{"name", c.name},
                         {"color", {c.color[0], c.color[1], c.color[2]}},
                         {"obstacle", c.obstacle}});
    labels = map.labels();
  } else {
    for (const auto& name : map.feature_names())
      classes.push_back({{"name", name}, {"color", nullptr}, {"obstacle", false}});
    classes.push_back({{"name", "obstacle"}, {"color", {0, 0, 0}}, {"obstacle", true}});
    for (int i = 0; i < map.num_cells(); ++i) {
      if (map.is_obstacle(i)) {
        labels[i] = map.num_features();
        continue;
      }
      int best = 0;
      for (int f = 1; f < map.num_features(); ++f)
        if (map.feature(f, i) > map.feature(best, i)) best = f;
      labels[i] = best;
    }
  }
  m["classes"] = classes;
  m["labels"] = labels;
  return m;
}

std::string Absolute(const std::string& path) {
  return std::filesystem::absolute(path).lexically_normal().string();
}

}  // namespace

void AddPlot(CLI::App& root) {
  auto* app = root.add_subcommand(
      "plot", "Draw a map, costmaps or uncertainty maps in world metres with paths overlaid (PNG)");
  static std::string map_path, demos, label = "cost per cell length", title, out;
  static std::vector<std::string> costmaps, paths;
  app->add_option("--map", map_path, "Map file")->required();
  app->add_option("--costmap", costmaps,
                  "Costmap or uncertainty map (.npy or .yaml); several share one colour scale")
      ->take_all();
  app->add_option("--path", paths, "Path CSV (x, y columns) to overlay; repeatable")->take_all();
  app->add_option("--demos", demos, "Demonstrations CSV to overlay (dashed white)");
  app->add_option("--label", label, "Colour bar label")->capture_default_str();
  app->add_option("--title", title, "Figure title");
  app->add_option("--out", out, "PNG to write")->required();
  commands().push_back(
      {app, [] {
         if (std::filesystem::path(out).extension() != ".png")
           throw Error("--out " + out + ": the picture is a .png file");
         const FeatureMap map = io::ReadMap(map_path);
         nlohmann::json spec;
         spec["map"] = MapSpec(map);
         spec["costmaps"] = nlohmann::json::array();
         for (const auto& c : costmaps) {
           const Costmap cm = io::ReadCostmap(c);
           if (cm.width != map.width() || cm.height != map.height())
             throw Error(c + ": costmap is " + std::to_string(cm.width) + " x " +
                         std::to_string(cm.height) + " cells, the map " +
                         std::to_string(map.width()) + " x " + std::to_string(map.height()));
           std::string npy = c;
           if (std::filesystem::path(c).extension() == ".yaml")
             npy = std::filesystem::path(c).replace_extension(".npy").string();
           spec["costmaps"].push_back(
               {{"path", Absolute(npy)}, {"name", std::filesystem::path(c).stem().string()}});
         }
         // Paths are read here first, so a bad file gets the readers' one-line error.
         spec["paths"] = nlohmann::json::array();
         for (const auto& p : paths) {
           io::ReadPaths(p, map);
           spec["paths"].push_back({{"path", Absolute(p)}});
         }
         spec["demos"] = nullptr;
         if (!demos.empty()) {
           io::ReadDemonstrations(demos, map);
           spec["demos"] = Absolute(demos);
         }
         spec["label"] = label;
         spec["title"] = title;
         const ScratchDir scratch("plot");
         {
           const io::DirectWrites direct;
           io::WriteTextAtomic(scratch.path() + "/spec.json", spec.dump() + "\n");
         }
         RunPlotScript("plot.py", scratch.path());
         io::WriteTextAtomic(out, io::ReadBytes(scratch.path() + "/plot.png"));
         std::printf("plot: %s\n", out.c_str());
         return 0;
       }});
}

}  // namespace rabrl::cli
