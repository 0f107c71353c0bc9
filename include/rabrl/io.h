#pragma once
// File formats (the adapter layer over the core). Every reader throws rabrl::Error with one line
// that names the file and the place; every writer writes to a temporary file and renames it, so
// a failure leaves no partial output.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "rabrl/costmap.h"
#include "rabrl/demonstration.h"
#include "rabrl/drives.h"
#include "rabrl/feature_map.h"
#include "rabrl/lattice_planner.h"
#include "rabrl/motion_primitives.h"

namespace rabrl::io {

// ---- maps (docs/formats.md) ----
// Reads a map by extension: `.yaml`/`.yml` (map_server YAML + semantics: a label image with
// `classes:` or a RUGD-style `legend:` file, or `layers:` + `obstacles:` grayscale images) or
// `.map` (MovingAI).
FeatureMap ReadMap(const std::string& path);
FeatureMap ReadMovingAiMap(const std::string& path);
// RUGD-style legend: lines `id name R G B`; `#` comments and blank lines are skipped.
std::vector<TerrainClass> ReadColorLegend(const std::string& path);
// Writes `<prefix>.yaml` and `<prefix>.png` (label maps) or `<prefix>.yaml`, one
// `<prefix>_<feature>.png` per feature and `<prefix>_obstacles.png` (layered maps).
void WriteMap(const FeatureMap& map, const std::string& prefix);

// ---- demonstrations ----
// CSV with a header containing x and y (world metres) and optionally `demo`; other columns are
// ignored. Without a `demo` column the file is one demonstration.
std::vector<Demonstration> ReadDemonstrations(const std::string& path, const FeatureMap& map);
// Writes `demo,step,col,row,x,y` rows.
void WritePaths(const std::string& path, const FeatureMap& map,
                const std::vector<Demonstration>& paths);
// Writes a lattice path's poses as `demo,step,x,y,yaw` rows (world metres, yaw in radians
// counter-clockwise from +x); ReadPaths and ReadDemonstrations read it back as a cell path.
void WritePosePath(const std::string& path, const std::string& name,
                   const std::vector<LatticePose>& poses);
// Several named pose paths in one such file.
void WritePosePaths(const std::string& path,
                    const std::vector<std::pair<std::string, std::vector<LatticePose>>>& paths);
// Reads a path CSV (x,y columns, as written by WritePaths or by hand) as one cell path each.
std::vector<Demonstration> ReadPaths(const std::string& path, const FeatureMap& map);

// ---- costmaps ----
struct CostmapFiles {
  std::string yaml, pgm, npy, png;
};
// `<prefix>.yaml` + `.pgm` (ROS map_server / nav2 `mode: raw`), `.npy` (float32 exact costs,
// obstacles +inf) and `.png` (a colour rendering for people, each cell PngScale pixels wide).
CostmapFiles WriteCostmap(const Costmap& costmap, const std::string& prefix);
// Pixels per cell side of a costmap PNG: the smallest integer that makes the longer side at
// least 512 pixels, at most 16; 1 from 512 cells up (a 40 x 30 map: 13, 520 x 390 pixels).
int PngScale(int width, int height);
// The PGM value of a cost: 1..99 linear in cost over [lo, hi], 100 lethal.
int CostToPgmValue(double cost, double lo, double hi);
// Reads a costmap from `.npy` next to a `.yaml` written by WriteCostmap (or the .npy itself).
Costmap ReadCostmap(const std::string& path);

// ---- images (8-bit) ----
struct Image {
  int width = 0, height = 0, channels = 0;
  std::vector<unsigned char> pixels;  // row 0 = top
};
// PNG or binary PGM (P5), recognised by signature, every PNG chunk's CRC checked, at most
// kMaxImageSide pixels a side and kMaxImagePixels in all (checked before decoding). 2^26 cells
// (8192^2) is already ~55 GB for `learn` at ~860 B per cell (docs/benchmarks.md); a 16000^2
// PNG of 769 KB took 6 GB before the first pixel was checked.
constexpr int kMaxImageSide = 32768;
constexpr std::int64_t kMaxImagePixels = std::int64_t{1} << 26;
Image ReadImage(const std::string& path);
void WritePng(const std::string& path, const Image& image);

// ---- small text helpers ----
// Input files are regular files of at most this many bytes (1 GiB; docs/security.md).
constexpr std::uint64_t kMaxInputBytes = std::uint64_t{1} << 30;
// Throws Error naming the path unless it is a regular file (not a FIFO, device or directory);
// its size in bytes.
std::uint64_t CheckRegularFile(const std::string& path);
// Reads a whole regular file of at most kMaxInputBytes; throws Error naming it otherwise.
std::string ReadBytes(const std::string& path);
// The same for text, without a leading UTF-8 byte order mark.
std::string ReadText(const std::string& path);
// Writes a file whole or not at all (docs/security.md): to a temporary created exclusively with
// a random name in the destination folder (missing folders are created), fsynced, then renamed
// over the path. A path that is a character device or FIFO (/dev/null, /dev/stdout) is written
// through instead, never replaced; a directory or other special file is refused. Inside an
// OutputBatch the rename waits for its Commit.
void WriteTextAtomic(const std::string& path, const std::string& contents);
// The files one command writes, replaced together: while a batch is open on this thread, every
// WriteTextAtomic only writes its temporary; Commit renames them all into place. A batch that
// is destroyed uncommitted (an error before the end) removes its temporaries and the folders it
// created, so the previous files stay as they were and no partial set or empty folder is left.
// The writes (where a full disk fails) all come before the first rename. A batch opened inside
// another joins it (the outermost commits).
class OutputBatch {
 public:
  OutputBatch();
  ~OutputBatch();
  OutputBatch(const OutputBatch&) = delete;
  OutputBatch& operator=(const OutputBatch&) = delete;
  void Commit();

 private:
  bool owner_ = false, committed_ = false;
};
// While one lives, this thread's writes bypass an open OutputBatch and land at once (files a
// helper must read before the batch commits, in a private temporary folder).
class DirectWrites {
 public:
  DirectWrites();
  ~DirectWrites();
  DirectWrites(const DirectWrites&) = delete;
  DirectWrites& operator=(const DirectWrites&) = delete;

 private:
  void* saved_;
};
// Parses "grass=-0.7,mud=-1.25,asphalt=1" into one weight per feature (every feature named once;
// unknown names are errors).
std::vector<double> ParseNamedValues(const std::string& spec, const std::vector<std::string>& names,
                                     const std::string& what);
std::vector<double> ParseNumberList(const std::string& spec, const std::string& what);
double ParseNumber(const std::string& text, const std::string& where);
// Parses "x,y".
std::array<double, 2> ParsePoint(const std::string& spec, const std::string& what);
// The directory of a path ("" -> ".").
std::string DirName(const std::string& path);
void MakeDirs(const std::string& dir);

// ---- run-time modules ----
// A module the build puts beside the programs (librabrl_*.so), opened with dlopen: $env_var if
// set; else `file` beside the shared object that holds this code, then beside the program, then
// `built` (its path in the build tree). Absolute paths only: a relative one would load from the
// working directory. The handle, or null and *error saying why the last candidate failed.
// global_symbols: RTLD_GLOBAL (for a module whose own plug-ins need its symbols).
void* OpenModule(const std::string& file, const char* env_var, const std::string& built,
                 bool global_symbols, std::string* error);

// ---- learned models ----
// Reads the feature names and the selected weights of a model.json.
struct ModelWeights {
  std::vector<std::string> features;
  std::vector<double> weights;
  double base_cost = 2.0;
  // RABRL models: the features whose weight took the lowest value because H >= 1 - epsilon
  // (per_feature.<name>.rule == "lowest"); empty for MaxEnt.
  std::vector<std::string> uncertain;
};
ModelWeights ReadModelWeights(const std::string& path);
// The normalized marginal entropy of every feature of a RABRL model.json (per_feature.<name>.
// entropy), in the model's feature order; an error naming the file for a MaxEnt model (none).
std::vector<double> ReadModelEntropies(const std::string& path,
                                       const std::vector<std::string>& features);
// Weights of `model` reordered for `map`'s features; every map feature must be in the model.
std::vector<double> WeightsForMap(const ModelWeights& model, const FeatureMap& map,
                                  const std::string& model_path);
// posterior.csv as `rabrl learn` writes it: the weight columns (features), one vector per row,
// and its posterior probability.
struct PosteriorTable {
  std::vector<std::string> features;
  std::vector<std::vector<double>> vectors;
  std::vector<double> posterior;
};
PosteriorTable ReadPosteriorTable(const std::string& path);

// ---- motion primitives (docs/planning.md) ----
// Reads a nav2 Smac Planner lattice file (JSON: `lattice_metadata` + `primitives`) or an SBPL
// `.mprim` file, recognised by content; the set is validated (ValidatePrimitives). SBPL's
// uniform headings 2 pi k / N are used, its first pose (the start) dropped, its end cell taken
// from `endpose_c` and its `additionalactioncostmult` kept as the cost multiplier.
MotionPrimitiveSet ReadPrimitives(const std::string& path);
// Writes Smac's JSON (nav2 loads it; `allow_reverse` is rabrl's extra key). `date_generated` is
// SOURCE_DATE_EPOCH's date when that is set, otherwise today's (UTC).
void WritePrimitives(const std::string& path, const MotionPrimitiveSet& set);

// ---- robot logs (docs/ros.md) ----
struct BagPoses {
  std::vector<TimedPose> poses;  // in the bag's order
  std::string datatype;          // the topic's message type
  std::string frame;             // header.frame_id of the last message
};
// The poses of one topic of a ROS 1 bag: nav_msgs/Odometry, geometry_msgs/PoseStamped or
// geometry_msgs/PoseWithCovarianceStamped; time from the header stamp (the receive time when
// the stamp is 0), yaw from the orientation quaternion. Errors name the file and list the bag's
// topics when `topic` is not one of them.
BagPoses ReadBagPoses(const std::string& path, const std::string& topic);
// Whether this build reads bags (ROS 1's rosbag storage library was found).
bool HaveBagSupport();
// A pose CSV: a header naming t, x and y (yaw optional; other columns ignored), one pose per
// row, `#` comments; errors name the file and line.
std::vector<TimedPose> ReadPoseCsv(const std::string& path);
// The drives as a demonstrations CSV `demo,t,x,y,yaw` (t in seconds from `# t0`, a comment
// line); ReadDemonstrations reads it.
void WriteDrives(const std::string& path, const DriveSplit& split);

// ---- batches ----
// One start/goal pair of `plan --pairs`.
struct PlanPair {
  std::string name;
  LatticePose start, goal;  // world metres; yaw NaN when the file has no yaw
};
// A CSV whose header names start_x, start_y, goal_x, goal_y (world metres) and optionally name,
// start_yaw, goal_yaw (radians; empty = any heading); other columns ignored. Rows without a name
// are named pair0, pair1, ...; errors name the file and line.
std::vector<PlanPair> ReadPlanPairs(const std::string& path);
// A CSV of rows under `header`, every value quoted where it holds a comma or a quote.
void WriteCsvTable(const std::string& path, const std::vector<std::string>& header,
                   const std::vector<std::vector<std::string>>& rows);

}  // namespace rabrl::io
