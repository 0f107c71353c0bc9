// Sharding (shards.h): the posterior computed on 2 and 3 ranks is the single process's, bit for
// bit. In process, the ranks are threads exchanging through ThreadShards; under mpirun, they are
// processes of the command line (`mpirun -n N rabrl learn`), compared byte for byte.
#include "rabrl/shards.h"

#include <gtest/gtest.h>

#include <condition_variable>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "rabrl/error.h"
#include "rabrl/posterior.h"
#include "test_util.h"

namespace rabrl {
namespace {

// N ranks as N threads: AllGather waits until every rank has given its part.
class ThreadGroup {
 public:
  explicit ThreadGroup(int n) : n_(n), slots_(n) {}
  std::vector<std::vector<double>> AllGather(int rank, const std::vector<double>& mine) {
    std::unique_lock<std::mutex> lock(mutex_);
    slots_[rank] = mine;
    if (++arrived_ == n_) {
      result_ = slots_;
      arrived_ = 0;
      ++generation_;
      cv_.notify_all();
      return result_;
    }
    const long generation = generation_;
    cv_.wait(lock, [&] { return generation_ != generation; });
    return result_;  // the next gather cannot finish before this rank joins it
  }
  int size() const { return n_; }
  long gathers() const { return generation_; }

 private:
  const int n_;
  std::mutex mutex_;
  std::condition_variable cv_;
  int arrived_ = 0;
  long generation_ = 0;
  std::vector<std::vector<double>> slots_, result_;
};

class ThreadShards : public Shards {
 public:
  ThreadShards(ThreadGroup* group, int rank) : group_(group), rank_(rank) {}
  int rank() const override { return rank_; }
  int size() const override { return group_->size(); }
  std::vector<std::vector<double>> AllGather(const std::vector<double>& mine) const override {
    return group_->AllGather(rank_, mine);
  }

 private:
  ThreadGroup* group_;
  int rank_;
};

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Every number of two posteriors, bit for bit (NaN likelihoods included).
void ExpectSameBits(const Posterior& a, const Posterior& b, const std::string& what) {
  ASSERT_EQ(a.log_likelihood.size(), b.log_likelihood.size()) << what;
  int differ = 0;
  for (std::size_t i = 0; i < a.log_likelihood.size(); ++i)
    differ += !SameBits(a.log_likelihood[i], b.log_likelihood[i]) ||
              !SameBits(a.log_posterior[i], b.log_posterior[i]) ||
              !SameBits(a.posterior[i], b.posterior[i]);
  EXPECT_EQ(differ, 0) << what;
  ASSERT_EQ(a.uncertainty.size(), b.uncertainty.size()) << what;
  for (std::size_t k = 0; k < a.uncertainty.size(); ++k) {
    EXPECT_EQ(a.uncertainty[k].marginal, b.uncertainty[k].marginal) << what << " feature " << k;
    EXPECT_TRUE(SameBits(a.uncertainty[k].entropy, b.uncertainty[k].entropy)) << what;
  }
  EXPECT_EQ(a.selected, b.selected) << what;
  EXPECT_EQ(a.map_vector, b.map_vector) << what;
  EXPECT_TRUE(SameBits(a.tau.median, b.tau.median)) << what;
  EXPECT_EQ(a.tau_evaluations, b.tau_evaluations) << what;
  EXPECT_EQ(a.quadrature_levels, b.quadrature_levels) << what;
  EXPECT_EQ(a.solves, b.solves) << what;
  EXPECT_EQ(a.sweeps, b.sweeps) << what;
}

// A 32 x 32 label map of 8 x 8 blocks of four classes present (grass, mud, asphalt, gravel) and
// two declared but absent (sand, snow), 10% buildings, and three drives sampled from the robot
// model toward three goals.
struct Problem {
  FeatureMap map;
  std::vector<Demonstration> demos;
};

Problem MakeProblem() {
  Rng rng(7);
  const int n = 32;
  std::vector<TerrainClass> classes = {
      {"grass", {0, 128, 0}, false, -1},       {"mud", {139, 69, 19}, false, -1},
      {"asphalt", {128, 128, 128}, false, -1}, {"gravel", {200, 200, 0}, false, -1},
      {"sand", {250, 230, 150}, false, -1},    {"snow", {255, 255, 255}, false, -1},
      {"building", {0, 0, 0}, true, -1}};
  std::vector<int> block(16);
  for (int& b : block) b = static_cast<int>(rng.uniform() * 4) % 4;
  std::vector<int> labels(n * n);
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) {
      const bool edge = r == 0 || c == 0 || r == n - 1 || c == n - 1;
      labels[r * n + c] = !edge && rng.uniform() < 0.1 ? 6 : block[(r / 8) * 4 + c / 8];
    }
  Problem p{FeatureMap::FromLabels(n, n, 1.0, Origin{}, classes, labels), {}};
  const RobotModel model(p.map, SolverOptions{});
  const std::vector<double> w = {-1, -2, 1, 0, 0, 0};
  const std::vector<std::pair<int, int>> trips = {{p.map.index(0, 0), p.map.index(31, 31)},
                                                  {p.map.index(31, 0), p.map.index(0, 31)},
                                                  {p.map.index(0, 16), p.map.index(31, 20)}};
  for (const auto& [s, g] : trips) {
    const SoftValues v = model.Solve(w, g);
    p.demos.push_back(
        {std::string("d") + std::to_string(p.demos.size()), model.SamplePath(v, s, rng)});
  }
  return p;
}

// The posterior on `ranks` thread-ranks (each with one thread); rank 0's, after checking that
// every rank returned the same bits.
Posterior Sharded(const RobotModel& model, const std::vector<Demonstration>& demos,
                  PosteriorOptions o, int ranks, long* gathers = nullptr) {
  ThreadGroup group(ranks);
  std::vector<Posterior> out(ranks);
  std::vector<std::string> errors(ranks);
  std::vector<std::thread> threads;
  for (int r = 0; r < ranks; ++r)
    threads.emplace_back([&, r] {
      ThreadShards shards(&group, r);
      PosteriorOptions mine = o;
      mine.threads = 1;
      mine.shards = &shards;
      errors[r] = test::ErrorOf([&] { out[r] = ComputePosterior(model, demos, mine); });
    });
  for (auto& t : threads) t.join();
  for (int r = 1; r < ranks; ++r) {
    EXPECT_EQ(errors[r], errors[0]) << "rank " << r;
    if (errors[0].empty()) ExpectSameBits(out[r], out[0], std::string("rank ") + std::to_string(r));
  }
  if (!errors[0].empty()) throw Error(errors[0]);
  if (gathers) *gathers = group.gathers();
  return out[0];
}

}  // namespace

TEST(Shards, PosteriorOnTwoAndThreeRanksIsTheSingleProcessBitForBit) {
  const Problem p = MakeProblem();
  for (SweepOrder order : {SweepOrder::kCost, SweepOrder::kSoft, SweepOrder::kGeometric}) {
    SolverOptions so;
    so.sweep_order = order;
    const RobotModel model(p.map, so);
    for (PriorKind prior : {PriorKind::kUniform, PriorKind::kDirichlet}) {
      PosteriorOptions o;
      o.prior = prior;
      if (prior == PriorKind::kDirichlet) o.alpha = {2, 1.2, 4, 1.1, 1.5, 3};
      o.threads = 2;
      const Posterior one = ComputePosterior(model, p.demos, o);
      ASSERT_GT(one.quadrature_levels, 0);  // tau refined: several rounds of batches
      for (int ranks : {2, 3}) {
        long gathers = 0;
        const Posterior sharded = Sharded(model, p.demos, o, ranks, &gathers);
        const std::string what = std::string(SweepOrderToString(order)) + " " +
                                 PriorKindToString(prior) + " on " + std::to_string(ranks);
        ExpectSameBits(sharded, one, what);
        EXPECT_GE(gathers, 2 * (1 + one.quadrature_levels)) << what;  // two per batch at least
      }
    }
  }
}

TEST(Shards, SummedUnseenFeaturesAndThePaperLikelihoodToo) {
  const Problem p = MakeProblem();
  const RobotModel model(p.map, SolverOptions{});
  // The seen block only (sand and snow summed out) ...
  PosteriorOptions o;
  o.max_vectors = 500;
  o.prior = PriorKind::kDirichlet;
  o.alpha = {2, 1.2, 4, 1.1, 1.5, 3};
  const Posterior summed = ComputePosterior(model, p.demos, o);
  ASSERT_TRUE(summed.summed[4] && summed.summed[5]);
  ExpectSameBits(Sharded(model, p.demos, o, 3), summed, "summed");
  // ... and the paper's Eq. 10, whose solves carry expected feature counts.
  PosteriorOptions paper;
  paper.likelihood = LikelihoodKind::kPaper;
  const Posterior eq10 = ComputePosterior(model, p.demos, paper);
  ExpectSameBits(Sharded(model, p.demos, paper, 2), eq10, "paper");
}

TEST(Shards, MoreRanksThanSolvesAndOneGoal) {
  // Two drives to one goal (one phase), W of two values and tau fixed: 14 distinct cost fields,
  // so that 20 ranks leave some with nothing to solve.
  const Problem p = MakeProblem();
  const RobotModel model(p.map, SolverOptions{});
  std::vector<Demonstration> demos = {p.demos[0], p.demos[0]};
  PosteriorOptions o;
  o.values = {-1, 1};
  o.rationality.tau_min = o.rationality.tau_max = 1;
  o.max_vectors = 100;
  const Posterior one = ComputePosterior(model, demos, o);
  ASSERT_LT(one.solves, 20);
  ExpectSameBits(Sharded(model, demos, o, 20), one, "20 ranks");
}

TEST(Shards, ASolveThatFailsOnOneRankFailsEveryRankWithTheSameMessage) {
  // A sweep limit below what some solves need: those fail. Every rank reports the failure of the
  // single process, whichever rank solved it.
  const Problem p = MakeProblem();
  SolverOptions so;
  so.max_sweeps = 20;
  const RobotModel model(p.map, so);
  PosteriorOptions o;
  o.rationality.tau_min = o.rationality.tau_max = 1;
  const std::string one = test::ErrorOf([&] { ComputePosterior(model, p.demos, o); });
  ASSERT_FALSE(one.empty());
  for (int ranks : {2, 3})
    EXPECT_EQ(test::ErrorOf([&] { Sharded(model, p.demos, o, ranks); }), one) << ranks;
}

#ifdef RABRL_MPIRUN
namespace {

const std::string kSmall = std::string(RABRL_SOURCE_DIR) + "/examples/small";

// mpirun as root (CI), more ranks than cores, no binding, at most 120 s (a rank left waiting
// fails the test instead of hanging it); the command's stdout and stderr.
int Mpirun(const std::string& apps, std::string* out) {
  return test::Run(std::string("OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 ") +
                       "OMPI_MCA_btl_vader_single_copy_mechanism=none timeout 120 " + RABRL_MPIRUN +
                       " --oversubscribe --bind-to none " + apps,
                   out);
}

std::string Bytes(const std::string& path) {
  std::ifstream f(path);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

// model.json without "timings" (seconds and ranks: how the run went).
std::string ModelWithoutTimings(const std::string& path) {
  nlohmann::json j = nlohmann::json::parse(Bytes(path));
  EXPECT_TRUE(j.contains("timings")) << path;
  j.erase("timings");
  return j.dump(2);
}

}  // namespace

TEST(Shards, MpirunLearnWritesTheSingleProcessBytesOnTwoAndThreeRanks) {
  const std::string dir = test::TempDir("shards_mpirun");
  for (const std::string& prior :
       {std::string("--prior uniform"),
        std::string("--prior dirichlet --alpha grass=2,mud=1.2,asphalt=3")}) {
    const std::string learn = std::string(RABRL_BINARY) + " --threads 1 learn --map " + kSmall +
                              "/map.yaml --demos " + kSmall + "/demos.csv " + prior + " --out ";
    std::string out;
    ASSERT_EQ(test::Run(learn + dir + "/one", &out), 0) << out;
    const std::string csv = Bytes(dir + "/one/posterior.csv");
    ASSERT_GT(csv.size(), 1000u);
    for (const char* n : {"2", "3"}) {
      const std::string d = dir + "/n" + n;
      ASSERT_EQ(Mpirun(std::string("-n ") + n + " " + learn + d, &out), 0) << out;
      EXPECT_EQ(Bytes(d + "/posterior.csv"), csv) << prior << " on " << n;
      EXPECT_EQ(ModelWithoutTimings(d + "/model.json"),
                ModelWithoutTimings(dir + "/one/model.json"))
          << prior << " on " << n;
      EXPECT_EQ(nlohmann::json::parse(Bytes(d + "/model.json"))["timings"]["ranks"], std::stoi(n));
      // Rank 0 prints the report once.
      EXPECT_EQ(out.find("RABRL:"), out.rfind("RABRL:")) << out;
    }
  }
}

TEST(Shards, MpirunErrorsAreOneLineAndWriteNothing) {
  const std::string dir = test::TempDir("shards_mpirun_errors");
  std::string out;
  const std::string tail = " --demos " + kSmall + "/demos.csv --out " + dir + "/m";
  // A missing map: every rank fails alike; rank 0 says so, once.
  EXPECT_NE(
      Mpirun("-n 2 " + std::string(RABRL_BINARY) + " learn --map " + dir + "/none.yaml" + tail,
             &out),
      0);
  EXPECT_NE(out.find("none.yaml"), std::string::npos) << out;
  EXPECT_EQ(out.find("rabrl: error"), out.rfind("rabrl: error")) << out;
  EXPECT_FALSE(std::filesystem::exists(dir + "/m"));
  // Ranks given different command lines are refused before any work.
  const std::string a = std::string(RABRL_BINARY) + " learn --map " + kSmall + "/map.yaml" + tail;
  EXPECT_NE(Mpirun("-n 1 " + a + " : -n 1 " + a + " --beta 0.5", &out), 0);
  EXPECT_NE(out.find("different command lines"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(dir + "/m"));
}

TEST(Shards, MpirunAnErrorOfOneRankStopsEveryRank) {
  // The same command line in two working directories: rank 1's has no map (a file missing on
  // one machine). Rank 1 names its error; rank 0, waiting in the posterior's first gather, stops
  // and says which rank failed; nothing is written and nobody hangs (timeout in Mpirun).
  const std::string dir = test::TempDir("shards_mpirun_one_rank");
  std::filesystem::create_directories(dir + "/a");
  std::filesystem::create_directories(dir + "/b");
  for (const char* f : {"map.yaml", "map.png", "demos.csv"})
    std::filesystem::copy_file(kSmall + "/" + f, dir + "/a/" + f);
  std::filesystem::copy_file(kSmall + "/demos.csv", dir + "/b/demos.csv");
  const std::string learn = std::string(RABRL_BINARY) +
                            " --threads 1 learn --map map.yaml --demos demos.csv --out " + dir +
                            "/m";
  std::string out;
  EXPECT_NE(
      Mpirun("-n 1 --wdir " + dir + "/a " + learn + " : -n 1 --wdir " + dir + "/b " + learn, &out),
      0);
  EXPECT_NE(out.find("rabrl: error (rank 1): map.yaml"), std::string::npos) << out;
  EXPECT_NE(out.find("rabrl: error: rank 1 stopped with an error"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(dir + "/m"));
}
#else
TEST(Shards, MpirunLearnWritesTheSingleProcessBytesOnTwoAndThreeRanks) {
  GTEST_SKIP() << "built without MPI (scripts/install-deps.sh installs Open MPI)";
}
#endif

}  // namespace rabrl
