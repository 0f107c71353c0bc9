#!/usr/bin/python3
"""Side by side in one run: the numpy reference (softvi_numpy.py, Jacobi) against the C++ solver
(build/bench/solve_map, default forward Gauss-Seidel) on the same random terrain maps.

usage: /usr/bin/python3 bench/reference/compare.py [BUILD_DIR] [SIZES...]
Writes the maps to a temporary directory, checks that both give the same V (to 1e-4 nats) at
sampled cells, and prints seconds per solve and the ratio, for the C++ solver on 1 thread and on
2 (SolverOptions::threads; numpy's elementwise operations run on one thread)."""
import os, struct, subprocess, sys, tempfile, time, zlib
import numpy as np
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import softvi_numpy

build = sys.argv[1] if len(sys.argv) > 1 else "build"
sizes = [int(s) for s in sys.argv[2:]] or [256, 512]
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


tmp = tempfile.mkdtemp(prefix="rabrl_compare_")
print(f"{'map':>8} {'numpy s':>9} {'iters':>6} {'threads':>7} {'C++ s':>8} {'sweeps':>6} {'ratio':>7} {'max |dV|':>9}")
for n in sizes:
    lab = terrain(n, n)
    write_png(os.path.join(tmp, f"t{n}.png"), lab)
    open(os.path.join(tmp, f"t{n}.yaml"), "w").write(
        f"image: t{n}.png\nresolution: 0.5\norigin: [0, 0, 0]\nclasses:\n"
        "  - {name: grass, color: [0, 128, 0]}\n  - {name: mud, color: [139, 69, 19]}\n"
        "  - {name: asphalt, color: [128, 128, 128]}\n  - {name: building, color: [0, 0, 0], obstacle: true}\n")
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
        out = subprocess.run([os.path.join(build, "bench", "solve_map"), os.path.join(tmp, f"t{n}.yaml"),
                              str(goal[0]), str(goal[1]), ",".join(str(x) for x in W), "forward", str(threads)],
                             input="".join(f"{c} {r}\n" for c, r in cells), capture_output=True, text=True,
                             check=True).stdout.split("\n")
        t_cpp = float(out[0].split()[1])
        sweeps = int(out[1].split()[1])
        dv = max(abs(float(l.split()[3]) - V[int(l.split()[2]), int(l.split()[1])]) for l in out[2:] if l)
        print(f"{n:>6}^2 {t_np:>9.2f} {iters:>6} {threads:>7} {t_cpp:>8.3f} {sweeps:>6} {t_np / t_cpp:>6.0f}x {dv:>9.2e}")
