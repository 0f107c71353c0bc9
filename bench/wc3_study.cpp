// The model issue's study on real terrain nobody tuned for: Warcraft III maps (MovingAI format)
// with swamp as the class never seen in training.
//   wc3_study [--seed S] MAP.map ...
// Per map: a training rectangle without swamp (96 x 96 cells, the candidate with the most
// water among those with >= 60% free cells), five demonstrations there (A* paths between seeded
// free cells >= 40 cells apart under the "true" preference ground 1, water -1, swamp -2, base
// cost 2), RABRL (modified uniform prior, every default) and MaxEnt IRL (defaults, tau learned)
// on the training map, then 20 seeded test pairs on the whole map whose straight line crosses
// at least 5 swamp cells, planned with A* on each model's costmap. Prints a markdown table:
// mean swamp fraction of the paths (the paper's risk) and length, per model.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include "rabrl/costmap.h"
#include "rabrl/error.h"
#include "rabrl/io.h"
#include "rabrl/maxent_irl.h"
#include "rabrl/planner.h"
#include "rabrl/posterior.h"
#include "rabrl/random.h"
#include "rabrl/risk.h"

using namespace rabrl;

namespace {

constexpr int kSide = 96;

struct Rect {
  int col = -1, row = -1;
};

// The training rectangle: no swamp, >= 60% free, most water.
Rect PickTraining(const FeatureMap& m) {
  const int swamp = 1, water = 2;
  Rect best;
  long best_water = -1;
  for (int r = 0; r + kSide <= m.height(); r += 16)
    for (int c = 0; c + kSide <= m.width(); c += 16) {
      long free = 0, wat = 0, sw = 0;
      for (int y = r; y < r + kSide; ++y)
        for (int x = c; x < c + kSide; ++x) {
          const int l = m.label(m.index(x, y));
          free += !m.is_obstacle(m.index(x, y));
          wat += l == water;
          sw += l == swamp;
        }
      if (sw == 0 && free >= 0.6 * kSide * kSide && wat > best_water) {
        best_water = wat;
        best = {c, r};
      }
    }
  if (best.col < 0) throw Error("no training rectangle without swamp");
  return best;
}

FeatureMap Crop(const FeatureMap& m, Rect t) {
  std::vector<int> labels;
  for (int y = t.row; y < t.row + kSide; ++y)
    for (int x = t.col; x < t.col + kSide; ++x) labels.push_back(m.label(m.index(x, y)));
  return FeatureMap::FromLabels(kSide, kSide, m.resolution(), Origin{}, m.classes(), labels);
}

Cell RandomFree(const FeatureMap& m, Rng& rng) {
  for (;;) {
    const Cell c{static_cast<int>(rng.below(m.width())), static_cast<int>(rng.below(m.height()))};
    if (!m.is_obstacle(m.index(c))) return c;
  }
}

int SwampOnLine(const FeatureMap& m, Cell a, Cell b) {
  const int n = std::max(std::abs(a.col - b.col), std::abs(a.row - b.row));
  int count = 0;
  for (int i = 0; i <= n; ++i) {
    const int x = static_cast<int>(std::lround(a.col + (b.col - a.col) * double(i) / n));
    const int y = static_cast<int>(std::lround(a.row + (b.row - a.row) * double(i) / n));
    count += m.label(m.index(x, y)) == 1;
  }
  return count;
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t seed = 1;
  std::vector<std::string> maps;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--seed") && i + 1 < argc)
      seed = std::stoull(argv[++i]);
    else
      maps.push_back(argv[i]);
  }
  if (maps.empty()) {
    std::fprintf(stderr, "usage: wc3_study [--seed S] MAP.map ...\n");
    return 2;
  }
  std::printf(
      "| map | training rect (col,row) | RABRL weights (ground, swamp, water) | H(swamp) | tau "
      "median | MaxEnt weights | RABRL swamp | MaxEnt swamp | RABRL length (cells) | MaxEnt "
      "length (cells) |\n|---|---|---|---|---|---|---|---|---|---|\n");
  int fewer = 0, total = 0;
  try {
    for (const auto& path : maps) {
      const FeatureMap full = io::ReadMap(path);
      const Rect rect = PickTraining(full);
      const FeatureMap train = Crop(full, rect);
      const std::vector<double> truth = {1.0, -2.0, -1.0};  // ground, swamp, water
      Rng rng(seed);
      std::vector<Demonstration> demos;
      {
        const Costmap cm = MakeCostmap(train, truth, 2.0);
        AStarPlanner planner(cm);
        while (demos.size() < 5) {
          const Cell a = RandomFree(train, rng), b = RandomFree(train, rng);
          if (std::hypot(a.col - b.col, a.row - b.row) < 40) continue;
          try {
            std::string name = "d";
            name += std::to_string(demos.size());
            demos.push_back({name, planner.Plan(a, b).cells});
          } catch (const Error&) {  // unreachable pair: draw again
          }
        }
      }
      const RobotModel model(train, SolverOptions{});
      PosteriorOptions po;
      po.threads = 2;
      const Posterior post = ComputePosterior(model, demos, po);
      MaxEntIrlOptions mo;
      mo.threads = 2;
      const auto fit = FitMaxEntIrl(model, demos, mo);
      const Costmap cr = MakeCostmap(full, post.selected, 2.0);
      const Costmap cx = MakeCostmap(full, fit.weights, 2.0);
      const Costmap cu = UniformCostmap(full);
      AStarPlanner pr(cr), px(cx), pu(cu);
      double risk_r = 0, risk_x = 0, len_r = 0, len_x = 0;
      int pairs = 0, tries = 0;
      while (pairs < 20 && ++tries < 20000) {
        const Cell a = RandomFree(full, rng), b = RandomFree(full, rng);
        if (SwampOnLine(full, a, b) < 5) continue;
        try {
          pu.Plan(a, b);
        } catch (const Error&) {
          continue;
        }
        const auto r = pr.Plan(a, b), x = px.Plan(a, b);
        risk_r += Risk(full, r.cells, "swamp");
        risk_x += Risk(full, x.cells, "swamp");
        len_r += r.cells.size();
        len_x += x.cells.size();
        ++pairs;
      }
      if (pairs == 0) throw Error(path + ": no test pair crosses swamp");
      auto w3 = [](const std::vector<double>& w) {
        char b[96];
        std::snprintf(b, sizeof b, "%.2f, %.2f, %.2f", w[0], w[1], w[2]);
        return std::string(b);
      };
      const std::string name = path.substr(path.find_last_of('/') + 1);
      std::printf("| %s | (%d,%d) | %s | %.3f | %.3g | %s | %.4f | %.4f | %.1f | %.1f |\n",
                  name.c_str(), rect.col, rect.row, w3(post.selected).c_str(),
                  post.uncertainty[1].entropy, post.tau.median, w3(fit.weights).c_str(),
                  risk_r / pairs, risk_x / pairs, len_r / pairs, len_x / pairs);
      fewer += risk_r < risk_x;
      ++total;
      std::fflush(stdout);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "wc3_study: %s\n", e.what());
    return 1;
  }
  std::printf("\nRABRL (uniform prior) crosses less swamp than MaxEnt IRL on %d of %d maps.\n",
              fewer, total);
  return 0;
}
