// rabrl: learn risk-averse terrain costmaps from demonstrations (docs/cli.md).
#include <iostream>

#include "cli_common.h"
#include "process_memory.h"
#include "rabrl/error.h"

int main(int argc, char** argv) {
  using namespace rabrl::cli;
  UseLargePageHeap();
  CLI::App app{"rabrl: risk-averse Bayesian reward learning for navigation from demonstration"};
  app.require_subcommand(1);
  app.fallthrough();
  auto& g = globals();
  app.add_flag("-q,--quiet", g.quiet, "No progress bar or notes on stderr");
  app.add_option("--threads", g.threads, "Worker threads (0 = all cores)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--seed", g.seed, "Seed of every random choice");
  AddInfo(app);
  AddCostmap(app);
  AddPlan(app);
  AddEvaluate(app);
  AddLikelihood(app);
  AddLearn(app);
  AddReproduce(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    for (auto& c : commands())
      if (c.app->parsed()) return c.run();
  } catch (const rabrl::Error& e) {
    std::cerr << "rabrl: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "rabrl: internal error: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
