// Solver benchmarks (docs/benchmarks.md): one solve on random terrain maps, the sweep schedules
// side by side, the exp/log-sum-exp kernels alone, and the posterior workload (64 vectors x 5
// goals on 512^2) batched against vector-by-vector.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>

#include "rabrl/posterior.h"
#include "rabrl/random.h"
#include "rabrl/robot_model.h"
#include "rabrl/vector_math.h"
#include "random_terrain.h"

namespace rabrl {
namespace {

using bench::RandomTerrain;

struct Fixture {
  FeatureMap map;
  std::unique_ptr<RobotModel> model;
};

Fixture& Get(int n, SweepSchedule s) {
  static std::map<std::pair<int, int>, std::unique_ptr<Fixture>> cache;
  auto& f = cache[{n, static_cast<int>(s)}];
  if (!f) {
    f = std::make_unique<Fixture>();
    f->map = RandomTerrain(n, 42);
    SolverOptions o;
    o.schedule = s;
    f->model = std::make_unique<RobotModel>(f->map, o);
  }
  return *f;
}

void BM_Solve(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const auto sched = static_cast<SweepSchedule>(state.range(1));
  Fixture& f = Get(n, sched);
  const int goal = f.map.index(n / 2, n / 2);
  auto order = f.model->Order(goal);
  SoftValues sv;
  long updates = 0;
  for (auto _ : state) {
    f.model->solver().Solve(order, {-1.0, -2.0, 0.5}, &sv);
    updates += static_cast<long>(sv.summary.sweeps) * order->size();
  }
  state.counters["sweeps"] = sv.summary.sweeps;
  state.counters["cell_updates_per_s"] =
      benchmark::Counter(static_cast<double>(updates), benchmark::Counter::kIsRate);
  state.SetLabel(SweepScheduleToString(sched));
}
BENCHMARK(BM_Solve)
    ->ArgsProduct({{256, 512, 1024}, {static_cast<int>(SweepSchedule::kForward)}})
    ->Args({256, static_cast<int>(SweepSchedule::kAlternating)})
    ->Args({256, static_cast<int>(SweepSchedule::kJacobi)})
    ->Args({512, static_cast<int>(SweepSchedule::kAlternating)})
    ->Unit(benchmark::kMillisecond);

void BM_SolveThreads(benchmark::State& state) {
  // One solve split over SolverOptions::threads ranges of positions (1: the plain sweep).
  const int n = static_cast<int>(state.range(0));
  Fixture& f = Get(n, SweepSchedule::kForward);
  SolverOptions o;
  o.threads = static_cast<int>(state.range(1));
  const RobotModel model(f.map, o);
  auto order = model.Order(f.map.index(n / 2, n / 2));
  SoftValues sv;
  for (auto _ : state) model.solver().Solve(order, {-1.0, -2.0, 0.5}, &sv);
  state.counters["sweeps"] = sv.summary.sweeps;
  state.SetLabel("threads=" + std::to_string(o.threads));
}
BENCHMARK(BM_SolveThreads)->ArgsProduct({{256, 512, 1024}, {1, 2}})->Unit(benchmark::kMillisecond);

void BM_SolveBatch(benchmark::State& state) {
  // kBatchLanes reward vectors toward one goal in SIMD lanes; time per vector.
  const int n = static_cast<int>(state.range(0));
  Fixture& f = Get(n, SweepSchedule::kForward);
  const int goal = f.map.index(n / 2, n / 2);
  auto order = f.model->Order(goal);
  std::vector<std::vector<double>> ws;
  for (int k = 0; k < SoftValueSolver::kBatchLanes; ++k)
    ws.push_back({-1.0 - 0.05 * k, -2.0 + 0.1 * k, 0.5});
  std::vector<SoftValues> svs;
  long updates = 0, sweeps = 0;
  for (auto _ : state) {
    f.model->solver().SolveBatch(order, ws, &svs);
    for (const auto& sv : svs) sweeps += sv.summary.sweeps;
    updates += static_cast<long>(svs[0].summary.sweeps) * order->size() * svs.size();
  }
  state.counters["mean_sweeps"] = static_cast<double>(sweeps) / (state.iterations() * svs.size());
  state.counters["ms_per_vector"] =
      benchmark::Counter(static_cast<double>(state.iterations() * svs.size()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["cell_updates_per_s"] =
      benchmark::Counter(static_cast<double>(updates), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SolveBatch)->Arg(256)->Arg(512)->Unit(benchmark::kMillisecond);

// Expected visitation from a start near a corner to the centre goal (the paper likelihood's and
// MaxEnt IRL's mu_w): the flow sweeps after one full solve.
void BM_ExpectedVisits(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  Fixture& f = Get(n, SweepSchedule::kForward);
  const int goal = f.map.index(n / 2, n / 2);
  int start = f.map.index(n / 16, n / 16);
  while (f.map.is_obstacle(start)) ++start;
  const SoftValues sv = f.model->Solve({-1.0, -2.0, 0.5}, goal);
  Visitation vis;
  for (auto _ : state) vis = f.model->ExpectedVisits(sv, start);
  state.counters["sweeps"] = vis.sweeps;
}
BENCHMARK(BM_ExpectedVisits)->Arg(256)->Arg(512)->Unit(benchmark::kMillisecond);

// Flows of `drives` drives toward the centre goal from starts within `spread` cells of a point
// near a corner (a route driven several times): each start's flow alone (together = 0) against
// all of them given at once (together = 1; RobotModel::ExpectedVisits from several starts, which
// sweeps those whose corridors coincide in lanes). Time per drive.
void BM_ExpectedVisitsLanes(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0)), spread = static_cast<int>(state.range(1));
  const std::size_t drives = static_cast<std::size_t>(state.range(2));
  const bool together = state.range(3) != 0;
  Fixture& f = Get(n, SweepSchedule::kForward);
  const int goal = f.map.index(n / 2, n / 2);
  Rng rng(3);
  std::vector<int> starts;
  while (starts.size() < drives) {
    int c = f.map.index(n / 16 + static_cast<int>(rng.below(spread + 1)),
                        n / 16 + static_cast<int>(rng.below(spread + 1)));
    if (!f.map.is_obstacle(c) && std::find(starts.begin(), starts.end(), c) == starts.end())
      starts.push_back(c);
  }
  const SoftValues sv = f.model->Solve({-1.0, -2.0, 0.5}, goal);
  std::vector<Visitation> vis;
  for (auto _ : state) {
    if (together) {
      vis = f.model->ExpectedVisits(sv, starts, 1e-11, false);
    } else {
      vis.clear();
      for (int s : starts)
        vis.push_back(f.model->ExpectedVisits(sv, std::vector<int>{s}, 1e-11, false)[0]);
    }
  }
  double sweeps = 0, lanes = 0;
  for (const auto& v : vis) {
    sweeps += static_cast<double>(v.sweeps) / drives;
    lanes += static_cast<double>(v.lanes) / drives;
  }
  state.counters["mean_sweeps"] = sweeps;
  state.counters["mean_lanes"] = lanes;
  state.counters["per_drive"] =
      benchmark::Counter(static_cast<double>(state.iterations() * drives),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_ExpectedVisitsLanes)
    ->ArgsProduct({{512, 1024}, {4, 16, 64, 256}, {8}, {0, 1}})
    ->ArgsProduct({{512}, {4}, {2, 4}, {0, 1}})
    ->Unit(benchmark::kMillisecond);

void BM_ExpKernel(benchmark::State& state) {
  std::vector<double> x(1 << 16), y(x.size());
  Rng rng(1);
  for (auto& v : x) v = -10.0 * rng.uniform();
  for (auto _ : state) {
    ExpArray(x.data(), y.data(), x.size());
    benchmark::DoNotOptimize(y.data());
  }
  state.SetItemsProcessed(state.iterations() * x.size());
  state.SetLabel(SimdTargetName());
}
BENCHMARK(BM_ExpKernel);

void BM_ExpScalar(benchmark::State& state) {
  std::vector<double> x(1 << 16), y(x.size());
  Rng rng(1);
  for (auto& v : x) v = -10.0 * rng.uniform();
  for (auto _ : state) {
    for (std::size_t i = 0; i < x.size(); ++i) y[i] = std::exp(x[i]);
    benchmark::DoNotOptimize(y.data());
  }
  state.SetItemsProcessed(state.iterations() * x.size());
}
BENCHMARK(BM_ExpScalar);

void BM_LogSumExp8(benchmark::State& state) {
  // The log-space soft-min of 8 moves per cell: what a log-space sweep would pay per cell.
  const std::size_t rows = 1 << 14;
  std::vector<double> x(rows * 8), y(rows);
  Rng rng(2);
  for (auto& v : x) v = -20.0 * rng.uniform();
  for (auto _ : state) {
    LogSumExpRows(x.data(), rows, 8, y.data());
    benchmark::DoNotOptimize(y.data());
  }
  state.SetItemsProcessed(state.iterations() * rows);
}
BENCHMARK(BM_LogSumExp8);

// The posterior workload: 64 reward vectors x 5 goals (5 demonstrations) on 512^2.

std::vector<double>& BatchedLogLikelihoods() {
  static std::vector<double> v;
  return v;
}
double& BatchedBeta() {
  static double b = 0.0;
  return b;
}

void BM_PosteriorWorkload(benchmark::State& state) {
  const int n = 512;
  Fixture& f = Get(n, SweepSchedule::kForward);
  static const auto demos = bench::FiveDemos(f.map, *f.model);
  PosteriorOptions o;
  o.prior = PriorKind::kFlat;  // all 64 vectors solved
  o.threads = static_cast<int>(state.range(0));
  Posterior p;
  for (auto _ : state) p = ComputePosterior(*f.model, demos, o);
  BatchedLogLikelihoods() = p.log_likelihood;  // beta-weighted sums, for the accuracy check
  BatchedBeta() = o.beta;
  state.counters["solves"] = static_cast<double>(p.solves);
  state.counters["vectors"] = static_cast<double>(p.vectors.size());
  state.counters["sweeps_per_solve"] = static_cast<double>(p.sweeps) / p.solves;
  state.SetLabel("batched, threads=" + std::to_string(o.threads));
}
BENCHMARK(BM_PosteriorWorkload)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1);

void BM_PosteriorVectorByVector(benchmark::State& state) {
  // Baseline: no batching, each (vector, demonstration) solved on its own, one thread.
  const int n = 512;
  Fixture& f = Get(n, SweepSchedule::kForward);
  static const auto demos = bench::FiveDemos(f.map, *f.model);
  const RewardSpace space(f.map.feature_names(), {-2, -1, 0, 1});
  std::vector<double> full(space.size(), 0.0);
  for (auto _ : state) {
    for (long i = 0; i < space.size(); ++i)
      for (const auto& d : demos)
        full[i] += f.model->LogLikelihood(f.model->Solve(space.vector(i), d.goal()), d);
  }
  // Accuracy of the batched workload (stopped at the demonstrations' starts) against these
  // full solves, when the workload ran first in this process.
  const auto& batched = BatchedLogLikelihoods();
  if (batched.size() == full.size()) {
    double worst = 0.0;
    for (long i = 0; i < space.size(); ++i)
      worst = std::max(worst, std::abs(batched[i] / BatchedBeta() - full[i]));
    state.counters["max_abs_diff_vs_batched"] = worst;
  }
  state.SetLabel("vector by vector, 1 thread");
}
BENCHMARK(BM_PosteriorVectorByVector)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
}  // namespace rabrl

BENCHMARK_MAIN();
