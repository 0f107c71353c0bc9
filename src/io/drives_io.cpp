// Pose CSVs in, drives CSVs out.
#include <cmath>
#include <cstdio>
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

bool Blank(const std::string& line) {
  return line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#';
}

}  // namespace

std::vector<TimedPose> ReadPoseCsv(const std::string& path) {
  std::istringstream in(ReadText(path));
  std::string line;
  int lineno = 0;
  std::vector<std::string> header;
  while (header.empty() && std::getline(in, line)) {
    ++lineno;
    if (!Blank(line)) header = Fields(line);
  }
  int ct = -1, cx = -1, cy = -1, cyaw = -1;
  for (std::size_t k = 0; k < header.size(); ++k) {
    const int i = static_cast<int>(k);
    if (header[k] == "t") ct = i;
    if (header[k] == "x") cx = i;
    if (header[k] == "y") cy = i;
    if (header[k] == "yaw") cyaw = i;
  }
  if (ct < 0 || cx < 0 || cy < 0)
    throw Error(path + ":" + std::to_string(lineno) + ": header must name columns t, x and y");
  std::vector<TimedPose> out;
  while (std::getline(in, line)) {
    ++lineno;
    if (Blank(line)) continue;
    const auto f = Fields(line);
    const std::string where = path + ":" + std::to_string(lineno);
    if (f.size() != header.size())
      throw Error(where + ": expected " + std::to_string(header.size()) + " fields, got " +
                  std::to_string(f.size()));
    TimedPose p{ParseNumber(f[ct], where), ParseNumber(f[cx], where), ParseNumber(f[cy], where),
                cyaw >= 0 ? ParseNumber(f[cyaw], where) : std::nan("")};
    if (!std::isfinite(p.t) || !std::isfinite(p.x) || !std::isfinite(p.y))
      throw Error(where + ": a pose is not a finite number");
    out.push_back(p);
  }
  return out;
}

void WriteDrives(const std::string& path, const DriveSplit& split) {
  char buf[192];
  std::snprintf(buf, sizeof buf, "# t0: %.9f  # seconds: t is from this time stamp\n", split.t0);
  std::string out = buf;
  out += "# x, y: metres in the map frame; yaw: radians counter-clockwise from +x (nan: none)\n";
  out += "demo,t,x,y,yaw\n";
  for (const Drive& d : split.drives)
    for (const TimedPose& p : d.poses) {
      std::snprintf(buf, sizeof buf, ",%.6f,%.6f,%.6f,%.6f\n", p.t, p.x, p.y, p.yaw);
      out += d.name + buf;
    }
  WriteTextAtomic(path, out);
}

}  // namespace rabrl::io
