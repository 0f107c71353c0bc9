// Pose CSVs in, drives CSVs out.
#include <cmath>
#include <cstdio>
#include <sstream>

#include "csv.h"
#include "rabrl/error.h"
#include "rabrl/io.h"

namespace rabrl::io {
std::vector<TimedPose> ReadPoseCsv(const std::string& path) {
  CsvTable csv(path);
  const int ct = csv.column("t"), cx = csv.column("x"), cy = csv.column("y"),
            cyaw = csv.column("yaw");
  if (ct < 0 || cx < 0 || cy < 0)
    throw Error(csv.header_place() + ": header must name columns t, x and y");
  std::vector<TimedPose> out;
  std::vector<std::string> f;
  std::string where;
  while (csv.Next(&f, &where)) {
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
