// Batches: start/goal pairs in, one results table out.
#include <cmath>
#include <sstream>

#include "csv.h"
#include "rabrl/error.h"
#include "rabrl/io.h"

namespace rabrl::io {
namespace {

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
  CsvTable csv(path);
  const int cn = csv.column("name"), sx = csv.column("start_x"), sy = csv.column("start_y"),
            gx = csv.column("goal_x"), gy = csv.column("goal_y"), syaw = csv.column("start_yaw"),
            gyaw = csv.column("goal_yaw");
  if (sx < 0 || sy < 0 || gx < 0 || gy < 0)
    throw Error(csv.header_place() + ": header must name start_x, start_y, goal_x and goal_y");
  std::vector<PlanPair> out;
  std::vector<std::string> f;
  std::string where;
  while (csv.Next(&f, &where)) {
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
