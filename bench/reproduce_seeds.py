#!/usr/bin/python3
"""`rabrl reproduce` on several seeds and the paper's pattern checked on each (docs/experiment.md).

usage: /usr/bin/python3 bench/reproduce_seeds.py [BUILD_DIR] [FIRST LAST] [-- extra reproduce options]
Runs `BUILD/rabrl --threads 2 --seed S reproduce --no-figures` for seeds FIRST..LAST (default
1..10) into a temporary directory and checks, from each results.json, the pattern of the paper's
Tables I-III: mud has the highest entropy in both RABRL models; asphalt's entropy is below 0.1;
the uniform prior gives mud the lowest weight; MaxEnt IRL leaves mud at exactly 0; each RABRL
model's mean risk is at most MaxEnt's in every scenario and exactly 0 in at least two. Prints one
line per seed and exits 1 if the pattern fails on any."""
import json, os, subprocess, sys, tempfile, time

args = sys.argv[1:]
extra = []
if "--" in args:
    extra = args[args.index("--") + 1:]
    args = args[:args.index("--")]
build = args.pop(0) if args and not args[0].isdigit() else "build"
first, last = (int(args[0]), int(args[1])) if len(args) >= 2 else (1, 10)
tmp = tempfile.mkdtemp(prefix="rabrl_seeds_")
every = True
for seed in range(first, last + 1):
    out = os.path.join(tmp, f"s{seed}")
    t0 = time.perf_counter()
    subprocess.run([os.path.join(build, "rabrl"), "--quiet", "--threads", "2", "--seed", str(seed),
                    "reproduce", "--no-figures", "--out", out] + extra, check=True,
                   stdout=subprocess.DEVNULL)
    seconds = time.perf_counter() - t0
    r = json.load(open(os.path.join(out, "results.json")))
    feats = r["features"]
    mud, asphalt = feats.index("mud"), feats.index("asphalt")
    models = {m["key"]: m for m in r["models"]}
    failed = []
    for key in ("rabrl_uniform", "rabrl_dirichlet"):
        h = [models[key]["per_feature"][f]["entropy"] for f in feats]
        if max(range(len(h)), key=lambda i: h[i]) != mud:
            failed.append(f"{key}: mud not the highest entropy")
        if h[asphalt] >= 0.1:
            failed.append(f"{key}: H(asphalt) = {h[asphalt]:.3g}")
    w = models["rabrl_uniform"]["weights"]
    if min(range(len(w)), key=lambda i: w[i]) != mud:
        failed.append("uniform prior: mud not the lowest weight")
    if models["maxent"]["weights"][mud] != 0.0:
        failed.append("MaxEnt: mud not at 0")
    risk = {}
    for x in r["runs"]:
        risk.setdefault((x["scenario"], x["model"]), []).append(x["risk"])
    mean = {k: sum(v) / len(v) for k, v in risk.items()}
    scenarios = sorted({k[0] for k in mean})
    for key in ("rabrl_uniform", "rabrl_dirichlet"):
        worse = [s for s in scenarios if mean[(s, key)] > mean[(s, "maxent")]]
        if worse:
            failed.append(f"{key}: risk above MaxEnt's in {','.join(worse)}")
        if sum(mean[(s, key)] == 0.0 for s in scenarios) < 2:
            failed.append(f"{key}: risk 0 in fewer than two scenarios")
    cells = "  ".join(f"{s} " + "/".join(f"{mean[(s, k)]:.4f}" for k in
                                         ("rabrl_uniform", "rabrl_dirichlet", "maxent"))
                      for s in scenarios)
    print(f"seed {seed:>2} {seconds:5.1f} s  risk (uniform/dirichlet/maxent) {cells}  "
          + ("pattern holds" if not failed else "FAILS: " + "; ".join(failed)))
    every = every and not failed
print("the pattern holds on every seed" if every else "the pattern fails on some seed")
sys.exit(0 if every else 1)
