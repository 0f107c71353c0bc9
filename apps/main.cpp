// rabrl: learn risk-averse terrain costmaps from demonstrations (docs/cli.md).
#include <cstdio>
#include <string>

#include "cli_common.h"
#include "mpi_shards.h"
#include "process_memory.h"
#include "rabrl/error.h"

namespace {
// Errors are one line of at most ~300 characters: control characters escaped (\n, \xNN), and a
// long message (a 1 MB field quoted back) cut in the middle.
std::string OneLine(const std::string& m) {
  std::string out;
  for (unsigned char c : m) {
    if (c == '\n') {
      out += "\\n";
    } else if (c < 0x20 || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
  }
  constexpr std::size_t kMax = 300;
  if (out.size() > kMax)
    out = out.substr(0, kMax / 2 - 10) + " [...] " + out.substr(out.size() - kMax / 2 + 10);
  return out;
}

// Under mpirun the other ranks learn of the failure (mpi_shards.h), and a rank other than 0
// prints only an error of its own (a file missing on its machine), naming itself.
int Fail(const std::string& message, int status = 1, const char* kind = "error") {
  if (!rabrl::cli::ReportError(message)) return status;
  const int rank = rabrl::cli::globals().rank;
  // One write: under mpirun the ranks share the terminal, and std::cerr writes each << apart.
  std::string line = std::string("rabrl: ") + kind;
  if (rank > 0) line += " (rank " + std::to_string(rank) + ")";
  line += ": " + OneLine(message) + "\n";
  std::fwrite(line.data(), 1, line.size(), stderr);
  return status;
}

// The parsed command, its errors as one line and a status.
int RunCommand() {
  using namespace rabrl::cli;
  try {
    for (auto& c : commands())
      if (c.app->parsed()) {
        // Under mpirun only learn deals its work over the ranks; the others run on rank 0.
        if (globals().rank > 0 && c.app->get_name() != "learn") return 0;
        return c.run();
      }
  } catch (const rabrl::Error& e) {
    return Fail(e.what());
  } catch (const std::bad_alloc&) {
    return Fail("out of memory (docs/security.md lists the size limits)");
  } catch (const std::exception& e) {
    return Fail(e.what(), 2, "internal error");
  }
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace rabrl::cli;
  UseLargePageHeap();
  CLI::App app{"rabrl: risk-averse Bayesian reward learning for navigation from demonstration"};
  app.require_subcommand(1);
  app.fallthrough();
  auto& g = globals();
  app.add_flag("-q,--quiet", g.quiet, "No progress bar or notes on stderr");
  app.add_option("--threads", g.threads, "Worker threads (0 = all cores, at most 1024)")
      ->check(CLI::Range(0, 1024));
  app.add_option("--memory-limit", g.memory_limit_gib,
                 "GiB a learn or likelihood job may use; a job estimated to need more is refused "
                 "before it starts (default: the machine's MemAvailable)")
      ->check(CLI::PositiveNumber);
  // A seed is a whole number 0 .. 2^64 - 1, read as text: CLI11 would wrap "-1" silently.
  static std::string seed_text;
  app.add_option("--seed", seed_text, "Seed of every random choice (0 .. 2^64 - 1, default 1)");
  AddInfo(app);
  AddCostmap(app);
  AddPlan(app);
  AddPrimitives(app);
  AddUncertainty(app);
  AddPlot(app);
  AddDemos(app);
  AddCrop(app);
  AddEvaluate(app);
  AddLikelihood(app);
  AddLearn(app);
  AddReproduce(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // The same form and status as every other error (CLI11's own: two lines, status 104-109).
    return Fail(std::string(e.what()) + " (rabrl <command> --help)");
  }
  if (!seed_text.empty()) {
    std::size_t used = 0;
    unsigned long long v = 0;
    try {
      if (seed_text.find_first_not_of("0123456789") == std::string::npos)
        v = std::stoull(seed_text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != seed_text.size())
      return Fail("--seed: '" + seed_text + "' is not a whole number from 0 to 2^64 - 1");
    g.seed = v;
  }
  // Under mpirun: this process's rank. Ranks other than 0 write no file and print nothing but
  // their errors.
  try {
    g.shards = ProcessShards();
  } catch (const rabrl::Error& e) {
    return Fail(e.what());
  }
  if (g.shards != nullptr) {
    g.rank = g.shards->rank();
    if (g.rank > 0) g.quiet = true;
    if (!SameCommandOnEveryRank(argc, argv)) {
      if (g.rank == 0)
        Fail(
            "mpirun: the ranks run different command lines (every rank must run the same rabrl "
            "command: they share one job)");
      FinishShards();
      return 1;
    }
  }
  const int status = RunCommand();
  FinishShards();
  return status;
}
