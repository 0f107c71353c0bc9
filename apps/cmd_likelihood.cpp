#include <algorithm>
#include <iostream>
#include <string>
#include <vector>

#include "cli_common.h"
#include "rabrl/error.h"
#include "rabrl/io.h"
#include "rabrl/robot_model.h"

namespace rabrl::cli {

void AddLikelihood(CLI::App& root) {
  auto* app = root.add_subcommand(
      "likelihood", "Log-likelihood of demonstrations under weights (JSON on stdout)");
  static std::string map_path, demos_path, weights;
  static double beta = 1.0, base = 2.0, tau = 1.0;
  // The vector's own soft order by default: at 1024^2 2.0-2.1 s against 2.5-2.6 s in its cost
  // order and 9.4 s in the goal's geometric order (docs/benchmarks.md), the same numbers within
  // the solver's tolerance.
  static std::string sweep_order = "soft";
  app->add_option("--map", map_path, "Map file")->required();
  app->add_option("--demos", demos_path, "Demonstrations CSV")->required();
  app->add_option("--weights", weights, "Weights name=value,...")->required();
  app->add_option("--beta", beta, "Confidence in the demonstrator, total = beta * sum")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  app->add_option("--base-cost", base, "Base cost b")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app->add_option("--tau", tau,
                  "The demonstrator's rationality: P(xi) proportional to exp(-tau C_w(xi))")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app->add_option("--sweep-order", sweep_order,
                  "Position order of each solve: geometric (the goal's, by distance), cost (by "
                  "the cost-to-go under the weights: fewer sweeps) or soft (by the soft "
                  "cost-to-go: the fewest; docs/scale.md)")
      ->capture_default_str()
      ->check(CLI::IsMember({"geometric", "cost", "soft"}));
  commands().push_back(
      {app, [] {
         const FeatureMap map = io::ReadMap(map_path);
         const auto demos = io::ReadDemonstrations(demos_path, map);
         const auto w = io::ParseNamedValues(weights, map.feature_names(), "--weights");
         // tau (kappa_w - r_w) is the cost field of weights tau w with base cost tau b.
         // Memory first (without --threads, fewer threads where all would not fit).
         const MotionGraphSize size = MotionGraph::SizeOf(map);
         const int goals = DistinctGoals(demos);
         auto need = [&](int t) {
           return EstimateMemory(map, size, 1, goals, true, true,
                                 std::max(1, std::min<int>(t, goals)), FlowLanes(demos));
         };
         CheckMemoryOrFewerThreads(need, "likelihood");
         // The demonstrations by goal: one full solve per goal, its drives' flows together.
         const std::vector<std::vector<int>> by_goal = DemonstrationsByGoal(demos);
         const int threads = std::max(1, std::min<int>(ThreadCount(), by_goal.size()));
         SolverOptions so;
         so.base_cost = tau * base;
         StringToSweepOrder(sweep_order, &so.sweep_order);
         // One goal: its solve sweeps two ranges of positions (on maps of 32768 free cells or
         // more) on two threads. Several: one range each, the goals in parallel (two ranges on
         // one thread took 10% longer at 1024^2). A rule of the job, not of the threads: the
         // same bits on every --threads.
         so.ranges = by_goal.size() == 1 ? 2 : 1;
         so.threads = std::max(1, ThreadCount() / threads);
         const RobotModel model(map, so);
         std::vector<double> tw = w;
         for (double& x : tw) x *= tau;
         nlohmann::json out;
         out["features"] = map.feature_names();
         out["weights"] = w;
         out["beta"] = beta;
         out["base_cost"] = base;
         out["tau"] = tau;
         out["units"] = "nats; path_cost is tau C_w(xi), C_w in costmap units per cell length";
         // The goals in parallel, one full solve each and the flows of its demonstrations; the
         // output in the demonstrations' order, and the first failing goal's error (in the
         // order of first appearance) whatever the threads.
         std::vector<DemoEvaluation> evals(demos.size());
         std::vector<std::string> errors(by_goal.size());
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
         for (std::size_t gi = 0; gi < by_goal.size(); ++gi) {
           try {
             // Reused per thread: the solver trades its buffers with the result's, so a
             // thread's later solves need no fresh pages.
             thread_local SoftValues sv;
             // The last goal's order is used nowhere else: the new one reuses its memory (no
             // fresh pages).
             auto order =
                 model.OrderFor(tw, demos[by_goal[gi][0]].goal(), 0.0, std::move(sv.order));
             model.solver().Solve(order, tw, &sv);
             std::vector<const Demonstration*> group;
             for (int j : by_goal[gi]) group.push_back(&demos[j]);
             std::vector<DemoEvaluation> ev = model.Evaluate(sv, group);
             for (std::size_t c = 0; c < group.size(); ++c)
               evals[by_goal[gi][c]] = std::move(ev[c]);
           } catch (const std::exception& e) {
             errors[gi] = e.what();
           }
         }
         for (const std::string& e : errors)
           if (!e.empty()) throw Error(e);
         double total = 0.0;
         for (std::size_t j = 0; j < demos.size(); ++j) {
           const Demonstration& d = demos[j];
           const DemoEvaluation& ev = evals[j];
           total += ev.log_likelihood;
           out["demonstrations"].push_back({{"demo", d.name},
                                            {"cells", d.cells.size()},
                                            {"log_likelihood", ev.log_likelihood},
                                            {"log_partition", ev.log_partition},
                                            {"path_cost", ev.cost},
                                            {"feature_counts", ev.feature_counts},
                                            {"expected_feature_counts", ev.expected_feature_counts},
                                            {"gradient_wrt_tau_w", ev.gradient}});
         }
         out["sum_log_likelihood"] = total;
         out["total"] = beta * total;
         std::cout << out.dump(2) << "\n";
         return 0;
       }});
}

}  // namespace rabrl::cli
