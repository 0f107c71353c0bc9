#!/usr/bin/python3
"""`rabrl learn` on the 512^2 workload of bench/learn_512.sh from Python against the command line.

usage: /usr/bin/python3 bench/python_vs_cli.py [BUILD] [WORKLOAD_DIR]
WORKLOAD_DIR holds map.yaml and demos.csv as bench/learn_512.sh writes them (run it first; default
out/bench-learn-512). Both sides read the map and the demonstrations and compute the flat
prior's posterior with tau marginalised on 2 threads; the CLI also writes its two files. Runs
alternate, 3 each; prints each side's best and the ratio (docs/benchmarks.md)."""
import os
import subprocess
import sys
import tempfile
import time

build = sys.argv[1] if len(sys.argv) > 1 else "build"
work = sys.argv[2] if len(sys.argv) > 2 else "out/bench-learn-512"
sys.path.insert(0, os.path.join(build, "python"))
import rabrl  # noqa: E402

m_path, d_path = os.path.join(work, "map.yaml"), os.path.join(work, "demos.csv")
out = tempfile.mkdtemp(prefix="rabrl_pycli_")
py, cli = [], []
for _ in range(3):
    t = time.perf_counter()
    m = rabrl.read_map(m_path)
    p = rabrl.learn(m, rabrl.read_demonstrations(d_path, m), prior="flat", threads=2)
    py.append(time.perf_counter() - t)
    t = time.perf_counter()
    subprocess.run([os.path.join(build, "rabrl"), "--quiet", "--threads", "2", "learn", "--map",
                    m_path, "--demos", d_path, "--method", "rabrl", "--prior", "flat", "--out", out],
                   check=True, stdout=subprocess.DEVNULL)
    cli.append(time.perf_counter() - t)
print(f"python rabrl.learn: {min(py):.2f} s (runs {', '.join(f'{x:.2f}' for x in py)})")
print(f"rabrl learn (CLI):  {min(cli):.2f} s (runs {', '.join(f'{x:.2f}' for x in cli)})")
print(f"ratio python / CLI: {min(py) / min(cli):.3f}")
