// Batches: start/goal pairs in, one results table out.
#include <cmath>
#include <sstream>

#include "rabrl/error.h"
#include "rabrl/io.h"

namespace rabrl::io {
namespace {

std::vector<std::string> Fields(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string item;
  while (std::getline(ss, item, ',')) {
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t\r") + 1);
    out.push_back(item);
  }
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

std::string Quote(const std::string& v) {
  if (v.find_first_of(",\"\n") == std::string::npos) return v;
  std::string q = "\"";
  for (char c : v) {
    if (c == '"') q += '"';
    q += c == '\n' ? ' ' : c;
  }
  return q + "\"";
}

}  // namespace

std::vector<PlanPair> ReadPlanPairs(const std::string& path) {
  std::istringstream in(ReadText(path));
  std::string line;
  int lineno = 0;
  std::vector<std::string> header;
  auto blank = [](const std::string& l) {
    return l.find_first_not_of(" \t\r") == std::string::npos || l[0] == '#';
  };
  while (header.empty() && std::getline(in, line)) {
    ++lineno;
    if (!blank(line)) header = Fields(line);
  }
  auto col = [&](const char* name) {
    for (std::size_t k = 0; k < header.size(); ++k)
      if (header[k] == name) return static_cast<int>(k);
    return -1;
  };
  const int cn = col("name"), sx = col("start_x"), sy = col("start_y"), gx = col("goal_x"),
            gy = col("goal_y"), syaw = col("start_yaw"), gyaw = col("goal_yaw");
  if (sx < 0 || sy < 0 || gx < 0 || gy < 0)
    throw Error(path + ":" + std::to_string(lineno) +
                ": header must name start_x, start_y, goal_x and goal_y");
  std::vector<PlanPair> out;
  while (std::getline(in, line)) {
    ++lineno;
    if (blank(line)) continue;
    const auto f = Fields(line);
    const std::string where = path + ":" + std::to_string(lineno);
    if (f.size() != header.size())
      throw Error(where + ": expected " + std::to_string(header.size()) + " fields, got " +
                  std::to_string(f.size()));
    auto yaw = [&](int c) {
      return c < 0 || f[c].empty() ? std::nan("") : ParseNumber(f[c], where);
    };
    PlanPair p;
    p.name =
        cn >= 0 && !f[cn].empty() ? f[cn] : std::string("pair").append(std::to_string(out.size()));
    p.start = {ParseNumber(f[sx], where), ParseNumber(f[sy], where), yaw(syaw)};
    p.goal = {ParseNumber(f[gx], where), ParseNumber(f[gy], where), yaw(gyaw)};
    out.push_back(p);
  }
  if (out.empty()) throw Error(path + ": no pairs");
  return out;
}

void WriteCsvTable(const std::string& path, const std::vector<std::string>& header,
                   const std::vector<std::vector<std::string>>& rows) {
  std::string out;
  auto line = [&](const std::vector<std::string>& values) {
    for (std::size_t k = 0; k < values.size(); ++k) {
      if (k) out.push_back(',');
      out.append(Quote(values[k]));
    }
    out.push_back('\n');
  };
  line(header);
  for (const auto& r : rows) line(r);
  WriteTextAtomic(path, out);
}

}  // namespace rabrl::io
