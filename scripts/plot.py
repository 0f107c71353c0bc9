#!/usr/bin/python3
"""`rabrl plot`: a map, costmaps or uncertainty maps in world metres with paths overlaid.

Reads DIR/spec.json written by `rabrl plot` and writes DIR/plot.png (matplotlib, Debian's
python3-matplotlib). Costmaps share one colour scale; obstacle cells keep their class colour
(water and buildings stay apart); paths and demonstrations are drawn from their CSV x, y columns.
"""
import csv, json, os, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib import patheffects
from matplotlib.patches import Patch
import numpy as np

d = sys.argv[1]
S = json.load(open(os.path.join(d, "spec.json")))
M = S["map"]
W, H, res = M["width"], M["height"], M["resolution"]
ox, oy = M["origin"]
extent = [ox, ox + W * res, oy, oy + H * res]  # row 0 at the top: y up in metres
labels = np.array(M["labels"], dtype=np.int64).reshape(H, W)
tab = plt.get_cmap("tab20")
colours = np.array([np.array(c["color"]) / 255.0 if c["color"] is not None else np.array(tab(k % 20)[:3])
                    for k, c in enumerate(M["classes"])])
rgb = colours[labels]

def read_paths(path):
    groups = {}
    with open(path) as f:
        rows = [r for r in f if r.strip() and not r.startswith("#")]
    reader = csv.DictReader(rows)
    for r in reader:
        key = r.get("demo", os.path.basename(path))
        groups.setdefault(key, ([], []))
        groups[key][0].append(float(r["x"]))
        groups[key][1].append(float(r["y"]))
    return groups

panels = S["costmaps"] or [None]
arrays = [np.load(c["path"]).astype(np.float64) for c in S["costmaps"]]
finite = [a[np.isfinite(a)] for a in arrays]
vmin = min((f.min() for f in finite if f.size), default=0.0)
vmax = max((f.max() for f in finite if f.size), default=1.0)
if vmax <= vmin:
    vmax = vmin + 1.0
aspect = H / W
fig, axes = plt.subplots(1, len(panels), figsize=(6.2 * len(panels) + 3.5, 6.2 * aspect + 1.0),
                         squeeze=False, constrained_layout=True)
axes = axes[0]
im = None
path_colours = plt.get_cmap("Set1")
for i, (ax, c) in enumerate(zip(axes, panels)):
    if c is None:
        ax.imshow(rgb, extent=extent, origin="upper", interpolation="nearest")
        ax.set_title(S["title"] or "map")
    else:
        a = arrays[i]
        im = ax.imshow(np.ma.masked_invalid(a), extent=extent, origin="upper",
                       interpolation="nearest", cmap="viridis_r", vmin=vmin, vmax=vmax)
        # Obstacles in their class colour, over the costmap's lethal cells.
        over = np.zeros((H, W, 4))
        obst = ~np.isfinite(a)
        over[obst, :3] = rgb[obst]
        over[obst, 3] = 1.0
        ax.imshow(over, extent=extent, origin="upper", interpolation="nearest")
        ax.set_title(c["name"] if not S["title"] else S["title"] + ": " + c["name"])
    n = 0
    for k, p in enumerate(S["paths"]):
        for name, (xs, ys) in read_paths(p["path"]).items():
            tag = os.path.basename(p["path"]) + ": " + name if len(S["paths"]) > 1 else name
            ax.plot(xs, ys, "-", lw=2, color=path_colours(n % 9), label=tag if i == 0 else None)
            n += 1
    if S["demos"]:
        outline = [patheffects.Stroke(linewidth=3, foreground="black"), patheffects.Normal()]
        for j, (name, (xs, ys)) in enumerate(read_paths(S["demos"]).items()):
            ax.plot(xs, ys, "--", lw=1.5, color="white", path_effects=outline,
                    label=("demonstrations" if j == 0 and i == 0 else None))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_aspect("equal")
if im is not None:
    fig.colorbar(im, ax=list(axes), label=S["label"], shrink=0.85)
present = sorted(set(labels.ravel().tolist()))
handles = [Patch(color=colours[k], label=M["classes"][k]["name"] + (" (obstacle)" if M["classes"][k]["obstacle"] else ""))
           for k in present]
lines, names = axes[0].get_legend_handles_labels()
axes[-1].legend(handles + lines, [h.get_label() for h in handles] + names, loc="upper left",
                bbox_to_anchor=(1.03, 1.0), fontsize=8)
fig.savefig(os.path.join(d, "plot.png"), dpi=100)
