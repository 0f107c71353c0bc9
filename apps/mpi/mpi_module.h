#pragma once
// The C interface of librabrl_mpi.so, the MPI module that the command line loads when mpirun
// started it (apps/mpi_shards.cpp): the program itself links no MPI library, so that a command
// run without mpirun loads none (Open MPI's libraries cost every process start-up time).
// Errors: a non-zero return and a message in err (at most err_len bytes, NUL-terminated).
extern "C" {
// MPI_Init; this process's rank, the world's size, and the number of ranks on this machine.
int rabrl_mpi_init(int* rank, int* size, int* local_size, char* err, int err_len);
// Every rank's n doubles, in rank order: counts[r] (size entries, given by the caller) and *all
// (their concatenation, malloc'd; rabrl_mpi_free releases it).
int rabrl_mpi_allgather(const double* mine, long n, long* counts, double** all, char* err,
                        int err_len);
void rabrl_mpi_free(void* p);
void rabrl_mpi_finalize(void);
}
