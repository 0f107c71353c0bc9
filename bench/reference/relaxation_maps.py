#!/usr/bin/python3
"""Plain Gauss-Seidel against the adaptive over-relaxation (SolverOptions::adaptive_relaxation)
on every MovingAI and Warcraft III map of tests/data (or DATA): two seeded random goals and weight vectors per
map, one solve each with `solve_map` (tolerance 1e-6), sweeps, seconds and the largest
|V difference| at 200 sampled free cells (docs/model.md).
    /usr/bin/python3 bench/reference/relaxation_maps.py [BUILD] [DATA]"""
import glob, os, random, subprocess, sys

build = sys.argv[1] if len(sys.argv) > 1 else 'build'
data = sys.argv[2] if len(sys.argv) > 2 else os.path.join('tests', 'data')
maps = sorted(glob.glob(os.path.join(data, 'movingai', '*.map')) +
              glob.glob(os.path.join(data, 'movingai', 'wc3', '*.map')))
rng = random.Random(3)
print(f"{'map':24s} {'goal':>12s} {'w (ground,swamp,water)':>24s} {'GS sweeps':>9s} {'s':>7s}"
      f" {'relaxed':>8s} {'s':>7s} {'max |dV|':>9s}")
for path in maps:
    rows = open(path).read().split('\n')
    h, w = int(rows[1].split()[1]), int(rows[2].split()[1])
    grid = rows[4:4 + h]
    free = [(c, r) for r in range(h) for c in range(w) if grid[r][c] in '.GSW']
    ground = [(c, r) for (c, r) in free if grid[r][c] in '.G']
    for trial in range(2):
        goal = rng.choice(ground)
        weights = rng.choice(['0,-1,-2', '-2,-1,0', '0,-3,-1', '-1,0,-2'])
        cells = rng.sample(free, 200)
        stdin = '\n'.join(f'{c} {r}' for c, r in cells)
        result = {}
        for relax in (0, 1):
            run = subprocess.run([os.path.join(build, 'bench', 'solve_map'), path, str(goal[0]),
                                  str(goal[1]), weights, 'forward', '1', str(relax)],
                                 input=stdin, capture_output=True, text=True, check=True)
            lines = run.stdout.split('\n')
            values = [float(l.split()[3]) for l in lines[2:] if l.startswith('V')]
            result[relax] = (float(lines[0].split()[1]), int(lines[1].split()[1]), values)
        diff = max((abs(a - b) for a, b in zip(result[0][2], result[1][2]) if a != float('inf')),
                   default=0.0)
        print(f"{os.path.basename(path):24s} {str(goal):>12s} {weights:>24s} {result[0][1]:9d}"
              f" {result[0][0]:7.3f} {result[1][1]:8d} {result[1][0]:7.3f} {diff:9.2e}")
