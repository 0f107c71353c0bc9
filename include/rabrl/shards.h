#pragma once
// A job split over processes (MPI ranks; docs/scale.md, "Sharding"). The posterior's batches
// (EvaluateBatch) deal their (distinct cost field, goal) solves over the ranks and gather the
// results, so that every rank holds the bits one process would have computed, and so takes the
// same decisions (the tau quadrature's refinements) without further messages. The core knows no
// MPI: the command line provides Shards over MPI (apps/mpi_shards.h), the tests over threads.
#include <vector>

namespace rabrl {

class Shards {
 public:
  virtual ~Shards() = default;
  virtual int rank() const = 0;  // 0 .. size() - 1
  virtual int size() const = 0;
  // Every rank's `mine` (of any length), in rank order, on every rank. Collective: every rank
  // calls it the same number of times, in the same order.
  virtual std::vector<std::vector<double>> AllGather(const std::vector<double>& mine) const = 0;
};

}  // namespace rabrl
