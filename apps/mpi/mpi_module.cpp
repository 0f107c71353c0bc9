// librabrl_mpi.so (mpi_module.h): MPI_Init, MPI_Allgatherv and MPI_Abort behind a C interface.
#include "mpi_module.h"

#include <mpi.h>

#include <climits>
#include <cstdio>
#include <cstdlib>
#include <vector>

namespace {
int Fail(char* err, int err_len, const char* what) {
  if (err_len > 0) std::snprintf(err, static_cast<std::size_t>(err_len), "%s", what);
  return 1;
}
}  // namespace

extern "C" {

int rabrl_mpi_init(int* rank, int* size, int* local_size, char* err, int err_len) {
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (!initialised && MPI_Init(nullptr, nullptr) != MPI_SUCCESS)
    return Fail(err, err_len, "MPI_Init failed");
  MPI_Comm_rank(MPI_COMM_WORLD, rank);
  MPI_Comm_size(MPI_COMM_WORLD, size);
  MPI_Comm local;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, *rank, MPI_INFO_NULL, &local);
  MPI_Comm_size(local, local_size);
  MPI_Comm_free(&local);
  return 0;
}

int rabrl_mpi_allgather(const double* mine, long n, long* counts, double** all, char* err,
                        int err_len) {
  int size = 0;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  MPI_Allgather(&n, 1, MPI_LONG, counts, 1, MPI_LONG, MPI_COMM_WORLD);
  std::vector<int> count(size), offset(size);
  long total = 0;
  for (int r = 0; r < size; ++r) {
    if (counts[r] > INT_MAX || total > INT_MAX - counts[r])
      return Fail(err, err_len, "a gather of more than 2^31 - 1 values");
    count[r] = static_cast<int>(counts[r]);
    offset[r] = static_cast<int>(total);
    total += counts[r];
  }
  *all = static_cast<double*>(std::malloc(sizeof(double) * static_cast<std::size_t>(total + 1)));
  if (*all == nullptr) return Fail(err, err_len, "out of memory for a gather");
  MPI_Allgatherv(mine, static_cast<int>(n), MPI_DOUBLE, *all, count.data(), offset.data(),
                 MPI_DOUBLE, MPI_COMM_WORLD);
  return 0;
}

void rabrl_mpi_free(void* p) { std::free(p); }

void rabrl_mpi_finalize(void) {
  int finalised = 0;
  MPI_Finalized(&finalised);
  if (!finalised) MPI_Finalize();
}
}
