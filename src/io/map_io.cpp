#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include "rabrl/error.h"
#include "rabrl/io.h"

namespace rabrl::io {
namespace {

namespace fs = std::filesystem;

std::string Where(const std::string& path, const YAML::Node& node) {
  const YAML::Mark m = node.Mark();
  if (m.line < 0) return path;
  return path + ":" + std::to_string(m.line + 1);
}

std::string Resolve(const std::string& yaml_path, const std::string& file) {
  const fs::path p(file);
  if (p.is_absolute()) return file;
  return (fs::path(DirName(yaml_path)) / p).string();
}

template <typename T>
T Get(const std::string& path, const YAML::Node& parent, const char* key) {
  const YAML::Node n = parent[key];
  if (!n) throw Error(Where(path, parent) + ": missing key '" + key + "'");
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    throw Error(Where(path, n) + ": '" + key + "' has the wrong type");
  }
}

Rgb ParseColor(const std::string& path, const YAML::Node& n) {
  if (!n || !n.IsSequence() || n.size() != 3)
    throw Error(Where(path, n) + ": color must be [R, G, B]");
  Rgb c{};
  for (int k = 0; k < 3; ++k) {
    int v = -1;
    try {
      v = n[k].as<int>();
    } catch (const YAML::Exception&) {
    }
    if (v < 0 || v > 255) throw Error(Where(path, n) + ": color components must be 0..255");
    c[k] = static_cast<std::uint8_t>(v);
  }
  return c;
}

std::string ColorText(const unsigned char* p) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "[%d, %d, %d]", p[0], p[1], p[2]);
  return buf;
}

FeatureMap ReadLabelMap(const std::string& path, const YAML::Node& root, double res, Origin origin,
                        std::vector<TerrainClass> classes) {
  const std::string image_path = Resolve(path, Get<std::string>(path, root, "image"));
  const Image img = ReadImage(image_path);
  if (img.channels < 3) throw Error(image_path + ": a label image must be RGB");
  std::map<std::uint32_t, int> by_color;
  for (std::size_t c = 0; c < classes.size(); ++c) {
    const auto& col = classes[c].color;
    const std::uint32_t key = (col[0] << 16) | (col[1] << 8) | col[2];
    if (!by_color.emplace(key, static_cast<int>(c)).second)
      throw Error(path + ": classes '" + classes[by_color[key]].name + "' and '" + classes[c].name +
                  "' have the same color");
  }
  std::vector<int> labels(static_cast<std::size_t>(img.width) * img.height);
  // The last colour's class first: neighbouring pixels mostly share a class.
  std::uint32_t last_key = 0;
  int last_label = -1;
  for (int row = 0; row < img.height; ++row)
    for (int col = 0; col < img.width; ++col) {
      const unsigned char* p =
          &img.pixels[(static_cast<std::size_t>(row) * img.width + col) * img.channels];
      const std::uint32_t key = (p[0] << 16) | (p[1] << 8) | p[2];
      if (key != last_key || last_label < 0) {
        const auto it = by_color.find(key);
        if (it == by_color.end())
          throw Error(image_path + ": pixel (x " + std::to_string(col) + ", y " +
                      std::to_string(row) + ") has color " + ColorText(p) + " which no class in " +
                      path + " declares");
        last_key = key;
        last_label = it->second;
      }
      labels[static_cast<std::size_t>(row) * img.width + col] = last_label;
    }
  return FeatureMap::FromLabels(img.width, img.height, res, origin, std::move(classes),
                                std::move(labels));
}

FeatureMap ReadLayeredMap(const std::string& path, const YAML::Node& root, double res,
                          Origin origin) {
  const YAML::Node layers = root["layers"];
  if (!layers.IsSequence() || layers.size() == 0)
    throw Error(Where(path, layers) + ": 'layers' must be a non-empty list");
  std::vector<std::string> names;
  std::vector<Image> images;
  for (const auto& l : layers) {
    names.push_back(Get<std::string>(path, l, "name"));
    const std::string ip = Resolve(path, Get<std::string>(path, l, "image"));
    images.push_back(ReadImage(ip));
    if (images.back().width != images.front().width ||
        images.back().height != images.front().height)
      throw Error(ip + ": layer image size differs from the first layer's");
  }
  const int w = images.front().width, h = images.front().height;
  FeatureMap map(w, h, res, origin, names);
  for (std::size_t f = 0; f < images.size(); ++f)
    for (int i = 0; i < w * h; ++i)
      map.set_feature(static_cast<int>(f), i,
                      images[f].pixels[static_cast<std::size_t>(i) * images[f].channels] / 255.0f);
  if (root["obstacles"]) {
    const std::string op = Resolve(path, Get<std::string>(path, root, "obstacles"));
    const Image obs = ReadImage(op);
    if (obs.width != w || obs.height != h)
      throw Error(op + ": obstacle image size differs from the layers'");
    for (int i = 0; i < w * h; ++i)
      map.set_obstacle(i, obs.pixels[static_cast<std::size_t>(i) * obs.channels] > 127);
  }
  return map;
}

}  // namespace

std::vector<TerrainClass> ReadColorLegend(const std::string& path) {
  std::istringstream in(ReadText(path));
  std::string line;
  std::vector<TerrainClass> classes;
  for (int lineno = 1; std::getline(in, line); ++lineno) {
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream ls(line);
    std::string id;
    if (!(ls >> id)) continue;
    TerrainClass c;
    int r = -1, g = -1, b = -1;
    std::string extra;
    if (!(ls >> c.name >> r >> g >> b) || (ls >> extra) || r < 0 || r > 255 || g < 0 || g > 255 ||
        b < 0 || b > 255)
      throw Error(path + ":" + std::to_string(lineno) +
                  ": expected 'id name R G B' with components 0..255");
    c.color = {static_cast<std::uint8_t>(r), static_cast<std::uint8_t>(g),
               static_cast<std::uint8_t>(b)};
    classes.push_back(c);
  }
  if (classes.empty()) throw Error(path + ": legend has no class");
  return classes;
}

namespace {
// yaml-cpp keeps the first of two equal keys and says nothing: a second 'resolution' would be
// ignored silently. Every mapping is walked once.
void CheckNoDuplicateKeys(const std::string& path, const YAML::Node& node) {
  if (node.IsMap()) {
    std::set<std::string> keys;
    for (const auto& kv : node) {
      if (kv.first.IsScalar() && !keys.insert(kv.first.Scalar()).second)
        throw Error(Where(path, kv.first) + ": key '" + kv.first.Scalar().substr(0, 60) +
                    "' given twice");
      CheckNoDuplicateKeys(path, kv.second);
    }
  } else if (node.IsSequence()) {
    for (const auto& item : node) CheckNoDuplicateKeys(path, item);
  }
}
}  // namespace

FeatureMap ReadMap(const std::string& path) {
  const auto ext = fs::path(path).extension().string();
  if (ext == ".map") return ReadMovingAiMap(path);
  if (ext != ".yaml" && ext != ".yml")
    throw Error(path + ": unknown map format (expected .yaml, .yml or .map)");
  YAML::Node root;
  try {
    root = YAML::Load(ReadText(path));
  } catch (const YAML::Exception& e) {
    throw Error(path + ":" + std::to_string(e.mark.line + 1) + ": malformed YAML: " + e.msg);
  }
  if (!root.IsMap()) throw Error(path + ": expected a YAML mapping");
  CheckNoDuplicateKeys(path, root);
  {
    int kinds = 0;
    for (const char* k : {"classes", "legend", "layers"}) kinds += root[k] ? 1 : 0;
    if (kinds > 1)
      throw Error(path + ": give one of 'classes', 'legend' and 'layers', not several");
  }
  const double res = Get<double>(path, root, "resolution");
  if (!(res > 0.0) || !std::isfinite(res))
    throw Error(Where(path, root["resolution"]) + ": resolution must be positive");
  const YAML::Node on = root["origin"];
  if (!on || !on.IsSequence() || on.size() != 3)
    throw Error(Where(path, on ? on : root) + ": origin must be [x, y, yaw]");
  Origin origin;
  try {
    origin = {on[0].as<double>(), on[1].as<double>(), on[2].as<double>()};
  } catch (const YAML::Exception&) {
    throw Error(Where(path, on) + ": origin must be three numbers");
  }
  if (origin.yaw != 0.0) throw Error(Where(path, on) + ": origin yaw must be 0");
  try {
    if (root["layers"]) return ReadLayeredMap(path, root, res, origin);
    std::vector<TerrainClass> classes;
    if (root["classes"]) {
      const YAML::Node cn = root["classes"];
      if (!cn.IsSequence() || cn.size() == 0)
        throw Error(Where(path, cn) + ": 'classes' must be a non-empty list");
      for (const auto& c : cn) {
        TerrainClass t;
        t.name = Get<std::string>(path, c, "name");
        t.color = ParseColor(path, c["color"]);
        t.obstacle = c["obstacle"] ? Get<bool>(path, c, "obstacle") : false;
        classes.push_back(t);
      }
    } else if (root["legend"]) {
      classes = ReadColorLegend(Resolve(path, Get<std::string>(path, root, "legend")));
      if (root["obstacle_classes"]) {
        for (const auto& n : root["obstacle_classes"]) {
          const auto name = n.as<std::string>();
          bool found = false;
          for (auto& c : classes)
            if (c.name == name) c.obstacle = found = true;
          if (!found)
            throw Error(Where(path, n) + ": obstacle class '" + name + "' is not in the legend");
        }
      }
    } else {
      throw Error(path + ": expected 'classes', 'legend' or 'layers'");
    }
    return ReadLabelMap(path, root, res, origin, std::move(classes));
  } catch (const YAML::Exception& e) {
    throw Error(path + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

FeatureMap ReadMovingAiMap(const std::string& path) {
  const std::string text = ReadText(path);
  std::istringstream in(text);
  std::string line, key;
  int width = -1, height = -1, lineno = 0;
  bool body = false;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    key.clear();
    ls >> key;
    const std::string at = path + ":" + std::to_string(lineno);
    if (key == "map") {
      body = true;
      break;
    }
    if (key == "type") continue;
    if (key != "height" && key != "width")
      throw Error(at + ": unexpected header line '" + line.substr(0, 60) + "'");
    // A whole positive integer and nothing after it ("64.5" and "64 x" are errors).
    std::string value, rest;
    ls >> value >> rest;
    long v = 0;
    std::size_t used = 0;
    try {
      v = std::stol(value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (value.empty() || used != value.size() || !rest.empty() || v <= 0 || v > kMaxImageSide)
      throw Error(at + ": " + key + " must be a whole number from 1 to " +
                  std::to_string(kMaxImageSide) + ", got '" + line.substr(0, 60) + "'");
    (key == "height" ? height : width) = static_cast<int>(v);
  }
  if (width <= 0 || height <= 0) throw Error(path + ": missing or invalid width/height header");
  if (!body) throw Error(path + ": no 'map' line before the rows");
  if (static_cast<std::int64_t>(width) * height > kMaxImagePixels)
    throw Error(path + ": " + std::to_string(width) + " x " + std::to_string(height) +
                " cells, over the limit of " + std::to_string(kMaxImagePixels));
  // The rows must be there before anything is allocated for them.
  const std::size_t left = text.size() - std::min<std::size_t>(text.size(), in.tellg());
  if (left < static_cast<std::size_t>(width) * height)
    throw Error(path + ": the header says " + std::to_string(width) + " x " +
                std::to_string(height) + " cells but the file has only " + std::to_string(left) +
                " bytes of rows");
  std::vector<TerrainClass> classes = {{"ground", {200, 200, 200}, false, -1},
                                       {"swamp", {90, 110, 60}, false, -1},
                                       {"water", {40, 90, 200}, false, -1},
                                       {"tree", {0, 90, 0}, true, -1},
                                       {"out_of_bounds", {0, 0, 0}, true, -1}};
  std::vector<int> labels(static_cast<std::size_t>(width) * height);
  for (int row = 0; row < height; ++row) {
    ++lineno;
    if (!std::getline(in, line))
      throw Error(path + ":" + std::to_string(lineno) + ": expected " + std::to_string(height) +
                  " map rows, file ends after " + std::to_string(row));
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (static_cast<int>(line.size()) != width)
      throw Error(path + ":" + std::to_string(lineno) + ": row has " + std::to_string(line.size()) +
                  " characters, expected " + std::to_string(width));
    for (int col = 0; col < width; ++col) {
      int c;
      switch (line[col]) {
        case '.':
        case 'G':
          c = 0;
          break;
        case 'S':
          c = 1;
          break;
        case 'W':
          c = 2;
          break;
        case 'T':
          c = 3;
          break;
        case '@':
        case 'O':
          c = 4;
          break;
        default:
          throw Error(path + ":" + std::to_string(lineno) + ": column " + std::to_string(col + 1) +
                      ": unknown terrain character '" + std::string(1, line[col]) + "'");
      }
      labels[static_cast<std::size_t>(row) * width + col] = c;
    }
  }
  while (std::getline(in, line)) {
    ++lineno;
    if (line.find_first_not_of(" \t\r") != std::string::npos)
      throw Error(path + ":" + std::to_string(lineno) + ": a row past the header's height " +
                  std::to_string(height));
  }
  return FeatureMap::FromLabels(width, height, 1.0, Origin{}, std::move(classes),
                                std::move(labels));
}

void WriteMap(const FeatureMap& map, const std::string& prefix) {
  OutputBatch batch;  // the YAML and its images together
  const std::string base = fs::path(prefix).filename().string();
  std::ostringstream y;
  y.precision(17);
  const Origin& o = map.origin();
  y << "# rabrl semantic map (docs/formats.md)\n"
    << "resolution: " << map.resolution() << "\n"
    << "origin: [" << o.x << ", " << o.y << ", " << o.yaw << "]\n";
  if (map.has_labels()) {
    y << "image: " << base << ".png\n";
    y << "classes:\n";
    for (const auto& c : map.classes())
      y << "  - {name: " << c.name << ", color: [" << int(c.color[0]) << ", " << int(c.color[1])
        << ", " << int(c.color[2]) << "]" << (c.obstacle ? ", obstacle: true" : "") << "}\n";
    Image img{map.width(), map.height(), 3, {}};
    img.pixels.resize(static_cast<std::size_t>(map.num_cells()) * 3);
    for (int i = 0; i < map.num_cells(); ++i)
      for (int k = 0; k < 3; ++k) img.pixels[3 * i + k] = map.classes()[map.label(i)].color[k];
    WritePng(prefix + ".png", img);
  } else {
    y << "layers:\n";
    for (int f = 0; f < map.num_features(); ++f) {
      const std::string file = base + "_" + map.feature_names()[f] + ".png";
      y << "  - {name: " << map.feature_names()[f] << ", image: " << file << "}\n";
      Image img{map.width(), map.height(), 1, std::vector<unsigned char>(map.num_cells())};
      for (int i = 0; i < map.num_cells(); ++i)
        img.pixels[i] = static_cast<unsigned char>(std::lround(map.feature(f, i) * 255.0f));
      WritePng(fs::path(DirName(prefix)) / file, img);
    }
    y << "obstacles: " << base << "_obstacles.png\n";
    Image img{map.width(), map.height(), 1, std::vector<unsigned char>(map.num_cells())};
    for (int i = 0; i < map.num_cells(); ++i) img.pixels[i] = map.is_obstacle(i) ? 255 : 0;
    WritePng(prefix + "_obstacles.png", img);
  }
  WriteTextAtomic(prefix + ".yaml", y.str());
  batch.Commit();
}

}  // namespace rabrl::io
