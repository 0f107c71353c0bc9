#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <sstream>

#include "rabrl/error.h"
#include "rabrl/io.h"

namespace rabrl::io {
namespace {

namespace fs = std::filesystem;

// A perceptual ramp (dark blue -> green -> yellow) for the human-readable rendering.
Rgb Ramp(double t) {
  static const double stops[5][3] = {
      {68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
  t = std::clamp(t, 0.0, 1.0) * 4.0;
  const int k = std::min(3, static_cast<int>(t));
  const double u = t - k;
  Rgb c;
  for (int j = 0; j < 3; ++j)
    c[j] = static_cast<std::uint8_t>(std::lround(stops[k][j] * (1 - u) + stops[k + 1][j] * u));
  return c;
}

std::string NpyFloat32(int width, int height, const std::vector<double>& values) {
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" +
                       std::to_string(height) + ", " + std::to_string(width) + "), }";
  // magic(6) + version(2) + len(2) + header + '\n' padded to a multiple of 64.
  const std::size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header += '\n';
  std::string out("\x93NUMPY\x01\x00", 8);
  const std::uint16_t len = static_cast<std::uint16_t>(header.size());
  out += static_cast<char>(len & 0xff);
  out += static_cast<char>(len >> 8);
  out += header;
  const std::size_t off = out.size();
  out.resize(off + values.size() * 4);
  for (std::size_t i = 0; i < values.size(); ++i) {
    // Free cells' costs must survive float32: 0 or inf there would read back as an obstacle.
    if (std::isfinite(values[i]) &&
        !(std::abs(values[i]) <= std::numeric_limits<float>::max() &&
          (values[i] == 0.0 || std::abs(values[i]) >= std::numeric_limits<float>::min())))
      throw Error("costmap: the cost " + std::to_string(values[i]) + " of cell (col " +
                  std::to_string(i % width) + ", row " + std::to_string(i / width) +
                  ") is outside float32's range (the .npy format); lower the weights' spread");
    const float f = static_cast<float>(values[i]);
    std::memcpy(&out[off + 4 * i], &f, 4);  // x86-64 is little-endian, as '<f4' says
  }
  return out;
}

}  // namespace

int PngScale(int width, int height) {
  const int side = std::max(width, height);
  return side >= 512 ? 1 : std::min(16, (512 + side - 1) / side);
}

int CostToPgmValue(double cost, double lo, double hi) {
  if (cost == Costmap::kLethal) return 100;
  if (!(hi > lo)) return 1;
  return 1 + static_cast<int>(std::lround(98.0 * (cost - lo) / (hi - lo)));
}

CostmapFiles WriteCostmap(const Costmap& cm, const std::string& prefix) {
  CostmapFiles files{prefix + ".yaml", prefix + ".pgm", prefix + ".npy", prefix + ".png"};
  const auto [lo, hi] = cm.finite_range();
  const std::string base = fs::path(prefix).filename().string();

  std::string pgm = "P5\n" + std::to_string(cm.width) + " " + std::to_string(cm.height) + "\n255\n";
  const std::size_t off = pgm.size();
  pgm.resize(off + cm.cost.size());
  for (std::size_t i = 0; i < cm.cost.size(); ++i)
    pgm[off + i] = static_cast<char>(CostToPgmValue(cm.cost[i], lo, hi));

  std::ostringstream y;
  y.precision(17);
  y << "# rabrl costmap (docs/formats.md). Load with map_server / nav2_map_server, mode: raw.\n"
    << "# Pixel value v: 100 = lethal (obstacle), 255 = unknown, 1..99 = traversable with\n"
    << "#   cost = cost_min + (v - 1) / 98 * (cost_max - cost_min)   (rounded to the nearest v)\n"
    << "# cost_min: " << lo << "\n# cost_max: " << hi << "\n"
    << "# base_cost: " << cm.base_cost << "\n# max_reward: " << cm.max_reward << "\n"
    << "# Exact float32 costs (row 0 = top row, obstacles +inf): " << base << ".npy\n"
    << "image: " << base << ".pgm\n"
    << "mode: raw\n"
    << "resolution: " << cm.resolution << "\n"
    << "origin: [" << cm.origin.x << ", " << cm.origin.y << ", " << cm.origin.yaw << "]\n"
    << "negate: 0\n"
    << "occupied_thresh: 0.65\n"
    << "free_thresh: 0.196\n";

  // The picture for people: each cell a square of PngScale pixels, so a 40 x 30 map is visible.
  const int scale = PngScale(cm.width, cm.height);
  Image img{cm.width * scale, cm.height * scale, 3,
            std::vector<unsigned char>(cm.cost.size() * 3 * scale * scale)};
  for (int row = 0; row < img.height; ++row)
    for (int col = 0; col < img.width; ++col) {
      const double cost = cm.cost[(row / scale) * cm.width + col / scale];
      const Rgb c = cost == Costmap::kLethal ? Rgb{0, 0, 0}
                                             : Ramp(hi > lo ? 1.0 - (cost - lo) / (hi - lo) : 1.0);
      for (int k = 0; k < 3; ++k)
        img.pixels[3 * (static_cast<std::size_t>(row) * img.width + col) + k] = c[k];
    }
  const std::string npy = NpyFloat32(cm.width, cm.height, cm.cost);
  // The four files together: a failure leaves the previous set as it was (OutputBatch).
  OutputBatch batch;
  WriteTextAtomic(files.pgm, pgm);
  WriteTextAtomic(files.npy, npy);
  WritePng(files.png, img);
  WriteTextAtomic(files.yaml, y.str());
  batch.Commit();
  return files;
}

Costmap ReadCostmap(const std::string& path) {
  std::string npy_path = path;
  if (fs::path(path).extension() == ".yaml") npy_path = fs::path(path).replace_extension(".npy");
  const std::string bytes = ReadBytes(npy_path);
  if (bytes.size() < 10 || bytes.compare(0, 6, "\x93NUMPY") != 0)
    throw Error(npy_path + ": not a .npy file");
  const std::size_t hlen =
      static_cast<unsigned char>(bytes[8]) | (static_cast<unsigned char>(bytes[9]) << 8);
  const std::string header = bytes.substr(10, hlen);
  if (header.find("'<f4'") == std::string::npos || header.find("False") == std::string::npos)
    throw Error(npy_path + ": expected a C-order float32 array");
  int h = 0, w = 0, used = 0;
  const auto sp = header.find("'shape': (");
  // Exactly two dimensions: "(h, w)" with nothing after w but the closing parenthesis.
  if (sp == std::string::npos ||
      std::sscanf(header.c_str() + sp + 10, "%d, %d%n", &h, &w, &used) != 2 || h <= 0 || w <= 0 ||
      header.compare(sp + 10 + used, 1, ")") != 0)
    throw Error(npy_path + ": expected a 2-D shape (height, width)");
  if (static_cast<std::int64_t>(w) * h > kMaxImagePixels)
    throw Error(npy_path + ": " + std::to_string(w) + " x " + std::to_string(h) +
                " cells, over the limit of " + std::to_string(kMaxImagePixels));
  if (bytes.size() != 10 + hlen + static_cast<std::size_t>(w) * h * 4)
    throw Error(npy_path + ": file size does not match its shape");
  Costmap cm;
  cm.width = w;
  cm.height = h;
  cm.cost.resize(static_cast<std::size_t>(w) * h);
  for (std::size_t i = 0; i < cm.cost.size(); ++i) {
    float f;
    std::memcpy(&f, &bytes[10 + hlen + 4 * i], 4);
    if (std::isnan(f) || f == -INFINITY || (f <= 0.0f))
      throw Error(npy_path + ": cell " + std::to_string(i) + " has an invalid cost");
    cm.cost[i] = std::isinf(f) ? Costmap::kLethal : f;
  }
  // Geometry from the YAML next to it, when there is one.
  const std::string yaml_path = fs::path(npy_path).replace_extension(".yaml");
  if (fs::exists(yaml_path)) {
    try {
      const YAML::Node y = YAML::LoadFile(yaml_path);
      if (y["resolution"]) cm.resolution = y["resolution"].as<double>();
      if (y["origin"]) {
        const auto o = y["origin"].as<std::vector<double>>();
        if (o.size() != 3) throw Error(yaml_path + ": origin must be [x, y, yaw]");
        cm.origin = {o[0], o[1], o[2]};
      }
    } catch (const YAML::Exception& e) {
      throw Error(yaml_path + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
    }
  }
  return cm;
}

}  // namespace rabrl::io
