#!/usr/bin/python3
"""Reference: the robot model's soft value iteration in vectorized numpy (plain Jacobi).

Same model as docs/model.md: free cells, 8 moves (a diagonal only when both orthogonal
neighbours are free), move cost l * (kappa - r(s')), kappa = max free reward + b, V(goal) = 0,
V(s) = -log sum_a exp(-c(s,a) - V(s')). Same stopping rule: r_k = max |Delta V| over reachable
cells, q = sqrt(r_k / r_{k-2}); stop when r_k < 1e-3 and r_k q / (1 - q) <= tol. Value iteration
starts from V = +inf off the goal, so the rule applies once every reachable cell is finite.
"""
import numpy as np

SQ2 = np.sqrt(2.0)
MOVES = [(1, 0, 1.0), (-1, 0, 1.0), (0, 1, 1.0), (0, -1, 1.0),
         (1, 1, SQ2), (-1, 1, SQ2), (1, -1, SQ2), (-1, -1, SQ2)]


def shift(a, dc, dr, fill):
    """out[r, c] = a[r + dr, c + dc], `fill` outside."""
    h, w = a.shape
    out = np.full_like(a, fill)
    rs, re = max(0, -dr), min(h, h - dr)
    cs, ce = max(0, -dc), min(w, w - dc)
    out[rs:re, cs:ce] = a[rs + dr:re + dr, cs + dc:ce + dc]
    return out


def solve(free, reward, goal, b=2.0, tol=1e-6, max_iter=100000):
    """free: bool (H, W); reward: float (H, W); goal: (col, row). Returns V (inf unreachable), iters."""
    kappa = reward[free].max() + b
    unit = np.where(free, kappa - reward, np.inf)
    allowed, cost = [], []
    for dc, dr, l in MOVES:
        ok = free & shift(free, dc, dr, False)
        if dc and dr:
            ok &= shift(free, dc, 0, False) & shift(free, 0, dr, False)
        allowed.append((dc, dr, ok))
        cost.append(np.where(ok, l * shift(unit, dc, dr, np.inf), np.inf))
    gc, gr = goal
    V = np.full(free.shape, np.inf)
    V[gr, gc] = 0.0
    r1 = r2 = np.inf
    for it in range(1, max_iter + 1):
        x = np.stack([c + shift(V, dc, dr, np.inf) for (dc, dr, _), c in zip(allowed, cost)])
        m = x.min(axis=0)
        finite = np.isfinite(m)
        with np.errstate(invalid="ignore", over="ignore"):
            s = np.exp(m[None] - x).sum(axis=0)
        Vn = np.where(finite, m - np.log(np.where(finite, s, 1.0)), np.inf)
        Vn[gr, gc] = 0.0
        newly = np.isfinite(Vn) & ~np.isfinite(V)
        both = np.isfinite(Vn) & np.isfinite(V)
        res = np.abs(Vn[both] - V[both]).max() if both.any() else np.inf
        V = Vn
        if newly.any():
            r1 = r2 = np.inf
            continue
        if res == 0.0:
            return V, it
        if np.isfinite(r2):
            q = np.sqrt(res / r2)
            if q < 1 and res < 1e-3 and res * q / (1 - q) <= tol:
                return V, it
        r2, r1 = r1, res
    raise RuntimeError("did not converge")
