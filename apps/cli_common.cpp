#include "cli_common.h"

#include <omp.h>
#include <stdlib.h>  // mkdtemp
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "mpi_shards.h"
#include "rabrl/cost_distribution.h"
#include "rabrl/error.h"
#include "rabrl/io.h"
#include "rabrl/map_edit.h"

namespace rabrl::cli {

Globals& globals() {
  static Globals g;
  return g;
}

std::vector<Command>& commands() {
  static std::vector<Command> c;
  return c;
}

Progress::Progress(std::string label)
    : label_(std::move(label)), enabled_(!globals().quiet && ::isatty(2)) {}

Progress::~Progress() {
  if (enabled_ && last_ >= 0 && !finished_) std::fprintf(stderr, "\n");
}

void Progress::operator()(std::size_t done, std::size_t total) {
  if (!enabled_ || total == 0 || finished_) return;
  const int pct = static_cast<int>(100 * done / total);
  if (pct == last_) return;
  last_ = pct;
  const int width = 30, fill = pct * width / 100;
  std::fprintf(stderr, "\r%s [%s%s] %3d%% (%zu/%zu)", label_.c_str(),
               std::string(fill, '#').c_str(), std::string(width - fill, '.').c_str(), pct, done,
               total);
  if (done >= total) {
    std::fprintf(stderr, "\n");  // end the bar before the results are printed
    finished_ = true;
  }
  std::fflush(stderr);
}

void Note(const std::string& message) {
  if (!globals().quiet) std::cerr << message << "\n";
}

Cell ParseCell(const FeatureMap& map, const std::string& spec, const std::string& option) {
  const auto xy = io::ParsePoint(spec, option);
  const auto c = map.world_to_cell(xy[0], xy[1]);
  if (!c) throw Error(option + " " + spec + " is outside the map");
  return *c;
}

void AddModelCostOptions(CLI::App* app, std::string* uncertain, std::string* risk,
                         double* footprint_radius) {
  app->add_option("--footprint-radius", *footprint_radius,
                  "Robot footprint radius in metres: each cell costs the worst terrain whose "
                  "cell centre lies under it (0: a point robot)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app->add_option("--uncertain", *uncertain,
                  "With --model: the uncertain terrain (H >= 1 - epsilon) at its lowest weight "
                  "(lowest, the paper), as obstacles (lethal), or its costs times K (inflate:K)")
      ->capture_default_str();
  app->add_option("--risk", *risk,
                  "With --model: the model's selected weights (rabrl, the paper) or each cell's "
                  "cost under the posterior (posterior.csv) by mean, var:A, cvar:A, mean-std:K or "
                  "worst")
      ->capture_default_str();
}

void PosteriorForMap(const std::string& model, const FeatureMap& map,
                     std::vector<std::vector<double>>* vectors, std::vector<double>* posterior) {
  const std::string table_path = io::DirName(model) + "/posterior.csv";
  const io::PosteriorTable t = io::ReadPosteriorTable(table_path);
  // The table's columns in the map's feature order; a table with unseen classes summed out
  // lacks their columns.
  std::vector<int> column(map.num_features(), -1);
  for (int f = 0; f < map.num_features(); ++f) {
    for (std::size_t k = 0; k < t.features.size(); ++k)
      if (t.features[k] == map.feature_names()[f]) column[f] = static_cast<int>(k);
    if (column[f] < 0)
      throw Error(table_path + ": no column for the map's feature '" + map.feature_names()[f] +
                  "' (a table with unseen classes summed out: learn again with a larger "
                  "--max-vectors)");
  }
  vectors->clear();
  for (const auto& v : t.vectors) {
    std::vector<double> w(map.num_features());
    for (int f = 0; f < map.num_features(); ++f) w[f] = v[column[f]];
    vectors->push_back(std::move(w));
  }
  *posterior = t.posterior;
}

bool CostmapFromOptions(const FeatureMap& map, const std::string& weights, const std::string& model,
                        double base, bool base_given, Costmap* out, const std::string& uncertain,
                        const std::string& risk) {
  if (risk != "rabrl") {
    RiskSpec spec;
    std::string why;
    if (!ParseRiskSpec(risk, &spec, &why)) throw Error("--risk: rabrl or " + why);
    if (model.empty()) throw Error("--risk needs --model (and its posterior.csv)");
    if (uncertain != "lowest") throw Error("--uncertain applies to --risk rabrl only");
    const auto m = io::ReadModelWeights(model);
    std::vector<std::vector<double>> vectors;
    std::vector<double> posterior;
    PosteriorForMap(model, map, &vectors, &posterior);
    *out = PosteriorRiskCostmap(map, vectors, posterior, spec, base_given ? base : m.base_cost);
    return true;
  }
  UncertainPolicy policy;
  std::string err;
  if (!ParseUncertainPolicy(uncertain, &policy, &err)) throw Error("--uncertain: " + err);
  if (policy.kind != UncertainTerrain::kLowest && model.empty())
    throw Error("--uncertain needs --model (the uncertain features are the model's)");
  if (!model.empty()) {
    const auto m = io::ReadModelWeights(model);
    *out = MakeCostmap(map, io::WeightsForMap(m, map, model), base_given ? base : m.base_cost);
    std::vector<bool> flags(map.num_features(), false);
    for (const auto& name : m.uncertain)
      if (map.feature_index(name) >= 0) flags[map.feature_index(name)] = true;
    ApplyUncertainPolicy(map, flags, policy, out);
    return true;
  }
  if (!weights.empty()) {
    *out = MakeCostmap(map, io::ParseNamedValues(weights, map.feature_names(), "--weights"), base);
    return true;
  }
  return false;
}

ScratchDir::ScratchDir(const std::string& what) {
  std::string tmpl =
      (std::filesystem::temp_directory_path() / ("rabrl_" + what + "_XXXXXX")).string();
  if (!::mkdtemp(tmpl.data())) throw Error(what + ": cannot create a temporary folder");
  path_ = tmpl;
}

ScratchDir::~ScratchDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

void RunPlotScript(const std::string& script, const std::string& dir) {
  const std::string cmd =
      std::string(RABRL_PYTHON) + " " + RABRL_SOURCE_DIR + "/scripts/" + script + " " + dir;
  if (std::system(cmd.c_str()) != 0) throw Error(script + ": '" + cmd + "' failed");
}

void AddRegionOptions(CLI::App* app, MapEditFlags* f) {
  app->add_option("--region", f->region,
                  "Training region x0,y0,x1,y1 (world metres): the map is cropped to it");
  app->add_option("--mask", f->mask,
                  "Training region as a PNG/PGM of the map's size: black cells become obstacles");
}

void AddMapEditOptions(CLI::App* app, MapEditFlags* f) {
  AddRegionOptions(app, f);
  app->add_option("--remap", f->remap,
                  "Classes relabelled: from=to,... (to: a class or obstacle; MovingAI characters "
                  "name their classes)");
  app->add_option("--resolution", f->resolution, "Metres per cell (e.g. for a MovingAI map)");
}

FeatureMap ApplyMapEdits(FeatureMap map, const std::string& map_path, const MapEditFlags& f) {
  if (f.resolution != 0.0) map = WithResolution(map, f.resolution);
  if (!f.remap.empty()) {
    const bool movingai = std::filesystem::path(map_path).extension() == ".map";
    auto name = [&](const std::string& s) -> std::string {
      if (!movingai || s.size() != 1) return s;
      switch (s[0]) {
        case '.':
        case 'G':
          return "ground";
        case 'S':
          return "swamp";
        case 'W':
          return "water";
        case 'T':
          return "tree";
        case '@':
        case 'O':
          return "out_of_bounds";
        default:
          return s;
      }
    };
    std::vector<std::pair<std::string, std::string>> rules;
    std::stringstream ss(f.remap);
    for (std::string item; std::getline(ss, item, ',');) {
      const auto eq = item.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == item.size())
        throw Error("--remap: '" + item + "' is not from=to");
      rules.push_back({name(item.substr(0, eq)), name(item.substr(eq + 1))});
    }
    map = RemapClasses(map, rules);
  }
  if (!f.mask.empty()) {
    const io::Image img = io::ReadImage(f.mask);
    if (img.width != map.width() || img.height != map.height())
      throw Error(f.mask + ": the mask is " + std::to_string(img.width) + " x " +
                  std::to_string(img.height) + " pixels, the map " + std::to_string(map.width()) +
                  " x " + std::to_string(map.height()) + " cells");
    std::vector<bool> keep(map.num_cells());
    for (int i = 0; i < map.num_cells(); ++i) {
      bool on = false;
      for (int k = 0; k < img.channels; ++k)
        on |= img.pixels[static_cast<std::size_t>(i) * img.channels + k] != 0;
      keep[i] = on;
    }
    map = MaskMap(map, keep);
  }
  if (!f.region.empty()) {
    const auto v = io::ParseNumberList(f.region, "--region");
    if (v.size() != 4) throw Error("--region must be x0,y0,x1,y1 (world metres)");
    map = CropMap(map, v[0], v[1], v[2], v[3]);
  }
  return map;
}

}  // namespace rabrl::cli

namespace rabrl::cli {
namespace {
// MemAvailable of /proc/meminfo in bytes, or 0 where it cannot be read.
double MemAvailableBytes() {
  std::FILE* f = std::fopen("/proc/meminfo", "r");
  if (!f) return 0.0;
  char line[256];
  double kib = 0.0;
  while (std::fgets(line, sizeof line, f))
    if (std::sscanf(line, "MemAvailable: %lf kB", &kib) == 1) break;
  std::fclose(f);
  return kib * 1024.0;
}

double MemoryLimitBytes() {
  return globals().memory_limit_gib > 0 ? globals().memory_limit_gib * 1024.0 * 1024.0 * 1024.0
                                        : MemAvailableBytes();
}
}  // namespace

bool FitsInMemory(const MemoryEstimate& need) {
  const double limit = MemoryLimitBytes();
  return limit <= 0.0 || need.total() <= limit;
}

void CheckMemory(const MemoryEstimate& need, const std::string& what) {
  constexpr double kGiB = 1024.0 * 1024.0 * 1024.0;
  const double limit = MemoryLimitBytes();
  if (FitsInMemory(need)) return;
  char have[64];
  if (limit >= kGiB)
    std::snprintf(have, sizeof have, "%.2f GiB", limit / kGiB);
  else
    std::snprintf(have, sizeof have, "%.2f MiB", limit / (1024.0 * 1024.0));
  throw Error(what + " needs about " + need.Report() + " but " + have +
              (globals().memory_limit_gib > 0 ? " are allowed (--memory-limit)"
                                              : " are available (MemAvailable)") +
              "; use fewer --threads, fewer drive goals, or crop the map (rabrl crop)");
}

void CheckMemoryOrFewerThreads(const std::function<MemoryEstimate(int threads)>& estimate,
                               const std::string& what) {
  const int asked = ThreadCount();
  const MemoryEstimate all = estimate(asked);
  if (globals().threads == 0 && !FitsInMemory(all))
    for (int t = asked - 1; t >= 1; --t) {
      const MemoryEstimate need = estimate(t);
      if (!FitsInMemory(need)) continue;
      Note(what + ": " + std::to_string(t) + (t == 1 ? " thread" : " threads") + " instead of " +
           std::to_string(asked) + ", the most that fit in memory (about " + need.Report() + "; " +
           std::to_string(asked) + " would need " + all.Report() + ")");
      globals().threads = t;
      return;
    }
  CheckMemory(all, what);
}

int DistinctGoals(const std::vector<Demonstration>& demos) {
  return static_cast<int>(DemonstrationsByGoal(demos).size());
}

int FlowLanes(const std::vector<Demonstration>& demos) {
  std::size_t most = 1;
  for (const auto& group : DemonstrationsByGoal(demos)) most = std::max(most, group.size());
  return static_cast<int>(std::min<std::size_t>(most, 8));
}
}  // namespace rabrl::cli

namespace rabrl::cli {
int ThreadCount() {
  if (globals().threads > 0) return globals().threads;
  return std::max(1, omp_get_max_threads() / LocalRanks());
}
}  // namespace rabrl::cli
