#pragma once
// The command line under mpirun (docs/scale.md, "Sharding"): Shards over MPI, from the module
// librabrl_mpi.so (apps/mpi/mpi_module.h), loaded only when mpirun started this process.
#include <string>

#include "rabrl/shards.h"

namespace rabrl::cli {

// The world this process is part of: null when it was not started by mpirun (or by an mpirun of
// one process). The first call initialises MPI; an Error when mpirun started several processes
// but this build has no MPI, or the module does not load.
const Shards* ProcessShards();
// Whether every rank of the job runs this command line (the ranks deal one job, so they must
// read the same inputs with the same options); true without mpirun. Collective.
bool SameCommandOnEveryRank(int argc, char** argv);
// Ranks of the job on this machine (1 without mpirun): their threads share its cores.
int LocalRanks();
// MPI_Finalize, where MPI was initialised.
void FinishShards();
// Whether this rank will still meet the others in a collective (learn, until its posterior is
// computed). An error then is announced to them (ReportError) rather than leaving them waiting.
void ExpectCollectives(bool ahead);
// After this rank's error: where collectives are ahead, tells the other ranks (they meet it in
// their next gather, and stop with an error naming this rank). Whether this rank should print
// its error: rank 0 always, another rank when the error is its own (rank 0 failed otherwise or
// not at all), not when it only echoes another rank's failure.
bool ReportError(const std::string& message);

}  // namespace rabrl::cli
