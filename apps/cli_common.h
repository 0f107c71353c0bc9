#pragma once
// Shared pieces of the command line: the command registry, global flags, progress bar.
#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

#include "rabrl/costmap.h"
#include "rabrl/feature_map.h"
#include "rabrl/robot_model.h"
#include "rabrl/shards.h"

namespace rabrl::cli {

struct Globals {
  bool quiet = false;
  int threads = 0;  // 0 = all cores
  unsigned long long seed = 1;
  double memory_limit_gib = 0.0;  // 0: the machine's MemAvailable
  // Under mpirun (mpi_shards.h): the job's ranks and this one's; null and 0 without it.
  const Shards* shards = nullptr;
  int rank = 0;
};
Globals& globals();

// Refuses (throws Error, one line) a job whose estimated peak memory (rabrl::EstimateMemory)
// exceeds --memory-limit, or the machine's MemAvailable (/proc/meminfo) when no limit is given;
// no check where neither is known.
void CheckMemory(const MemoryEstimate& need, const std::string& what);
// The same for a job whose need grows with its threads (estimate(t)): where --threads was not
// given and the job does not fit on every core, the most threads it fits with are used (a note
// says so; ThreadCount() returns them from then on). With --threads given, or where not even one
// thread fits, CheckMemory of the threads asked for.
void CheckMemoryOrFewerThreads(const std::function<MemoryEstimate(int threads)>& estimate,
                               const std::string& what);
// Whether `need` is within that limit (true where no limit is known).
bool FitsInMemory(const MemoryEstimate& need);
// The number of distinct goals of the demonstrations (one goal order each).
int DistinctGoals(const std::vector<Demonstration>& demos);
// The lanes of the flows of drives sharing a goal (EstimateMemory's flow_lanes): the most drives
// toward one goal, at most 8.
int FlowLanes(const std::vector<Demonstration>& demos);
// --threads as a count (0 there: all cores, shared by the job's ranks on this machine).
int ThreadCount();

struct Command {
  CLI::App* app;
  std::function<int()> run;
};
std::vector<Command>& commands();

// Progress bar on stderr, only when stderr is a terminal and --quiet is off.
class Progress {
 public:
  explicit Progress(std::string label);
  ~Progress();
  void operator()(std::size_t done, std::size_t total);

 private:
  std::string label_;
  bool enabled_;
  int last_ = -1;
  bool finished_ = false;
};

// Messages for people go to stderr unless --quiet.
void Note(const std::string& message);

// "x,y" in world metres -> cell, with a clear error naming the option.
Cell ParseCell(const FeatureMap& map, const std::string& spec, const std::string& option);

// The costmap that --model (with the model's base cost unless --base-cost was given) or
// --weights asks for; false when neither was given.
// With --model, `uncertain` (--uncertain lowest|lethal|inflate:K) says what the model's uncertain
// features become (costmap.h); it needs --model.
// costmap's and plan's --uncertain and --risk (with --model), and --footprint-radius (any
// costs: FootprintCostmap, the worst terrain under a circular robot; 0 = a point).
void AddModelCostOptions(CLI::App* app, std::string* uncertain, std::string* risk,
                         double* footprint_radius);

// The posterior table (posterior.csv next to model.json) with its vectors in the map's feature
// order; an error naming the file when it lacks a map feature (unseen classes summed out).
void PosteriorForMap(const std::string& model, const FeatureMap& map,
                     std::vector<std::vector<double>>* vectors, std::vector<double>* posterior);

// With --model, `risk` (--risk rabrl|mean|var:A|cvar:A|mean-std:K|worst) picks the costs: the
// model's selected weights (rabrl, the paper) or a measure of each cell's cost distribution under
// the posterior in posterior.csv next to model.json (cost_distribution.h).
bool CostmapFromOptions(const FeatureMap& map, const std::string& weights, const std::string& model,
                        double base, bool base_given, Costmap* out,
                        const std::string& uncertain = "lowest", const std::string& risk = "rabrl");

// A private temporary folder (mkdtemp, a name of safe characters for the shell), removed with
// everything in it when the object goes.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& what);
  ~ScratchDir();
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// Runs one of the project's matplotlib scripts (scripts/NAME) on a folder with Debian's
// /usr/bin/python3 (the one CMake found); an Error naming the command when it fails.
void RunPlotScript(const std::string& script, const std::string& dir);

// A training region (`--region x0,y0,x1,y1` in metres, `--mask mask.png`: a picture of the
// map's size whose non-black pixels are the region), class remapping (`--remap a=b,...`; on a
// MovingAI map its characters . G S W T @ O name its classes) and a resolution (`--resolution`).
struct MapEditFlags {
  std::string region, mask, remap;
  double resolution = 0.0;  // 0: the map's own
};
void AddRegionOptions(CLI::App* app, MapEditFlags* flags);
void AddMapEditOptions(CLI::App* app, MapEditFlags* flags);  // the region's, remap, resolution
// The edits in the order resolution, remap, mask, region (a crop).
FeatureMap ApplyMapEdits(FeatureMap map, const std::string& map_path, const MapEditFlags& flags);

void AddInfo(CLI::App& root);
void AddCostmap(CLI::App& root);
void AddPlan(CLI::App& root);
void AddPrimitives(CLI::App& root);
void AddUncertainty(CLI::App& root);
void AddPlot(CLI::App& root);
void AddDemos(CLI::App& root);
void AddCrop(CLI::App& root);
void AddEvaluate(CLI::App& root);
void AddLikelihood(CLI::App& root);
void AddLearn(CLI::App& root);
void AddReproduce(CLI::App& root);

}  // namespace rabrl::cli
