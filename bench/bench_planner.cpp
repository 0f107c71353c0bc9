// A* on every scenario of each MovingAI map (docs/benchmarks.md): queries per second and mean
// expansions; Dijkstra (CostToGo) on the same map as the in-process baseline.
#include <benchmark/benchmark.h>

#include <fstream>
#include <sstream>

#include "rabrl/io.h"
#include "rabrl/planner.h"

namespace {
struct Query {
  rabrl::Cell s, g;
};

void BM_MovingAi(benchmark::State& state, const std::string& name) {
  const std::string base = std::string(RABRL_DATA_DIR) + "/movingai/" + name;
  const rabrl::FeatureMap map = rabrl::io::ReadMap(base);
  const rabrl::Costmap cm = rabrl::UniformCostmap(map);
  std::vector<Query> qs;
  std::ifstream in(base + ".scen");
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    int b, w, h, sx, sy, gx, gy;
    std::string n;
    double opt;
    ls >> b >> n >> w >> h >> sx >> sy >> gx >> gy >> opt;
    qs.push_back({{sx, sy}, {gx, gy}});
  }
  const int threads = static_cast<int>(state.range(0));
  long expansions = 0, queries = 0;
  for (auto _ : state) {
    // One planner (with its own buffers) per thread; queries spread dynamically.
#pragma omp parallel num_threads(threads) reduction(+ : expansions, queries)
    {
      rabrl::AStarPlanner planner(cm);
#pragma omp for schedule(dynamic, 16)
      for (std::size_t i = 0; i < qs.size(); ++i) {
        expansions += planner.Plan(qs[i].s, qs[i].g).expansions;
        ++queries;
      }
    }
  }
  state.counters["queries"] = static_cast<double>(qs.size());
  state.counters["queries_per_s"] =
      benchmark::Counter(static_cast<double>(queries), benchmark::Counter::kIsRate);
  state.counters["mean_expansions"] = static_cast<double>(expansions) / queries;
  state.counters["threads"] = threads;
}
BENCHMARK_CAPTURE(BM_MovingAi, London_0_512, std::string("London_0_512.map"))
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kSecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_MovingAi, random512_10_1, std::string("random512-10-1.map"))
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kSecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_MovingAi, maze512_8_6, std::string("maze512-8-6.map"))
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kSecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_MovingAi, room_004, std::string("8room_004.map"))
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kSecond)
    ->Iterations(1);

void BM_DijkstraLondon(benchmark::State& state) {
  const rabrl::FeatureMap map =
      rabrl::io::ReadMap(std::string(RABRL_DATA_DIR) + "/movingai/London_0_512.map");
  const rabrl::Costmap cm = rabrl::UniformCostmap(map);
  for (auto _ : state) benchmark::DoNotOptimize(rabrl::CostToGo(cm, {130, 334}));
}
BENCHMARK(BM_DijkstraLondon)->Unit(benchmark::kMillisecond);
}  // namespace

BENCHMARK_MAIN();
