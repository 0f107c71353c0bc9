#!/usr/bin/env python3
"""Projects `mpirun -n N rabrl learn` to 8-64 machines from a measured 1-process and 2-rank run
(docs/benchmarks.md, "Sharding").

    /usr/bin/python3 bench/shard_projection.py OUT [TOTAL PRIOR]

OUT is a folder of bench/many_classes.sh run with RANKS="1 2" (its model-TOTAL-PRIOR-1 and
-2 folders; default TOTAL 24, PRIOR uniform). Measured, from the two model.json: the in-process
times (timings.total_s, likelihood_s), the solves and the quadrature's refinements. Projected,
for N machines of this VM's 2 cores, one rank of 2 threads each:

    T(N) = S + (1 + f) * c * solves / (2 N) + G * (alpha * log2(N) + bytes / beta)

S: the part outside the likelihood (reading, the model, outputs), measured; c: core-seconds
per solve, measured (2 x likelihood_s / solves of the 1-process run); f: the 2-rank run's
time beyond S + c * solves / 2, as a fraction of that compute (the static deal's imbalance,
every rank's own goal orders, the gathers on one machine), measured, and assumed to stay that
fraction of each rank's share; G: gathers (two per batch of the tau
quadrature: the classes' bounds, the leading classes' initial nodes, the other classes' not
bounded away, the lower ends and each refinement; the batches are taken as equal, which
overstates the gathers' count of solves); bytes: per gather, every
solve's values (its sweeps and a log-likelihood per drive toward its goal, 8 bytes each);
alpha = 50 us per step of the allgather's log2(N) steps and beta = 1 GB/s per machine (10 GbE):
assumptions, not measurements. Also the granularity: a batch is dealt in chunks of 32 solves,
so no rank can get less than one chunk.
"""
import json
import math
import os
import sys

ALPHA = 50e-6  # s per allgather step (assumed: a switched 10 GbE LAN)
BETA = 1e9  # bytes per s received per machine (assumed)
CHUNK = 32  # solves per dealt chunk (src/batch_evaluator.cpp)


def main():
    out = sys.argv[1]
    total = sys.argv[2] if len(sys.argv) > 2 else "24"
    prior = sys.argv[3] if len(sys.argv) > 3 else "uniform"
    one = json.load(open(os.path.join(out, f"model-{total}-{prior}-1", "model.json")))
    two = json.load(open(os.path.join(out, f"model-{total}-{prior}-2", "model.json")))
    solves = one["solves"]
    drives = one["settings"]["demonstrations"]
    t1, l1 = one["timings"]["total_s"], one["timings"]["likelihood_s"]
    t2 = two["timings"]["total_s"]
    serial = t1 - l1
    c = 2 * l1 / solves  # core-seconds per solve
    f = max(0.0, t2 - (serial + c * solves / 2)) / (c * solves / 2)
    quadrature = one["tau"]["quadrature"]
    batches = (4 if "classes_never_solved" in quadrature else 2) + quadrature["refinements"]
    gathers = 2 * batches
    per_batch = solves / batches
    # Per solve: its sweeps (first goal only, counted here for every solve) and one
    # log-likelihood per drive toward its goal (drives / goals on average; here every drive
    # has its own goal at most).
    bytes_per_gather = per_batch / 2 * (1 + drives) * 8 + 16
    print(f"measured ({out}, {total} classes, {prior}): 1 process x 2 threads {t1:.2f} s "
          f"(likelihood {l1:.2f} s, the rest {serial:.2f} s), 2 ranks x 1 thread {t2:.2f} s; "
          f"{solves} solves in {batches} batches, c = {1e3 * c:.2f} core-ms per solve, "
          f"f = {f:.2f}")
    print()
    print("| machines (2 cores each) | compute | gathers | projected total | speed-up over 1 machine |")
    print("|---|---|---|---|---|")
    for n in (1, 2, 8, 16, 32, 64):
        # Granularity: each batch's chunks over n ranks.
        chunks = math.ceil(per_batch / CHUNK)
        share = max(per_batch / n, CHUNK * (1 if chunks <= n else chunks / n))
        compute = batches * share * c / 2
        comm = 0.0 if n == 1 else gathers * (ALPHA * math.log2(n) + bytes_per_gather / BETA)
        total_s = serial + compute * (1 + (f if n > 1 else 0.0)) + comm
        kind = "measured" if n == 1 else "projected"
        shown = t1 if n == 1 else total_s
        print(f"| {n} ({kind}) | {compute:.2f} s | {comm * 1e3:.1f} ms | {shown:.2f} s | "
              f"{t1 / shown:.1f}x |")
    print()
    print(f"The 2-rank run measured on this one 2-core machine (1 thread per rank): {t2:.2f} s.")


if __name__ == "__main__":
    main()
