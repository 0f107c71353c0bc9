#!/usr/bin/python3
"""Path-CVaR planning (`rabrl plan --risk path-cvar:0.9`) against BROIL's LP (Brown et al. 2020)
on one 60 x 60 problem: the same map, posterior and objective, CVaR_0.9 of the path's cost.

BROIL's LP (lambda = 0, pure CVaR; occupancy flows of a stochastic policy, Rockafellar-Uryasev):
  min t + 1/(1 - a) sum_k p_k u_k
  s.t. u_k >= sum_e c_k(e) x_e - t, u_k >= 0, x >= 0, flow out - in = 1 at the start, -1 at the
  goal, 0 elsewhere,
solved with SciPy's HiGHS (Debian's python3-scipy). Its optimum is the game's value, which
bounds rabrl's randomised CVaR from below and its lower bound from above.

Usage: [BETA=0.002] /usr/bin/python3 bench/broil_compare.py build [seed]  (BETA: learn --beta; a
small one keeps the posterior broad, so that the CVaR path differs from the mean path)
"""
import csv, math, os, random, subprocess, sys, tempfile, time
import numpy as np
import scipy.sparse as sp
from scipy.optimize import linprog

build = sys.argv[1] if len(sys.argv) > 1 else "build"
seed = int(sys.argv[2]) if len(sys.argv) > 2 else 1
rabrl = os.path.join(build, "rabrl")
N, A = 60, 0.9
rng = random.Random(seed)
tmp = tempfile.mkdtemp(prefix="rabrl_broil_")

# The map: 6 x 6 blocks of ground, swamp or water, 8% trees, free corners (MovingAI).
chars = [["."] * N for _ in range(N)]
for br in range(0, N, 6):
    for bc in range(0, N, 6):
        ch = rng.choice(".....SSW")
        for r in range(br, br + 6):
            for c in range(bc, bc + 6):
                chars[r][c] = ch
for r in range(N):
    for c in range(N):
        if rng.random() < 0.08:
            chars[r][c] = "T"
for r, c in [(0, 0), (0, 1), (1, 0), (N - 1, N - 1), (N - 2, N - 1), (N - 1, N - 2), (N - 1, 0), (0, N - 1)]:
    chars[r][c] = "."
mpath = os.path.join(tmp, "m.map")
with open(mpath, "w") as f:
    f.write(f"type octile\nheight {N}\nwidth {N}\nmap\n" + "\n".join("".join(r) for r in chars) + "\n")

def run(args):
    t0 = time.perf_counter()
    out = subprocess.run([rabrl] + args, check=True, capture_output=True, text=True).stdout
    return out, time.perf_counter() - t0

# Demonstrations: the cheapest paths under ground 1, swamp -1, water -2 between three pairs.
rows = ["demo,x,y"]
for k, (s, g) in enumerate([("0.5,59.5", "59.5,0.5"), ("0.5,0.5", "59.5,59.5"), ("59.5,59.5", "0.5,59.5")]):
    p = os.path.join(tmp, f"d{k}.csv")
    run(["plan", "--map", mpath, "--weights", "ground=1,swamp=-1,water=-2", "--start", s, "--goal", g, "--out", p])
    for r in csv.DictReader(open(p)):
        rows.append(f"d{k},{r['x']},{r['y']}")
dpath = os.path.join(tmp, "demos.csv")
open(dpath, "w").write("\n".join(rows) + "\n")
run(["--quiet", "learn", "--map", mpath, "--demos", dpath, "--beta", os.environ.get("BETA", "0.002"), "--out", os.path.join(tmp, "model")])

# rabrl: path CVaR with its bounds (whole process).
out, t_rabrl = run(["plan", "--map", mpath, "--model", os.path.join(tmp, "model", "model.json"),
                    "--risk", f"path-cvar:{A}", "--start", "0.5,0.5", "--goal", "59.5,59.5"])
res = {l.split(":")[0]: float(l.split(":")[1].split("#")[0]) for l in out.splitlines()
       if l.split(":")[0] in ("cvar", "lower_bound", "randomised_cvar", "iterations", "distinct_paths")}

# BROIL's LP on the same problem.
t0 = time.perf_counter()
table = list(csv.reader(open(os.path.join(tmp, "model", "posterior.csv"))))
head = table[0]
feats = [h for h in head if h in ("ground", "swamp", "water")]
fi = [head.index(f) for f in feats]
pi = head.index("posterior")
W = np.array([[float(r[i]) for i in fi] for r in table[1:]])
P = np.array([float(r[pi]) for r in table[1:]])
keep = P > 0
W, P = W[keep], P[keep] / P[keep].sum()
cls = {".": "ground", "S": "swamp", "W": "water"}
free = np.array([[chars[r][c] in cls for c in range(N)] for r in range(N)])
phi = np.zeros((N, N, len(feats)))
for r in range(N):
    for c in range(N):
        if free[r, c]:
            phi[r, c, feats.index(cls[chars[r][c]])] = 1.0
R = phi @ W.T  # N x N x K rewards
rmax = np.array([R[..., k][free].max() for k in range(len(P))])
cost = rmax[None, None, :] - R + 2.0  # base cost 2, as learn's default
idx = -np.ones((N, N), dtype=int)
idx[free] = np.arange(free.sum())
edges, ecost = [], []
for r in range(N):
    for c in range(N):
        if not free[r, c]:
            continue
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                if (dr or dc) and 0 <= r + dr < N and 0 <= c + dc < N and free[r + dr, c + dc]:
                    if dr and dc and not (free[r, c + dc] and free[r + dr, c]):
                        continue
                    edges.append((idx[r, c], idx[r + dr, c + dc]))
                    ecost.append((math.sqrt(2) if dr and dc else 1.0) * cost[r + dr, c + dc])
E, V, K = len(edges), int(free.sum()), len(P)
C = np.array(ecost)  # E x K
# Variables: x (E), t, u (K).
obj = np.concatenate([np.zeros(E), [1.0], P / (1 - A)])
src = np.array([e[0] for e in edges]); dst = np.array([e[1] for e in edges])
flow = sp.coo_matrix((np.concatenate([np.ones(E), -np.ones(E)]),
                      (np.concatenate([src, dst]), np.concatenate([np.arange(E), np.arange(E)]))), shape=(V, E))
A_eq = sp.hstack([flow, sp.csr_matrix((V, 1 + K))]).tocsr()
b_eq = np.zeros(V)
b_eq[idx[N - 1, 0]] = 1.0  # start (0.5, 0.5): the bottom-left cell (row 0 is the top)
b_eq[idx[0, N - 1]] = -1.0  # goal (59.5, 59.5): top-right
A_ub = sp.hstack([sp.csr_matrix(C.T), -np.ones((K, 1)), -sp.eye(K)]).tocsr()  # C_k x - t - u_k <= 0
bounds = [(0, None)] * E + [(None, None)] + [(0, None)] * K
lp = linprog(obj, A_ub=A_ub, b_ub=np.zeros(K), A_eq=A_eq, b_eq=b_eq, bounds=bounds, method="highs")
t_lp = time.perf_counter() - t0
assert lp.status == 0, lp.message
print(f"60 x 60 map, {V} free cells, {E} moves, {K} posterior vectors, CVaR level {A}, seed {seed}")
print("| method | CVaR_0.9 of C(xi) | time (s) |")
print("|---|---|---|")
print(f"| rabrl plan --risk path-cvar:0.9: one path | {res['cvar']:.4f} | {t_rabrl:.3f} (whole process, {int(res['iterations'])} A* rounds) |")
print(f"| rabrl: randomised path (mixture of its {int(res['distinct_paths'])} paths) | {res['randomised_cvar']:.4f} | |")
print(f"| rabrl: lower bound | {res['lower_bound']:.4f} | |")
print(f"| BROIL's LP (SciPy HiGHS, stochastic policy) | {lp.fun:.4f} | {t_lp:.3f} (building and solving) |")
ok = res["lower_bound"] <= lp.fun * (1 + 1e-7) and lp.fun <= res["randomised_cvar"] * (1 + 1e-7)
print("LP value between rabrl's bounds:", "yes" if ok else "NO")
