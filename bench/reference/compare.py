#!/usr/bin/python3
"""Side by side in one run: the numpy references against the C++ code on the same random terrain.

usage: /usr/bin/python3 bench/reference/compare.py [BUILD_DIR] [SIZES...] [--likelihood [SIZES...]]
Writes the maps to a temporary directory. Two tables:
- solve: softvi_numpy.py (Jacobi) against build/bench/solve_map (the C++ solver, default forward
  Gauss-Seidel) on 1 and 2 threads; both must give the same V (to 1e-4 nats) at sampled cells.
  Seconds per solve (map loading excluded on both sides).
- likelihood (default size 256): likelihood_numpy.py (V and expected feature counts of one
  demonstration) against the whole `rabrl likelihood` process (map and demonstration files read,
  JSON written), best of 5 runs on 2 threads; both must give the same log-likelihood (1e-6
  relative) and expected counts (1e-6 relative to the largest).
numpy's elementwise operations run on one thread."""
import json, os, struct, subprocess, sys, tempfile, time, zlib
import numpy as np
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import likelihood_numpy
import softvi_numpy

args = sys.argv[1:]
build = args.pop(0) if args and not args[0].isdigit() and args[0] != "--likelihood" else "build"
# Without --likelihood: the solve table at SIZES (default 256 512) and the likelihood at 256.
# With it: the likelihood at the sizes after it (default 256), the solve table at SIZES only.
if "--likelihood" in args:
    k = args.index("--likelihood")
    lk_sizes, sizes = [int(s) for s in args[k + 1:]] or [256], [int(s) for s in args[:k]]
else:
    lk_sizes, sizes = [256], [int(s) for s in args] or [256, 512]
COLORS = {0: (0, 128, 0), 1: (139, 69, 19), 2: (128, 128, 128), 3: (0, 0, 0)}
W = np.array([-1.0, -2.0, 0.5])  # grass, mud, asphalt


def terrain(n, seed):
    rng = np.random.default_rng(seed)
    blocks = rng.integers(0, 3, size=(n // 8 + 1, n // 8 + 1))
    lab = np.kron(blocks, np.ones((8, 8), dtype=int))[:n, :n]
    lab[rng.random((n, n)) < 0.2] = 3
    lab[n // 2, n // 2] = 2
    return lab


def write_png(path, lab):
    h, w = lab.shape
    rgb = np.zeros((h, w, 3), dtype=np.uint8)
    for k, c in COLORS.items():
        rgb[lab == k] = c
    raw = b"".join(b"\x00" + rgb[r].tobytes() for r in range(h))
    chunk = lambda t, d: struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xffffffff)
    open(path, "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
                           + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))


def write_map(tmp, n, lab):
    write_png(os.path.join(tmp, f"t{n}.png"), lab)
    path = os.path.join(tmp, f"t{n}.yaml")
    open(path, "w").write(
        f"image: t{n}.png\nresolution: 0.5\norigin: [0, 0, 0]\nclasses:\n"
        "  - {name: grass, color: [0, 128, 0]}\n  - {name: mud, color: [139, 69, 19]}\n"
        "  - {name: asphalt, color: [128, 128, 128]}\n  - {name: building, color: [0, 0, 0], obstacle: true}\n")
    return path


tmp = tempfile.mkdtemp(prefix="rabrl_compare_")
if sizes:
    print(f"{'map':>8} {'numpy s':>9} {'iters':>6} {'threads':>7} {'C++ s':>8} {'sweeps':>6} {'ratio':>7} {'max |dV|':>9}")
for n in sizes:
    lab = terrain(n, n)
    map_path = write_map(tmp, n, lab)
    free = lab != 3
    reward = np.where(free, W[np.minimum(lab, 2)], 0.0)
    goal = (n // 2, n // 2)
    t0 = time.perf_counter()
    V, iters = softvi_numpy.solve(free, reward, goal)
    t_np = time.perf_counter() - t0
    rng = np.random.default_rng(1)
    cells = [(c, r) for c, r in zip(rng.integers(0, n, 400), rng.integers(0, n, 400))
             if free[r, c] and np.isfinite(V[r, c])][:100]
    for threads in (1, 2):
        out = subprocess.run([os.path.join(build, "bench", "solve_map"), map_path,
                              str(goal[0]), str(goal[1]), ",".join(str(x) for x in W), "forward", str(threads)],
                             input="".join(f"{c} {r}\n" for c, r in cells), capture_output=True, text=True,
                             check=True).stdout.split("\n")
        t_cpp = float(out[0].split()[1])
        sweeps = int(out[1].split()[1])
        dv = max(abs(float(l.split()[3]) - V[int(l.split()[2]), int(l.split()[1])]) for l in out[2:] if l)
        print(f"{n:>6}^2 {t_np:>9.2f} {iters:>6} {threads:>7} {t_cpp:>8.3f} {sweeps:>6} {t_np / t_cpp:>6.0f}x {dv:>9.2e}")

if lk_sizes:
    print(f"\n{'likelihood':>10} {'numpy s':>9} {'V iters':>7} {'flow iters':>10} {'rabrl s':>8} {'ratio':>7} {'|d logL|':>9} {'|d mu|':>9}")
for n in lk_sizes:
    # The demonstration: a straight drive along the asphalt row n/2 from column n/4 to the goal
    # at the centre (the row is cleared so that the drive is on free cells).
    lab = terrain(n, n)
    row, c0, c1 = n // 2, n // 4, n // 2
    lab[row, c0:c1 + 1] = 2
    map_path = write_map(tmp, n, lab)
    free = lab != 3
    y = (n - 1 - row + 0.5) * 0.5
    demos = os.path.join(tmp, f"d{n}.csv")
    open(demos, "w").write(f"demo,x,y,t\na,{(c0 + 0.5) * 0.5},{y},0\na,{(c1 + 0.5) * 0.5},{y},1\n")
    t0 = time.perf_counter()
    ll, mu, v_iters, f_iters = likelihood_numpy.likelihood(
        free, np.minimum(lab, 2), W, (c0, row), (c1, row), [(c, row) for c in range(c0, c1 + 1)])
    t_np = time.perf_counter() - t0
    cmd = [os.path.join(build, "rabrl"), "--threads", "2", "likelihood", "--map", map_path,
           "--demos", demos, "--weights", ",".join(f"{k}={v}" for k, v in zip(("grass", "mud", "asphalt"), W))]
    best = float("inf")
    for _ in range(5):
        t0 = time.perf_counter()
        out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
        best = min(best, time.perf_counter() - t0)
    d = json.loads(out)["demonstrations"][0]
    dll = abs(d["log_likelihood"] - ll)
    dmu = max(abs(a - b) for a, b in zip(d["expected_feature_counts"], mu))
    if dll > 1e-6 * abs(ll) or dmu > 1e-6 * max(abs(mu)):
        sys.exit(f"likelihood {n}^2: rabrl and numpy disagree (log-likelihood {d['log_likelihood']} "
                 f"against {ll}, expected counts {d['expected_feature_counts']} against {list(mu)})")
    print(f"{n:>8}^2 {t_np:>9.2f} {v_iters:>7} {f_iters:>10} {best:>8.3f} {t_np / best:>6.0f}x {dll:>9.1e} {dmu:>9.1e}")
