// An in-process mutation fuzzer for every reader (docs/security.md): seed files from examples/
// and ones written here, mutated by a seeded generator (bit flips, interesting bytes, inserted,
// deleted and duplicated ranges, extreme numbers, truncation, PNGs with their CRCs fixed up so
// that the decoder sees the damage). Every mutated input must be read or refused with
// rabrl::Error: any other exception, a crash or a sanitizer report (`make sanitize`) fails.
// RABRL_FUZZ_ITERATIONS sets the mutations per reader (default 300; `make fuzz` runs 20000);
// a failing input is saved under the build tree as fuzz_failure_<reader>.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>

#include "rabrl/costmap.h"
#include "rabrl/error.h"
#include "rabrl/io.h"
#include "rabrl/random.h"
#include "test_util.h"

namespace rabrl {
namespace {
namespace fs = std::filesystem;
const std::string kSmall = std::string(RABRL_SOURCE_DIR) + "/examples/small";

std::string Slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}
void Spit(const std::string& p, const std::string& b) { std::ofstream(p, std::ios::binary) << b; }

int Iterations() {
  const char* e = std::getenv("RABRL_FUZZ_ITERATIONS");
  return e ? std::max(1, std::atoi(e)) : 300;
}

std::uint32_t Crc32(const std::string& s, std::size_t at, std::size_t n) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = at; i < at + n; ++i) {
    c ^= static_cast<unsigned char>(s[i]);
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
  }
  return c ^ 0xFFFFFFFFu;
}

// Recomputes every well-formed chunk's CRC (so that damage inside a chunk reaches the decoder).
void FixPngCrcs(std::string& s) {
  std::size_t at = 8;
  while (at + 12 <= s.size()) {
    const auto b = [&](std::size_t i) {
      return static_cast<std::uint32_t>(static_cast<unsigned char>(s[i]));
    };
    const std::uint32_t len = (b(at) << 24) | (b(at + 1) << 16) | (b(at + 2) << 8) | b(at + 3);
    if (len > s.size() - at - 12) return;
    const std::uint32_t c = Crc32(s, at + 4, len + 4);
    for (int k = 0; k < 4; ++k) s[at + 8 + len + k] = static_cast<char>(c >> (24 - 8 * k));
    at += 12 + len;
  }
}

std::string Mutate(std::string s, Rng& rng) {
  static const char* kNumbers[] = {"0",   "-1",         "1e309",       "-1e309", "nan",
                                   "inf", "2147483648", "99999999999", "64.5",   "1e-320",
                                   "-0",  "",           "4294967296"};
  static const char kBytes[] = {'\0', '\n', '\r', ',',    '-',    '.', ':',  '[',
                                '{',  '#',  '9',  '\xff', '\x80', ' ', '\'', '"'};
  const int steps = 1 + static_cast<int>(rng.below(4));
  for (int k = 0; k < steps; ++k) {
    const std::size_t n = s.size();
    const std::size_t at = n ? rng.below(n) : 0;
    switch (rng.below(8)) {
      case 0:
        if (n) s[at] = static_cast<char>(s[at] ^ (1u << rng.below(8)));
        break;
      case 1:
        if (n) s[at] = kBytes[rng.below(sizeof kBytes)];
        break;
      case 2:
        s.insert(at, std::string(1 + rng.below(8), kBytes[rng.below(sizeof kBytes)]));
        break;
      case 3:
        if (n) s.erase(at, 1 + rng.below(std::min<std::size_t>(n - at, 64)));
        break;
      case 4:
        if (n)
          s.insert(rng.below(n), s.substr(at, 1 + rng.below(std::min<std::size_t>(n - at, 256))));
        break;
      case 5: {  // a run of digits replaced by an extreme number
        std::size_t a = s.find_first_of("0123456789", at);
        if (a == std::string::npos) break;
        std::size_t b = s.find_first_not_of("0123456789.eE-", a);
        s.replace(a, (b == std::string::npos ? s.size() : b) - a,
                  kNumbers[rng.below(std::size(kNumbers))]);
        break;
      }
      case 6:
        s.resize(at);
        break;
      default:
        if (n) s[at] = static_cast<char>(rng.below(256));
    }
  }
  return s;
}

struct Target {
  std::string name;
  std::string seed_path;  // the file that is mutated (in the fuzz folder)
  std::function<void(const std::string&)> read;
  bool png = false;
};

void Fuzz(const Target& t, std::uint64_t seed) {
  const std::string seed_bytes = Slurp(t.seed_path);
  ASSERT_FALSE(seed_bytes.empty()) << t.seed_path;
  ASSERT_NO_THROW(t.read(t.seed_path)) << t.name << ": the seed itself must read";
  Rng rng(seed);
  const int n = Iterations();
  int refused = 0;
  for (int i = 0; i < n; ++i) {
    std::string m = Mutate(seed_bytes, rng);
    if (t.png && rng.below(2) == 0) FixPngCrcs(m);
    Spit(t.seed_path, m);
    try {
      t.read(t.seed_path);
    } catch (const Error&) {
      ++refused;
    } catch (const std::exception& e) {
      const std::string keep = std::string(RABRL_BINARY_DIR) + "/fuzz_failure_" + t.name;
      Spit(keep, m);
      FAIL() << t.name << ": mutation " << i << " threw " << typeid(e).name() << " (" << e.what()
             << ") instead of rabrl::Error; input saved as " << keep;
    }
  }
  Spit(t.seed_path, seed_bytes);
  // Most mutations are refused; some read (a comment changed, a weight within range).
  EXPECT_GT(refused, 0) << t.name;
}

}  // namespace

TEST(FuzzReaders, EveryReaderReadsOrRefusesMutatedInputs) {
  const std::string dir = test::TempDir("fuzz");
  // Seeds: the example map (YAML with classes, its label PNG), its demonstrations, a layered
  // map, a legend, a MovingAI map, a path CSV, a costmap (YAML and NPY), a model.json.
  fs::copy_file(kSmall + "/map.yaml", dir + "/map.yaml");
  fs::copy_file(kSmall + "/map.png", dir + "/map.png");
  fs::copy_file(kSmall + "/demos.csv", dir + "/demos.csv");
  const FeatureMap small = io::ReadMap(dir + "/map.yaml");
  FeatureMap layered(5, 4, 0.5, Origin{}, {"slope", "roughness"});
  for (int i = 0; i < layered.num_cells(); ++i) {
    layered.set_feature(0, i, 0.1f * static_cast<float>(i % 5));
    layered.set_feature(1, i, 0.2f * static_cast<float>(i / 5));
  }
  layered.set_obstacle(7, true);
  io::WriteMap(layered, dir + "/layers");
  Spit(dir + "/legend.txt",
       "# id name R G B\n1 grass 0 128 0\n2 mud 139 69 19\n3 asphalt 128 128 128\n");
  Spit(dir + "/m.map", "type octile\nheight 4\nwidth 6\nmap\n......\n.@@.T.\n..SSW.\n......\n");
  io::WritePaths(dir + "/path.csv", small, io::ReadDemonstrations(dir + "/demos.csv", small));
  Costmap cm = MakeCostmap(small, {-1.0, -2.0, 1.0});
  io::WriteCostmap(cm, dir + "/cost");
  Spit(dir + "/model.json",
       R"({"features": ["grass", "mud", "asphalt"], "weights": [-1.0, -2.0, 0.99],
           "settings": {"base_cost": 2.0}, "per_feature": {"mud": {"rule": "lowest"}}})");
  const std::vector<Target> targets = {
      {"map_yaml", dir + "/map.yaml", [](const std::string& p) { io::ReadMap(p); }},
      {"label_png", dir + "/map.png", [&](const std::string&) { io::ReadMap(dir + "/map.yaml"); },
       true},
      {"layers_yaml", dir + "/layers.yaml", [](const std::string& p) { io::ReadMap(p); }},
      {"legend", dir + "/legend.txt", [](const std::string& p) { io::ReadColorLegend(p); }},
      {"movingai", dir + "/m.map", [](const std::string& p) { io::ReadMap(p); }},
      {"demos_csv", dir + "/demos.csv",
       [&](const std::string& p) { io::ReadDemonstrations(p, small); }},
      {"path_csv", dir + "/path.csv", [&](const std::string& p) { io::ReadPaths(p, small); }},
      {"costmap_npy", dir + "/cost.npy", [](const std::string& p) { io::ReadCostmap(p); }},
      {"model_json", dir + "/model.json", [](const std::string& p) { io::ReadModelWeights(p); }},
  };
  std::uint64_t seed = 1;
  for (const auto& t : targets) {
    SCOPED_TRACE(t.name);
    Fuzz(t, seed++);
  }
}

}  // namespace rabrl
