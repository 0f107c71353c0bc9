#!/usr/bin/python3
"""Figures of `rabrl reproduce` from DIR/results.json (matplotlib, Debian's python3-matplotlib)."""
import json, os, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.patches import Rectangle

out = sys.argv[1]
R = json.load(open(os.path.join(out, "results.json")))
img = plt.imread(os.path.join(out, R["map"]["image"]))
COL = {"rabrl_uniform": "tab:blue", "rabrl_dirichlet": "tab:orange", "maxent": "tab:red"}
NAME = {m["key"]: m["name"] for m in R["models"]}
MARK = {s["name"]: "os^vD"[i % 5] for i, s in enumerate(R["scenarios"])}
H, W = img.shape[0], img.shape[1]
danger = R["settings"]["danger"]

# Fig. 3 (village) / Fig. 1 left and middle (gridworld): the world, the training area and the
# scenarios.
if R["map"]["train_cols"]:
    fig, ax = plt.subplots(figsize=(7, 7))
    ax.add_patch(Rectangle((0, 0), R["map"]["train_cols"], R["map"]["train_rows"], fill=False, ec="yellow", lw=2, label="training area"))
else:
    fig, (tax, ax) = plt.subplots(1, 2, figsize=(12, 6))
    tax.imshow(plt.imread(os.path.join(out, R["map"]["training_image"])), interpolation="nearest")
    tax.set_title(f"Training environment (no {danger})")
ax.imshow(img, interpolation="nearest")
for s in R["scenarios"]:
    ax.plot(*s["start"], "w" + MARK[s["name"]], ms=9, mec="k")
    ax.plot(*s["goal"], "c" + MARK[s["name"]], ms=9, mec="k")
    ax.annotate(s["name"], s["start"], color="white", fontsize=12, xytext=(5, 5), textcoords="offset points")
ax.set_title(f"{R['settings']['world']}: start white, goal cyan; dangerous class {danger}")
if R["map"]["train_cols"]:
    ax.legend(loc="lower right")
fig.savefig(os.path.join(out, "fig_world.png"), dpi=110, bbox_inches="tight")
plt.close(fig)

# Fig. 4: trajectories of every model and run per scenario.
for s in R["scenarios"]:
    fig, ax = plt.subplots(figsize=(7, 7))
    ax.imshow(img, interpolation="nearest")
    xs, ys = [], []
    for run in R["runs"]:
        if run["scenario"] != s["name"]:
            continue
        p = run["path"]
        ax.plot([c[0] for c in p], [c[1] for c in p], color=COL[run["model"]], lw=1.5, alpha=0.7,
                label=NAME[run["model"]] if run["run"] == 0 else None)
        xs += [c[0] for c in p]; ys += [c[1] for c in p]
    pad = 25
    ax.set_xlim(max(-0.5, min(xs) - pad), min(W - 0.5, max(xs) + pad))
    ax.set_ylim(min(H - 0.5, max(ys) + pad), max(-0.5, min(ys) - pad))
    ax.plot(*s["start"], "wo", ms=9, mec="k"); ax.plot(*s["goal"], "co", ms=10, mec="k")
    ax.set_title(f"Scenario {s['name']}: trajectories of all runs")
    ax.legend(loc="best", fontsize=8)
    fig.savefig(os.path.join(out, f"fig_trajectories_{s['name']}.png"), dpi=110, bbox_inches="tight")
    plt.close(fig)

# Fig. 5: risk against path length, every run.
fig, ax = plt.subplots(figsize=(7, 5))
for run in R["runs"]:
    ax.scatter(run["length_m"], run["risk"], color=COL[run["model"]], marker=MARK[run["scenario"]], alpha=0.7)
for k, c in COL.items():
    ax.scatter([], [], color=c, label=NAME[k])
for sname, m in MARK.items():
    ax.scatter([], [], color="gray", marker=m, label=sname)
ax.set_xlabel("path length (m)"); ax.set_ylabel(f"risk (fraction of path cells on {danger})")
ax.set_title("Trade-off between risk and path length"); ax.legend(fontsize=8)
fig.savefig(os.path.join(out, "fig_scatter.png"), dpi=110, bbox_inches="tight")
plt.close(fig)

# Posterior marginals per feature.
bay = [m for m in R["models"] if "per_feature" in m]
nf = len(R["features"])
fig, axes = plt.subplots(1, nf, figsize=(3.7 * nf, 3.5), sharey=True)
for ax, f in zip(axes, R["features"]):
    W = bay[0]["W"]
    width = 0.8 / len(bay)
    for i, m in enumerate(bay):
        pf = m["per_feature"][f]
        ax.bar([x + i * width for x in range(len(W))], pf["marginal"], width, color=COL[m["key"]],
               label=f"{m['name']} (H={pf['entropy']:.3f})")
    ax.set_xticks([x + width / 2 for x in range(len(W))]); ax.set_xticklabels([str(w) for w in W])
    ax.set_title(f"marginal of w_{f}"); ax.legend(fontsize=7)
axes[0].set_ylabel("posterior probability")
fig.savefig(os.path.join(out, "fig_marginals.png"), dpi=110, bbox_inches="tight")
plt.close(fig)

# Beyond the paper: the uniform model's risk against length over CVaR levels, beside the
# paper's three models (means over every scenario and run).
if R.get("frontier"):
    fr = [f for f in R["frontier"] if f["risk"] is not None]
    fig, ax = plt.subplots(figsize=(7, 5))
    ax.plot([f["length_m"] for f in fr], [f["risk"] for f in fr], "-o", color="tab:purple",
            label=f"{NAME['rabrl_uniform']}, CVaR costmap")
    for f in fr:
        ax.annotate(f"{f['cvar_level']:g}", (f["length_m"], f["risk"]), xytext=(5, 5),
                    textcoords="offset points", fontsize=8, color="tab:purple")
    for k, c in COL.items():
        runs = [r for r in R["runs"] if r["model"] == k]
        ax.scatter([sum(r["length_m"] for r in runs) / len(runs)],
                   [sum(r["risk"] for r in runs) / len(runs)], color=c, marker="s", s=60,
                   label=NAME[k] + " (its costmap)")
    ax.set_xlabel("mean path length (m)")
    ax.set_ylabel(f"mean risk (fraction of path cells on {danger})")
    ax.set_title("Risk against length over CVaR levels (labels: level)")
    ax.legend(fontsize=8)
    fig.savefig(os.path.join(out, "fig_frontier.png"), dpi=110, bbox_inches="tight")
    plt.close(fig)
