#!/usr/bin/python3
"""Learn from the example map with rabrl's Python package and draw what was learned.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/learn_and_plot.py --out fig.png

Panels: the learned costmap (world metres, y up) with the demonstrations and a planned path,
each terrain class's posterior marginal over W with its entropy, and tau's posterior summary.
"""
import argparse
import os

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import rabrl  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
SMALL = os.path.join(HERE, "..", "small")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--map", default=os.path.join(SMALL, "map.yaml"))
    ap.add_argument("--demos", default=os.path.join(SMALL, "demos.csv"))
    ap.add_argument("--out", default="rabrl_example.png")
    a = ap.parse_args()

    m = rabrl.read_map(a.map)
    demos = rabrl.read_demonstrations(a.demos, m)
    post = rabrl.learn(m, demos, prior="uniform")
    print(post.report())
    costs = rabrl.costmap(m, post.selected)
    start, goal = (1.0, 1.0), (19.0, 14.0)
    path = rabrl.plan(m, costs, start, goal)

    ox, oy, _ = m.origin
    extent = [ox, ox + m.width * m.resolution, oy, oy + m.height * m.resolution]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.5), gridspec_kw={"width_ratios": [1.4, 1]})
    shown = np.ma.masked_invalid(costs)  # obstacles (inf) left blank
    im = ax.imshow(shown, extent=extent, origin="upper", cmap="viridis_r")
    fig.colorbar(im, ax=ax, label="cost per cell length")
    for d in demos:
        cells = rabrl.demonstration_cells(m, d)
        xy = np.array([m.cell_to_world(int(c), int(r)) for c, r in cells])
        ax.plot(xy[:, 0], xy[:, 1], "w-", lw=2, label=f"demonstration {d.name}")
    ax.plot(path["xy"][:, 0], path["xy"][:, 1], "r--", lw=2,
            label=f"plan: {path['length_m']:.1f} m, cost {path['cost']:.1f}")
    ax.set(xlabel="x (m)", ylabel="y (m)", title="risk-averse costmap")
    ax.legend(loc="lower right", fontsize=8)

    width = 0.8 / len(post.features)
    for k, name in enumerate(post.features):
        bx.bar(np.arange(len(post.values)) + k * width, post.marginals[k], width,
               label=f"{name} (H = {post.entropies[k]:.2f}, w = {post.selected[k]:.2f})")
    bx.set_xticks(np.arange(len(post.values)) + 0.4 - width / 2)
    bx.set_xticklabels([f"{v:g}" for v in post.values])
    t = post.tau
    bx.set(xlabel="weight value in W", ylabel="posterior marginal",
           title=f"marginals; tau median {t['median']:.2f} (90% {t['q05']:.2f}-{t['q95']:.2f})")
    bx.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)
    print("wrote", a.out)


if __name__ == "__main__":
    main()
