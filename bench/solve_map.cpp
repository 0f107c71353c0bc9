// One soft value iteration solve on a map file, for bench/reference/compare.py:
//   solve_map MAP GOAL_COL GOAL_ROW w1,w2,... [schedule [threads [relax]]]
// prints seconds, sweeps and V at every cell listed on stdin ("col row" lines).
#include <chrono>
#include <cstdio>
#include <iostream>

#include "rabrl/error.h"
#include "rabrl/io.h"
#include "rabrl/robot_model.h"

int main(int argc, char** argv) {
  if (argc < 5) {
    std::fprintf(stderr,
                 "usage: solve_map MAP GOAL_COL GOAL_ROW w1,w2,... [schedule [threads [relax]]]\n");
    return 2;
  }
  try {
    const rabrl::FeatureMap map = rabrl::io::ReadMap(argv[1]);
    rabrl::SolverOptions o;
    if (argc > 5 && !rabrl::StringToSweepSchedule(argv[5], &o.schedule))
      throw rabrl::Error("bad schedule");
    if (argc > 6) o.threads = std::atoi(argv[6]);
    if (argc > 7) o.adaptive_relaxation = std::atoi(argv[7]) != 0;  // 0: plain Gauss-Seidel
    const rabrl::RobotModel model(map, o);
    const int goal = map.index(std::atoi(argv[2]), std::atoi(argv[3]));
    const auto w = rabrl::io::ParseNumberList(argv[4], "weights");
    auto order = model.Order(goal);  // per goal, shared by all vectors: not timed
    rabrl::SoftValues sv;
    const auto t0 = std::chrono::steady_clock::now();
    model.solver().Solve(order, w, &sv);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("seconds %.6f\nsweeps %d\n", s, sv.summary.sweeps);
    int c, r;
    while (std::cin >> c >> r)
      std::printf("V %d %d %.10f\n", c, r,
                  sv.ValueAtNode(model.graph().node_of_cell[map.index(c, r)]));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "solve_map: %s\n", e.what());
    return 1;
  }
  return 0;
}
