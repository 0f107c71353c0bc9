#!/usr/bin/python3
"""Reference: what `rabrl likelihood` computes for one demonstration, in vectorized numpy.

The soft values V come from softvi_numpy.solve (plain Jacobi value iteration, same model and
stopping rule). The policy is pi(s -> s') = exp(V(s) - c(s, a) - V(s')); expected visits solve
D(s') = [s' = start] + sum_{s != goal} D(s) pi(s -> s') by Jacobi iteration until the largest
relative change is below `rel_tol`. The expected counts are length-weighted over entered cells,
mu = sum_{s, a} D(s) pi(s, a) l(a) phi(s'), as docs/model.md defines them; the log-likelihood is
log P(xi) = -C(xi) + V(start).
"""
import numpy as np

import softvi_numpy
from softvi_numpy import MOVES, shift


def likelihood(free, labels, weights, start, goal, path, b=2.0, rel_tol=1e-11, max_iter=1000000):
    """free: bool (H, W); labels: int (H, W), the feature index of each free cell; weights: one
    per feature; start, goal: (col, row); path: list of (col, row) cells from start to goal.
    Returns (log_likelihood, expected feature counts, V iterations, flow iterations)."""
    weights = np.asarray(weights, dtype=float)
    reward = np.where(free, weights[np.where(free, labels, 0)], 0.0)
    V, v_iters = softvi_numpy.solve(free, reward, goal, b=b)
    kappa = reward[free].max() + b
    unit = np.where(free, kappa - reward, np.inf)
    gc, gr = goal
    # Per move a: the probability of taking it from each cell s (0 where not allowed, at the
    # goal, which absorbs, and where V is infinite).
    probs = []
    for dc, dr, l in MOVES:
        ok = free & shift(free, dc, dr, False)
        if dc and dr:
            ok &= shift(free, dc, 0, False) & shift(free, 0, dr, False)
        with np.errstate(invalid="ignore", over="ignore"):
            p = np.exp(V - l * shift(unit, dc, dr, np.inf) - shift(V, dc, dr, np.inf))
        p = np.where(ok & np.isfinite(V), p, 0.0)
        p[gr, gc] = 0.0
        probs.append((dc, dr, l, np.nan_to_num(p)))
    sc, sr = start
    e = np.zeros(free.shape)
    e[sr, sc] = 1.0
    D = e.copy()
    for f_iters in range(1, max_iter + 1):
        Dn = e.copy()
        for dc, dr, _, p in probs:
            # Flow into s' = s + (dc, dr) from s: out[s'] = D(s' - a) pi(s' - a, a).
            Dn += shift(D * p, -dc, -dr, 0.0)
        change = np.abs(Dn - D).max() / max(Dn.max(), 1e-300)
        D = Dn
        if change <= rel_tol:
            break
    else:
        raise RuntimeError("flow did not converge")
    entered = np.zeros(free.shape)
    for dc, dr, l, p in probs:
        entered += l * shift(D * p, -dc, -dr, 0.0)
    mu = np.array([entered[free & (labels == k)].sum() for k in range(len(weights))])
    cost = 0.0
    for (c0, r0), (c1, r1) in zip(path, path[1:]):
        l = np.sqrt(2.0) if c0 != c1 and r0 != r1 else 1.0
        cost += l * unit[r1, c1]
    return -cost + V[sr, sc], mu, v_iters, f_iters
