// Motion primitive files: nav2 Smac lattice JSON and SBPL .mprim.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <sstream>

#include "rabrl/error.h"
#include "rabrl/io.h"

namespace rabrl::io {
namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;

// ---- Smac JSON ----

template <typename T>
T Field(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.contains(key)) throw Error(where + ": missing '" + key + "'");
  try {
    return j.at(key).get<T>();
  } catch (const nlohmann::json::exception&) {
    throw Error(where + ": '" + key + "' has the wrong type");
  }
}

MotionPrimitiveSet ParseSmac(const std::string& text, const std::string& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": not valid JSON: " + e.what());
  }
  if (!j.is_object() || !j.contains("lattice_metadata") || !j["lattice_metadata"].is_object())
    throw Error(path + ": not a Smac lattice file (no 'lattice_metadata' object)");
  const nlohmann::json& meta = j["lattice_metadata"];
  const std::string where = path + ": lattice_metadata";
  MotionPrimitiveSet set;
  set.motion_model = Field<std::string>(meta, "motion_model", where);
  set.turning_radius = Field<double>(meta, "turning_radius", where);
  set.grid_resolution = Field<double>(meta, "grid_resolution", where);
  set.heading_angles = Field<std::vector<double>>(meta, "heading_angles", where);
  const int num_headings = Field<int>(meta, "num_of_headings", where);
  if (num_headings != set.num_headings())
    throw Error(where + ": num_of_headings is " + std::to_string(num_headings) + " but " +
                std::to_string(set.num_headings()) + " heading_angles are given");
  if (meta.contains("allow_reverse")) set.allow_reverse = Field<bool>(meta, "allow_reverse", where);
  if (!j.contains("primitives") || !j["primitives"].is_array())
    throw Error(path + ": no 'primitives' array");
  const auto& prims = j["primitives"];
  const int declared = Field<int>(meta, "number_of_trajectories", where);
  if (declared != static_cast<int>(prims.size()))
    throw Error(where + ": number_of_trajectories is " + std::to_string(declared) + " but " +
                std::to_string(prims.size()) + " primitives are given");
  for (std::size_t k = 0; k < prims.size(); ++k) {
    const std::string at = path + ": primitives[" + std::to_string(k) + "]";
    const auto& q = prims[k];
    if (!q.is_object()) throw Error(at + ": not an object");
    MotionPrimitive p;
    p.id = Field<int>(q, "trajectory_id", at);
    p.start_heading = Field<int>(q, "start_angle_index", at);
    p.end_heading = Field<int>(q, "end_angle_index", at);
    p.left_turn = Field<bool>(q, "left_turn", at);
    p.radius = Field<double>(q, "trajectory_radius", at);
    p.length = Field<double>(q, "trajectory_length", at);
    p.arc_length = Field<double>(q, "arc_length", at);
    p.straight_length = Field<double>(q, "straight_length", at);
    const auto poses = Field<std::vector<std::vector<double>>>(q, "poses", at);
    for (const auto& pose : poses) {
      if (pose.size() != 3) throw Error(at + ": a pose is not [x, y, yaw]");
      p.poses.push_back({pose[0], pose[1], pose[2]});
    }
    // Smac's turning in place (diff) has no length; the poses' yaw changes at one point.
    set.primitives.push_back(std::move(p));
  }
  ValidatePrimitives(set, path);
  return set;
}

// ---- SBPL .mprim ----

class Tokens {
 public:
  Tokens(const std::string& text, std::string path) : in_(text), path_(std::move(path)) {}
  std::string Word(const char* what) {
    std::string w;
    while (true) {
      if (pos_ < line_.size()) {
        std::istringstream ls(line_.substr(pos_));
        if (ls >> w) {
          pos_ = line_.find(w, pos_) + w.size();
          return w;
        }
      }
      if (!std::getline(in_, line_)) throw Error(path_ + ": ends early, expected " + what);
      ++lineno_;
      pos_ = 0;
    }
  }
  void Expect(const char* key) {
    const std::string w = Word(key);
    if (w != key) throw Error(Where() + ": expected '" + key + "', found '" + w + "'");
  }
  double Number(const char* what) {
    const std::string w = Word(what);
    char* end = nullptr;
    const double v = std::strtod(w.c_str(), &end);
    if (end == w.c_str() || *end != '\0' || !std::isfinite(v))
      throw Error(Where() + ": " + what + " '" + w + "' is not a finite number");
    return v;
  }
  int Integer(const char* what) {
    const double v = Number(what);
    if (v != std::floor(v) || std::abs(v) > 1e6)
      throw Error(Where() + ": " + what + " must be a whole number");
    return static_cast<int>(v);
  }
  std::string Where() const { return path_ + ":" + std::to_string(lineno_); }

 private:
  std::istringstream in_;
  std::string path_, line_;
  std::size_t pos_ = 0;
  int lineno_ = 0;
};

MotionPrimitiveSet ParseSbpl(const std::string& text, const std::string& path) {
  Tokens t(text, path);
  MotionPrimitiveSet set;
  set.motion_model = "sbpl";
  t.Expect("resolution_m:");
  set.grid_resolution = t.Number("resolution");
  t.Expect("numberofangles:");
  const int n = t.Integer("number of angles");
  if (n < 1 || n > 1024) throw Error(t.Where() + ": numberofangles must be 1..1024");
  for (int k = 0; k < n; ++k) set.heading_angles.push_back(kTwoPi * k / n);
  t.Expect("totalnumberofprimitives:");
  const int total = t.Integer("number of primitives");
  if (total < 1 || total > 100000)
    throw Error(t.Where() + ": totalnumberofprimitives must be 1..100000");
  for (int k = 0; k < total; ++k) {
    MotionPrimitive p;
    p.id = k;  // SBPL numbers primitives per start angle; ours are unique
    t.Expect("primID:");
    t.Integer("primID");
    t.Expect("startangle_c:");
    p.start_heading = t.Integer("start angle");
    const std::string at = t.Where();
    if (p.start_heading < 0 || p.start_heading >= n)
      throw Error(at + ": startangle_c out of range 0.." + std::to_string(n - 1));
    t.Expect("endpose_c:");
    const int ex = t.Integer("end x"), ey = t.Integer("end y");
    p.end_heading = ((t.Integer("end angle") % n) + n) % n;
    t.Expect("additionalactioncostmult:");
    p.cost_multiplier = t.Number("cost multiplier");
    t.Expect("intermediateposes:");
    const int m = t.Integer("number of poses");
    if (m < 2 || m > 100000) throw Error(t.Where() + ": intermediateposes must be 2..100000");
    double px = 0.0, py = 0.0;
    for (int i = 0; i < m; ++i) {
      PrimitivePose q;
      q.x = t.Number("x");
      q.y = t.Number("y");
      q.yaw = t.Number("yaw");
      if (i == 0) continue;  // the start pose
      p.length += std::hypot(q.x - px, q.y - py);
      px = q.x;
      py = q.y;
      p.poses.push_back(q);
    }
    const double res = set.grid_resolution;
    PrimitivePose& last = p.poses.back();
    if (std::abs(last.x - ex * res) > 0.05 * res || std::abs(last.y - ey * res) > 0.05 * res)
      throw Error(t.Where() + ": the last pose is not at endpose_c (" + std::to_string(ex) + ", " +
                  std::to_string(ey) + ") cells");
    last.x = ex * res;  // the file's 4 decimals, exact
    last.y = ey * res;
    last.yaw = set.heading_angles[p.end_heading];
    p.left_turn = std::remainder(last.yaw - set.heading_angles[p.start_heading], kTwoPi) >= 0.0;
    // SBPL does not say which part is an arc: a heading change is a turn.
    if (p.end_heading != p.start_heading)
      p.arc_length = p.length;
    else
      p.straight_length = p.length;
    set.primitives.push_back(std::move(p));
  }
  ValidatePrimitives(set, path);
  return set;
}

std::string DateGenerated() {
  std::time_t now = std::time(nullptr);
  if (const char* epoch = std::getenv("SOURCE_DATE_EPOCH")) now = std::strtoll(epoch, nullptr, 10);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[16];
  std::strftime(buf, sizeof buf, "%Y-%m-%d", &tm);
  return buf;
}

}  // namespace

MotionPrimitiveSet ReadPrimitives(const std::string& path) {
  const std::string text = ReadText(path);
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) throw Error(path + ": empty primitives file");
  if (text[first] == '{') return ParseSmac(text, path);
  if (text.compare(first, 13, "resolution_m:") == 0) return ParseSbpl(text, path);
  throw Error(path + ": neither a Smac lattice JSON file nor an SBPL .mprim file");
}

void WritePrimitives(const std::string& path, const MotionPrimitiveSet& set) {
  ValidatePrimitives(set, path);
  // Fixed key order (nlohmann::ordered_json) and 17 significant digits: the same set gives the
  // same bytes.
  nlohmann::ordered_json j;
  j["version"] = 1.0;
  j["date_generated"] = DateGenerated();
  auto& meta = j["lattice_metadata"];
  meta["motion_model"] = set.motion_model;
  meta["turning_radius"] = set.turning_radius;
  meta["grid_resolution"] = set.grid_resolution;
  meta["num_of_headings"] = set.num_headings();
  meta["heading_angles"] = set.heading_angles;
  meta["number_of_trajectories"] = set.primitives.size();
  meta["allow_reverse"] = set.allow_reverse;
  auto& prims = j["primitives"];
  prims = nlohmann::ordered_json::array();
  for (const MotionPrimitive& p : set.primitives) {
    nlohmann::ordered_json q;
    q["trajectory_id"] = p.id;
    q["start_angle_index"] = p.start_heading;
    q["end_angle_index"] = p.end_heading;
    q["left_turn"] = p.left_turn;
    q["trajectory_radius"] = p.radius;
    q["trajectory_length"] = p.length;
    q["arc_length"] = p.arc_length;
    q["straight_length"] = p.straight_length;
    auto& poses = q["poses"];
    poses = nlohmann::ordered_json::array();
    for (const PrimitivePose& pose : p.poses) poses.push_back({pose.x, pose.y, pose.yaw});
    prims.push_back(std::move(q));
  }
  WriteTextAtomic(path, j.dump(1, '\t') + "\n");
}

}  // namespace rabrl::io
