#include "test_util.h"

#include <Eigen/Dense>
#include <array>
#include <cstdio>
#include <filesystem>

#include "rabrl/error.h"

namespace rabrl::test {

std::vector<std::vector<Edge>> Moves(const FeatureMap& m, const std::vector<double>& w, double b) {
  auto reward = [&](int cell) {
    double r = 0;
    for (int k = 0; k < m.num_features(); ++k) r += w[k] * m.feature(k, cell);
    return r;
  };
  double rmax = -INFINITY;
  for (int i = 0; i < m.num_cells(); ++i)
    if (!m.is_obstacle(i)) rmax = std::max(rmax, reward(i));
  const double kappa = rmax + b;
  std::vector<std::vector<Edge>> out(m.num_cells());
  for (int i = 0; i < m.num_cells(); ++i) {
    if (m.is_obstacle(i)) continue;
    const Cell c = m.cell(i);
    for (int dr = -1; dr <= 1; ++dr)
      for (int dc = -1; dc <= 1; ++dc) {
        if (!dc && !dr) continue;
        if (!m.is_free(c.col + dc, c.row + dr)) continue;
        if (dc && dr && (!m.is_free(c.col + dc, c.row) || !m.is_free(c.col, c.row + dr))) continue;
        const int t = m.index(c.col + dc, c.row + dr);
        const double l = (dc && dr) ? std::sqrt(2.0) : 1.0;
        out[i].push_back({t, l * (kappa - reward(t))});
      }
  }
  return out;
}

// log Z(s, goal) for every cell from (I - M) z = b, z(goal) = 1.
std::vector<double> DenseLogZ(const FeatureMap& m, const std::vector<double>& w, double b, int goal,
                              double tau, const std::vector<char>& keep) {
  const auto moves = Moves(m, w, b);
  const int n = m.num_cells();
  auto kept = [&](int s) { return keep.empty() || keep[s]; };
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(n, n);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n);
  for (int s = 0; s < n; ++s) {
    if (s == goal || m.is_obstacle(s) || !kept(s)) {
      rhs[s] = s == goal ? 1.0 : 0.0;
      continue;
    }
    for (const Edge& e : moves[s])
      if (kept(e.to)) A(s, e.to) -= std::exp(-tau * e.cost);
  }
  const Eigen::VectorXd z = A.partialPivLu().solve(rhs);
  std::vector<double> out(n);
  for (int s = 0; s < n; ++s) out[s] = std::log(z[s]);
  return out;
}

std::vector<std::string> BlockTerrain(int n, double obstacles, Rng& rng) {
  std::vector<char> block((n / 8 + 1) * (n / 8 + 1));
  for (auto& b : block) b = "gm."[rng.below(3)];
  std::vector<std::string> rows(n, std::string(n, '.'));
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c)
      rows[r][c] =
          obstacles > 0.0 && rng.uniform() < obstacles ? '#' : block[(r / 8) * (n / 8 + 1) + c / 8];
  return rows;
}

FeatureMap CentreGoalBlockMap(int n, Rng& rng) {
  std::vector<std::string> rows = BlockTerrain(n, 0.2, rng);
  for (int r = n / 2 - 1; r <= n / 2 + 1; ++r) rows[r].replace(n / 2 - 1, 3, "...");
  return CharMap(rows);
}

std::vector<int> RandomPositions(const FeatureMap& m, const MotionGraph& g, const GoalOrder& order,
                                 Rng& rng, int count) {
  const int n = m.width();
  std::vector<int> out;
  while (static_cast<int>(out.size()) < count) {
    const int cell = m.index(static_cast<int>(rng.below(n)), static_cast<int>(rng.below(n)));
    if (m.is_obstacle(cell)) continue;
    const int p = order.pos_of_node[g.node_of_cell[cell]];
    if (p > 0) out.push_back(p);
  }
  return out;
}

FeatureMap CharMap(const std::vector<std::string>& rows, double resolution) {
  std::vector<TerrainClass> classes = {{"grass", {0, 128, 0}, false, -1},
                                       {"mud", {139, 69, 19}, false, -1},
                                       {"asphalt", {128, 128, 128}, false, -1},
                                       {"building", {0, 0, 0}, true, -1}};
  const int h = static_cast<int>(rows.size()), w = static_cast<int>(rows[0].size());
  std::vector<int> labels;
  for (const auto& r : rows)
    for (char c : r) labels.push_back(c == 'g' ? 0 : c == 'm' ? 1 : c == '.' ? 2 : 3);
  return FeatureMap::FromLabels(w, h, resolution, Origin{}, classes, labels);
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

std::string TempDir(const std::string& name) {
  const auto p = std::filesystem::temp_directory_path() / ("rabrl_test_" + name);
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

int Run(const std::string& command, std::string* output) {
  std::string out;
  FILE* f = popen((command + " 2>&1").c_str(), "r");
  if (!f) return -1;
  std::array<char, 4096> buf;
  std::size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), f)) > 0) out.append(buf.data(), n);
  const int status = pclose(f);
  if (output) *output = out;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace rabrl::test
