// Costmaps from the whole posterior (cost_distribution.h): the risk measures by hand on a small
// distribution, and a cell of `rabrl costmap --risk` against a direct computation from the
// posterior.csv that `rabrl learn` wrote.
#include "rabrl/cost_distribution.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "rabrl/io.h"
#include "test_util.h"

namespace rabrl {

namespace {

// posterior.csv as `rabrl learn` writes it for the small example, read here independently:
// the weights (grass, mud, asphalt) and the posterior of every row.
struct Table {
  std::vector<std::array<double, 3>> w;
  std::vector<double> post;
};
Table ReadTable(const std::string& path) {
  std::ifstream csv(path);
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line.rfind("grass,mud,asphalt,", 0), 0u) << line;
  Table t;
  while (std::getline(csv, line)) {
    std::stringstream ss(line);
    std::string f[7];
    for (auto& x : f) std::getline(ss, x, ',');
    t.w.push_back({std::stod(f[0]), std::stod(f[1]), std::stod(f[2])});
    t.post.push_back(std::stod(f[6]));
  }
  return t;
}

}  // namespace

TEST(CostDistribution, MeasuresByHand) {
  // Costs 1..4 with probabilities 0.1..0.4, and a cost of 100 with probability 0 (ignored).
  const std::vector<double> c = {3, 1, 100, 4, 2}, p = {0.3, 0.1, 0.0, 0.4, 0.2};
  auto risk = [&](const std::string& s) {
    RiskSpec spec;
    std::string e;
    EXPECT_TRUE(ParseRiskSpec(s, &spec, &e)) << s;
    return ApplyRisk(spec, c, p);
  };
  EXPECT_NEAR(risk("mean"), 3.0, 1e-12);
  EXPECT_NEAR(risk("var:0.5"), 3.0, 1e-12);  // cdf 0.1, 0.3, 0.6: the 0.5-quantile is 3
  EXPECT_NEAR(risk("var:0.95"), 4.0, 1e-12);
  EXPECT_NEAR(risk("cvar:0.5"), (0.1 * 3 + 0.4 * 4) / 0.5, 1e-12);  // the worst half
  EXPECT_NEAR(risk("cvar:0.9"), 4.0, 1e-12);
  EXPECT_NEAR(risk("cvar:0"), 3.0, 1e-12);            // the whole distribution: the mean
  EXPECT_NEAR(risk("mean-std:1"), 3.0 + 1.0, 1e-12);  // variance 0.4 + 0.2 + 0 + 0.4 = 1
  EXPECT_NEAR(risk("worst"), 4.0, 1e-12);
  RiskSpec spec;
  std::string e;
  for (const char* bad : {"cvar:1", "var:-0.1", "mean-std:-1", "cvar", "median", "cvar:0.9x"})
    EXPECT_FALSE(ParseRiskSpec(bad, &spec, &e)) << bad;
}

TEST(CostDistribution, CostmapCellFromPosteriorCsv) {
  const std::string dir = test::TempDir("risk_cli");
  const std::string map = std::string(RABRL_SOURCE_DIR) + "/examples/small/map.yaml";
  const std::string demos = std::string(RABRL_SOURCE_DIR) + "/examples/small/demos.csv";
  ASSERT_EQ(test::Run(std::string(RABRL_BINARY) + " --quiet learn --map " + map + " --demos " +
                      demos + " --out " + dir + "/m"),
            0);
  const Table table = ReadTable(dir + "/m/posterior.csv");
  const auto& w = table.w;
  const auto& post = table.post;
  const FeatureMap m = io::ReadMap(map);  // every class is present: r_max = max of the weights
  for (const char* spec : {"cvar:0.9", "var:0.95", "mean-std:1", "mean", "worst"}) {
    ASSERT_EQ(test::Run(std::string(RABRL_BINARY) + " costmap --map " + map + " --model " + dir +
                        "/m/model.json --risk " + spec + " --out " + dir + "/c"),
              0)
        << spec;
    const Costmap cm = io::ReadCostmap(dir + "/c.npy");
    for (int k = 0; k < 3; ++k) {
      // Costs of class k per vector: max_j w_j - w_k + b, sorted with their probabilities.
      std::vector<std::pair<double, double>> d;
      for (std::size_t i = 0; i < w.size(); ++i)
        if (post[i] > 0.0)
          d.push_back({std::max({w[i][0], w[i][1], w[i][2]}) - w[i][k] + 2.0, post[i]});
      std::sort(d.begin(), d.end());
      double mean = 0.0, sq = 0.0, total = 0.0;
      for (auto [c, p] : d) mean += c * p, sq += c * c * p, total += p;
      mean /= total;
      double want = mean;
      const std::string s = spec;
      if (s == "worst") want = d.back().first;
      if (s == "mean-std:1") want = mean + std::sqrt(std::max(0.0, sq / total - mean * mean));
      if (s == "var:0.95" || s == "cvar:0.9") {
        const double a = s == "var:0.95" ? 0.95 : 0.9;
        double cdf = 0.0, tail = 0.0;
        bool found = false;
        for (auto [c, p] : d) {
          const double q = p / total;
          if (!found && cdf + q >= a - 1e-15) {
            if (s == "var:0.95") want = c;
            found = true;
          }
          tail += c * std::min(q, std::max(0.0, cdf + q - a));
          cdf += q;
        }
        if (s == "cvar:0.9") want = tail / (1.0 - a);
      }
      // A cell of class k (the .npy holds float32).
      int cell = -1;
      for (int i = 0; i < m.num_cells() && cell < 0; ++i)
        if (!m.is_obstacle(i) && m.feature(k, i) == 1.0f) cell = i;
      ASSERT_GE(cell, 0);
      EXPECT_NEAR(cm.cost[cell], want, 1e-6 * want) << spec << " class " << k;
    }
  }
}

// `rabrl uncertainty`: a cell's cost sd against a direct computation from posterior.csv, and its
// entropy against model.json's per-feature entropy of its class; obstacles lethal in both.
TEST(CostDistribution, UncertaintyMapsFromPosteriorCsvAndModelJson) {
  const std::string dir = test::TempDir("uncertainty_cli");
  const std::string map = std::string(RABRL_SOURCE_DIR) + "/examples/small/map.yaml";
  const std::string demos = std::string(RABRL_SOURCE_DIR) + "/examples/small/demos.csv";
  ASSERT_EQ(test::Run(std::string(RABRL_BINARY) + " --quiet learn --map " + map + " --demos " +
                      demos + " --out " + dir + "/m"),
            0);
  std::string out;
  ASSERT_EQ(test::Run(std::string(RABRL_BINARY) + " uncertainty --map " + map + " --model " + dir +
                          "/m/model.json --out " + dir + "/u/small",
                      &out),
            0)
      << out;
  const Table table = ReadTable(dir + "/m/posterior.csv");
  const auto& w = table.w;
  const auto& post = table.post;
  const auto model = nlohmann::json::parse(std::ifstream(dir + "/m/model.json"));
  const FeatureMap m = io::ReadMap(map);
  const Costmap sd = io::ReadCostmap(dir + "/u/small_std.npy");
  const Costmap h = io::ReadCostmap(dir + "/u/small_entropy.npy");
  const char* names[3] = {"grass", "mud", "asphalt"};
  for (int k = 0; k < 3; ++k) {
    double mean = 0.0, sq = 0.0;
    for (std::size_t i = 0; i < w.size(); ++i) {
      const double c = std::max({w[i][0], w[i][1], w[i][2]}) - w[i][k] + 2.0;
      mean += post[i] * c;
      sq += post[i] * c * c;
    }
    const double want = std::sqrt(std::max(0.0, sq - mean * mean));
    int cell = -1;
    for (int i = 0; i < m.num_cells() && cell < 0; ++i)
      if (!m.is_obstacle(i) && m.feature(k, i) == 1.0f) cell = i;
    ASSERT_GE(cell, 0);
    EXPECT_NEAR(sd.cost[cell], want, 1e-6 * want + 1e-9) << names[k];
    EXPECT_NEAR(h.cost[cell], model["per_feature"][names[k]]["entropy"].get<double>(), 1e-6)
        << names[k];
  }
  for (int i = 0; i < m.num_cells(); ++i)
    if (m.is_obstacle(i)) {
      EXPECT_TRUE(sd.is_lethal(i));
      EXPECT_TRUE(h.is_lethal(i));
    }
  // A MaxEnt model has no entropies: one line naming the file.
  ASSERT_EQ(test::Run(std::string(RABRL_BINARY) + " --quiet learn --method maxent --map " + map +
                      " --demos " + demos + " --out " + dir + "/x"),
            0);
  EXPECT_NE(test::Run(std::string(RABRL_BINARY) + " uncertainty --map " + map + " --model " + dir +
                          "/x/model.json --out " + dir + "/v/x",
                      &out),
            0);
  EXPECT_NE(out.find("model.json: no entropy for feature"), std::string::npos) << out;
}

// Mixed features: the phi-weighted mean of the features' entropies.
TEST(CostDistribution, CellEntropyOfMixedFeatures) {
  FeatureMap m(2, 1, 1.0, {}, {"a", "b"});
  m.set_feature(0, 0, 0.25f);
  m.set_feature(1, 0, 0.75f);
  const Costmap h = CellEntropyMap(m, {0.2, 1.0});
  EXPECT_NEAR(h.cost[0], (0.25 * 0.2 + 0.75 * 1.0) / 1.0, 1e-7);
  EXPECT_EQ(h.cost[1], 0.0);  // no features
}

// evaluate --model: the path's cost under the posterior (mean, std, VaR, CVaR) against a direct
// computation from posterior.csv and the path's cells.
TEST(CostDistribution, PathCostDistributionFromPosteriorCsv) {
  const std::string dir = test::TempDir("risk_path");
  const std::string map = std::string(RABRL_SOURCE_DIR) + "/examples/small/map.yaml";
  const std::string demos = std::string(RABRL_SOURCE_DIR) + "/examples/small/demos.csv";
  const std::string bin = RABRL_BINARY;
  ASSERT_EQ(
      test::Run(bin + " --quiet learn --map " + map + " --demos " + demos + " --out " + dir + "/m"),
      0);
  ASSERT_EQ(test::Run(bin + " plan --map " + map +
                      " --weights grass=0,mud=-1,asphalt=1 --start "
                      "1,1 --goal 19,14 --out " +
                      dir + "/p.csv"),
            0);
  std::string out;
  ASSERT_EQ(test::Run(bin + " evaluate --map " + map + " --path " + dir + "/p.csv --model " + dir +
                          "/m/model.json",
                      &out),
            0)
      << out;
  auto field = [&](const std::string& key) {
    const auto at = out.find(key + ": ");
    EXPECT_NE(at, std::string::npos) << key;
    return std::stod(out.substr(at + key.size() + 2));
  };
  const FeatureMap m = io::ReadMap(map);
  std::vector<int> cells;
  {
    std::ifstream csv(dir + "/p.csv");
    std::string line;
    std::getline(csv, line);  // demo,step,col,row,x,y
    while (std::getline(csv, line)) {
      std::stringstream ss(line);
      std::string f[6];
      for (auto& x : f) std::getline(ss, x, ',');
      cells.push_back(m.index(std::stoi(f[2]), std::stoi(f[3])));
    }
  }
  std::ifstream csv(dir + "/m/posterior.csv");
  std::string line;
  std::getline(csv, line);
  std::vector<std::pair<double, double>> d;  // (path cost, posterior)
  while (std::getline(csv, line)) {
    std::stringstream ss(line);
    std::string f[7];
    for (auto& x : f) std::getline(ss, x, ',');
    const double w[3] = {std::stod(f[0]), std::stod(f[1]), std::stod(f[2])};
    const double p = std::stod(f[6]);
    if (p == 0.0) continue;
    const double top = std::max({w[0], w[1], w[2]});
    double c = 0.0;
    for (std::size_t k = 1; k < cells.size(); ++k) {
      const Cell a = m.cell(cells[k - 1]), b = m.cell(cells[k]);
      int cls = 0;
      while (m.feature(cls, cells[k]) != 1.0f) ++cls;
      c += (a.col != b.col && a.row != b.row ? std::sqrt(2.0) : 1.0) * (top - w[cls] + 2.0);
    }
    d.push_back({c, p});
  }
  std::sort(d.begin(), d.end());
  double mean = 0.0, sq = 0.0, total = 0.0;
  for (auto [c, p] : d) mean += c * p, sq += c * c * p, total += p;
  mean /= total;
  EXPECT_NEAR(field("cost_mean"), mean, 1e-5);
  EXPECT_NEAR(field("cost_std"), std::sqrt(sq / total - mean * mean), 1e-5);
  double cdf = 0.0, tail = 0.0;
  for (auto [c, p] : d) {
    tail += c * std::min(p / total, std::max(0.0, cdf + p / total - 0.9));
    cdf += p / total;
  }
  EXPECT_NEAR(field("cost_cvar_0.9"), tail / 0.1, 1e-5);
}

}  // namespace rabrl
