// Path-CVaR planning against brute force: every simple path of small maps enumerated, its CVaR
// under the posterior computed directly, the least one compared with the planner's bounds.
#include "rabrl/cvar_planner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "rabrl/cost_distribution.h"
#include "rabrl/demonstration.h"
#include "rabrl/random.h"
#include "test_util.h"

namespace rabrl {
namespace {

// CVaR_a of costs c with probabilities p, by sorting (the worst 1 - a of the mass).
double DirectCvar(std::vector<double> c, std::vector<double> p, double a) {
  std::vector<std::size_t> order(c.size());
  for (std::size_t k = 0; k < c.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return c[x] > c[y]; });
  double mass = 0.0, sum = 0.0;
  for (std::size_t k : order) {
    const double take = std::min(p[k], 1.0 - a - mass);
    if (take <= 0) break;
    sum += take * c[k];
    mass += take;
  }
  return sum / (1.0 - a);
}

// C_k(xi) written out: sum over moves of length (1 or sqrt 2) x (r_max_k - w_k . phi + b).
std::vector<double> DirectCosts(const FeatureMap& m, const std::vector<std::vector<double>>& w,
                                const std::vector<int>& cells, double b) {
  std::vector<double> out;
  for (const auto& v : w) {
    double rmax = -1e300;
    for (int i = 0; i < m.num_cells(); ++i)
      if (!m.is_obstacle(i)) {
        double r = 0;
        for (int f = 0; f < m.num_features(); ++f) r += v[f] * m.feature(f, i);
        rmax = std::max(rmax, r);
      }
    double c = 0;
    for (std::size_t k = 1; k < cells.size(); ++k) {
      double r = 0;
      for (int f = 0; f < m.num_features(); ++f) r += v[f] * m.feature(f, cells[k]);
      c += StepLength(m.cell(cells[k - 1]), m.cell(cells[k])) * (rmax - r + b);
    }
    out.push_back(c);
  }
  return out;
}

TEST(CvarPlanner, BoundsHoldAgainstEveryPath) {
  Rng rng(4);
  int exact = 0, cases = 0;
  for (int trial = 0; trial < 25; ++trial) {
    std::vector<std::string> rows(3, std::string(4, '.'));
    for (auto& r : rows)
      for (char& ch : r) {
        const double u = rng.uniform();
        ch = u < 0.3 ? 'g' : u < 0.55 ? 'm' : u < 0.65 ? '#' : '.';
      }
    rows[0][0] = rows[2][3] = '.';
    const FeatureMap m = test::CharMap(rows);
    std::vector<std::vector<double>> w;
    std::vector<double> p;
    for (int k = 0; k < 6; ++k) {
      w.push_back({rng.uniform(-2, 1), rng.uniform(-2, 1), rng.uniform(-2, 1)});
      p.push_back(rng.uniform(0.05, 1));
    }
    double total = 0;
    for (double x : p) total += x;
    for (double& x : p) x /= total;
    // Every simple path from (0, 0) to (3, 2) with the planner's moves.
    const int start = 0, goal = m.index(3, 2);
    double best = 1e300;
    std::vector<int> path{start};
    std::vector<char> on(m.num_cells(), 0);
    on[start] = 1;
    std::function<void()> walk = [&] {
      const int at = path.back();
      if (at == goal) {
        best = std::min(best, DirectCvar(DirectCosts(m, w, path, 2.0), p, 0.8));
        return;
      }
      const Cell c = m.cell(at);
      for (int dr = -1; dr <= 1; ++dr)
        for (int dc = -1; dc <= 1; ++dc) {
          if (!dc && !dr) continue;
          const int nc = c.col + dc, nr = c.row + dr;
          if (!m.is_free(nc, nr) || on[m.index(nc, nr)]) continue;
          if (dc && dr && (!m.is_free(nc, c.row) || !m.is_free(c.col, nr))) continue;
          on[m.index(nc, nr)] = 1;
          path.push_back(m.index(nc, nr));
          walk();
          path.pop_back();
          on[m.index(nc, nr)] = 0;
        }
    };
    walk();
    if (best == 1e300) continue;  // no path
    ++cases;
    CvarPlanOptions o;
    o.alpha = 0.8;
    const CvarPlanResult r = PlanMinCvar(m, w, p, 2.0, {0, 0}, {3, 2}, o);
    EXPECT_NEAR(r.cvar, DirectCvar(DirectCosts(m, w, r.cells, 2.0), p, 0.8), 1e-9);
    EXPECT_LE(r.lower_bound, best + 1e-9) << trial;
    EXPECT_GE(r.cvar, best - 1e-9) << trial;
    EXPECT_GE(r.mixed_cvar, r.lower_bound - 1e-9) << trial;
    EXPECT_LE(r.mixed_cvar, r.cvar + 1e-9) << trial;
    exact += r.cvar <= best + 1e-9;
  }
  EXPECT_GE(cases, 15);
  std::printf("path CVaR: the least found in %d of %d cases\n", exact, cases);
  EXPECT_GE(exact, cases * 3 / 4);
}

TEST(CvarPlanner, RejectsBadOptions) {
  const FeatureMap m = test::CharMap({"...."});
  CvarPlanOptions o;
  o.alpha = 1.0;
  EXPECT_NE(test::ErrorOf([&] {
              PlanMinCvar(m, {{0, 0, 1}}, {1.0}, 2.0, {0, 0}, {3, 0}, o);
            }).find("[0, 1)"),
            std::string::npos);
}

}  // namespace
}  // namespace rabrl
