#include <cstdio>
#include <map>
#include <sstream>

#include "csv.h"
#include "rabrl/error.h"
#include "rabrl/io.h"

namespace rabrl::io {
std::vector<Demonstration> ReadDemonstrations(const std::string& path, const FeatureMap& map) {
  CsvTable csv(path);
  const int cx = csv.column("x"), cy = csv.column("y"), cd = csv.column("demo");
  if (cx < 0 || cy < 0) throw Error(csv.header_place() + ": header must name columns x and y");
  std::vector<std::string> order;
  std::map<std::string, std::vector<Pose>> poses;
  std::vector<std::string> f;
  std::string where;
  while (csv.Next(&f, &where)) {
    const std::string id = cd >= 0 ? f[cd] : "0";
    // strtod accepts "nan": report it as the non-finite pose it is, not as a parse error.
    auto num = [&](const std::string& s) {
      if (s == "nan" || s == "NaN" || s == "NAN" || s == "-nan") return std::nan("");
      return ParseNumber(s, where);
    };
    Pose p{num(f[cx]), num(f[cy]), where};
    if (!poses.count(id)) order.push_back(id);
    poses[id].push_back(p);
  }
  if (order.empty()) throw Error(path + ": no demonstration rows");
  std::vector<Demonstration> demos;
  for (const auto& id : order) demos.push_back(MakeDemonstration(map, poses[id], id));
  return demos;
}

std::vector<Demonstration> ReadPaths(const std::string& path, const FeatureMap& map) {
  return ReadDemonstrations(path, map);
}

void WritePaths(const std::string& path, const FeatureMap& map,
                const std::vector<Demonstration>& paths) {
  std::string out = "demo,step,col,row,x,y\n";
  char buf[160];
  for (const auto& d : paths)
    for (std::size_t k = 0; k < d.cells.size(); ++k) {
      const Cell c = map.cell(d.cells[k]);
      const auto xy = map.cell_to_world(c);
      std::snprintf(buf, sizeof buf, ",%zu,%d,%d,%.6f,%.6f\n", k, c.col, c.row, xy[0], xy[1]);
      out += d.name + buf;
    }
  WriteTextAtomic(path, out);
}

void WritePosePaths(const std::string& path,
                    const std::vector<std::pair<std::string, std::vector<LatticePose>>>& paths) {
  std::string out = "demo,step,x,y,yaw\n";
  char buf[160];
  for (const auto& [name, poses] : paths)
    for (std::size_t k = 0; k < poses.size(); ++k) {
      std::snprintf(buf, sizeof buf, ",%zu,%.6f,%.6f,%.6f\n", k, poses[k].x, poses[k].y,
                    poses[k].yaw);
      out += name + buf;
    }
  WriteTextAtomic(path, out);
}

void WritePosePath(const std::string& path, const std::string& name,
                   const std::vector<LatticePose>& poses) {
  WritePosePaths(path, {{name, poses}});
}

}  // namespace rabrl::io
