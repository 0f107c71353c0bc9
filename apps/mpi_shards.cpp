#include "mpi_shards.h"

#include <cstdlib>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "rabrl/error.h"

#ifdef RABRL_HAVE_MPI
#include <dlfcn.h>

#include "mpi/mpi_module.h"
#include "rabrl/io.h"
#endif

namespace rabrl::cli {
namespace {

// The size of the world mpirun (Open MPI, or MPICH's Hydra) says this process belongs to; 1
// without mpirun.
int LaunchedWorldSize() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"})
    if (const char* v = std::getenv(name)) {
      const int n = std::atoi(v);
      if (n > 0) return n;
    }
  return 1;
}

#ifdef RABRL_HAVE_MPI
struct Module {
  decltype(&rabrl_mpi_init) init = nullptr;
  decltype(&rabrl_mpi_allgather) allgather = nullptr;
  decltype(&rabrl_mpi_free) free = nullptr;
  decltype(&rabrl_mpi_finalize) finalize = nullptr;
};

// OpenModule: $RABRL_MPI_MODULE, else beside the program, else where the build put it.
// RTLD_GLOBAL: Open MPI's own components (dlopen'd by libmpi) need its symbols.
Module LoadModule() {
  std::string error;
  void* h =
      io::OpenModule("librabrl_mpi.so", "RABRL_MPI_MODULE", RABRL_MPI_MODULE_BUILT, true, &error);
  if (h == nullptr) throw Error("mpirun: the MPI module did not load (" + error + ")");
  Module m;
  m.init = reinterpret_cast<decltype(m.init)>(dlsym(h, "rabrl_mpi_init"));
  m.allgather = reinterpret_cast<decltype(m.allgather)>(dlsym(h, "rabrl_mpi_allgather"));
  m.free = reinterpret_cast<decltype(m.free)>(dlsym(h, "rabrl_mpi_free"));
  m.finalize = reinterpret_cast<decltype(m.finalize)>(dlsym(h, "rabrl_mpi_finalize"));
  if (!m.init || !m.allgather || !m.free || !m.finalize)
    throw Error("mpirun: librabrl_mpi.so is not rabrl's MPI module");
  return m;
}

// Every part of a gather carries a leading flag: 0 and the caller's values, or 1 and the hash of
// an error message: a failed rank's last gather (Fail). A gather that meets a failed part throws
// on every rank that is still well (they stop), and there are no collectives after it.
class MpiShards : public Shards {
 public:
  MpiShards() : m_(LoadModule()) {
    char err[256] = "";
    if (m_.init(&rank_, &size_, &local_, err, sizeof err) != 0)
      throw Error(std::string("mpirun: ") + err);
  }
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  int local() const { return local_; }
  std::vector<std::vector<double>> AllGather(const std::vector<double>& mine) const override {
    if (failed_ >= 0) throw Error("rank " + std::to_string(failed_) + " stopped with an error");
    std::vector<double> part = {0.0};
    part.insert(part.end(), mine.begin(), mine.end());
    std::vector<std::vector<double>> all = Gather(part);
    for (int r = 0; r < size_; ++r)
      if (all[r].at(0) != 0.0) {
        failed_ = r;
        throw Error("rank " + std::to_string(r) + " stopped with an error");
      }
    for (auto& v : all) v.erase(v.begin());
    return all;
  }
  // This rank's failure, to the others' next gather; whether rank 0 failed with the same message.
  bool Fail(const std::string& message) const {
    if (failed_ >= 0) return false;  // the job has stopped: nobody gathers any more
    const double hash = static_cast<double>(std::hash<std::string>{}(message) >> 12);
    const std::vector<std::vector<double>> all = Gather({1.0, hash});
    failed_ = rank_;
    return rank_ != 0 && all[0].size() == 2 && all[0][0] == 1.0 && all[0][1] == hash;
  }
  bool failed() const { return failed_ >= 0; }
  void Finish() const { m_.finalize(); }

 private:
  std::vector<std::vector<double>> Gather(const std::vector<double>& part) const {
    std::vector<long> counts(size_);
    double* all = nullptr;
    char err[256] = "";
    if (m_.allgather(part.data(), static_cast<long>(part.size()), counts.data(), &all, err,
                     sizeof err) != 0)
      throw Error(std::string("mpirun: ") + err);
    std::vector<std::vector<double>> out(size_);
    const double* p = all;
    for (int r = 0; r < size_; ++r) {
      out[r].assign(p, p + counts[r]);
      p += counts[r];
    }
    m_.free(all);
    return out;
  }

  Module m_;
  int rank_ = 0, size_ = 1, local_ = 1;
  mutable int failed_ = -1;  // the first rank seen failing
};

bool& CollectivesAhead() {
  static bool ahead = false;
  return ahead;
}

std::unique_ptr<MpiShards>& World() {
  static std::unique_ptr<MpiShards> world;
  return world;
}
#endif

}  // namespace

const Shards* ProcessShards() {
  const int n = LaunchedWorldSize();
  if (n <= 1) return nullptr;
#ifdef RABRL_HAVE_MPI
  if (!World()) World() = std::make_unique<MpiShards>();
  return World().get();
#else
  throw Error("mpirun started " + std::to_string(n) +
              " processes, but this rabrl was built without MPI (install libopenmpi-dev and "
              "openmpi-bin, then rebuild): each would run the whole job");
#endif
}

bool SameCommandOnEveryRank(int argc, char** argv) {
#ifdef RABRL_HAVE_MPI
  if (!World()) return true;
  std::string line;
  for (int i = 1; i < argc; ++i) line += std::string(argv[i]) + '\0';
  // 52 bits of the hash: exact in a double.
  const double hash = static_cast<double>(std::hash<std::string>{}(line) >> 12);
  for (const auto& v : World()->AllGather({hash}))
    if (v != std::vector<double>{hash}) return false;
#else
  (void)argc;
  (void)argv;
#endif
  return true;
}

int LocalRanks() {
#ifdef RABRL_HAVE_MPI
  if (World()) return World()->local();
#endif
  return 1;
}

void FinishShards() {
#ifdef RABRL_HAVE_MPI
  if (World()) World()->Finish();
#endif
}

void ExpectCollectives(bool ahead) {
#ifdef RABRL_HAVE_MPI
  CollectivesAhead() = ahead;
#endif
  (void)ahead;
}

bool ReportError(const std::string& message) {
#ifdef RABRL_HAVE_MPI
  const MpiShards* w = World().get();
  if (w == nullptr || w->size() == 1) return true;
  if (w->failed()) return w->rank() == 0;  // another rank's failure, met in a gather
  if (!CollectivesAhead()) return true;    // nobody waits for this rank
  CollectivesAhead() = false;
  const bool echoes_rank_0 = w->Fail(message);
  return !echoes_rank_0;
#else
  (void)message;
  return true;
#endif
}

}  // namespace rabrl::cli
