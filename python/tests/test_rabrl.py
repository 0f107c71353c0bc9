"""The Python package against first principles (dense linear solves in numpy, finite
differences), the command line (same inputs, same numbers and messages), and its own promises
(views share memory, the GIL is released, errors are ValueError)."""
import json
import os
import subprocess
import sys
import threading

import numpy as np
import pytest

import rabrl

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
SMALL_MAP = os.path.join(ROOT, "examples", "small", "map.yaml")
SMALL_DEMOS = os.path.join(ROOT, "examples", "small", "demos.csv")
RABRL = os.environ.get("RABRL_BINARY", os.path.join(ROOT, "build", "rabrl"))
SQ2 = np.sqrt(2.0)
MOVES = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, 1), (1, -1), (-1, -1)]


def tiny_map():
    # 0 grass, 1 mud, 2 asphalt, 3 building (obstacle); row 0 is the top row.
    labels = np.array([[2, 2, 2, 0, 0],
                       [0, 3, 2, 1, 0],
                       [0, 0, 2, 1, 1],
                       [1, 0, 2, 2, 2]])
    return rabrl.map_from_labels(labels, ["grass", "mud", "asphalt", "building"],
                                 obstacles=["building"], resolution=0.5)


def dense_model(m, w, b=2.0):
    """The robot model written out in numpy: move costs l (kappa - r(s')), no corner cutting."""
    h, wd = m.height, m.width
    obst = m.obstacles().astype(bool)
    r = np.zeros((h, wd))
    for k, name in enumerate(m.feature_names):
        r += w[k] * m.layer(name)
    kappa = r[~obst].max() + b
    n = h * wd
    cost = np.full((n, n), np.inf)
    for row in range(h):
        for col in range(wd):
            if obst[row, col]:
                continue
            for dc, dr in MOVES:
                c2, r2 = col + dc, row + dr
                if not (0 <= c2 < wd and 0 <= r2 < h) or obst[r2, c2]:
                    continue
                if dc and dr and (obst[row, c2] or obst[r2, col]):
                    continue
                cost[row * wd + col, r2 * wd + c2] = (SQ2 if dc and dr else 1.0) * (kappa - r[r2, c2])
    return cost


def dense_log_z(cost, goal):
    n = cost.shape[0]
    M = np.exp(-cost)
    M[goal, :] = 0.0  # the goal absorbs
    e = np.zeros(n)
    e[goal] = 1.0
    z = np.linalg.solve(np.eye(n) - M, e)
    return np.log(np.where(z > 0, z, np.nan)), M, z


def test_soft_values_match_a_dense_solve():
    m = tiny_map()
    w = [-1.0, -2.0, 0.5]
    goal = (4, 3)
    V = rabrl.soft_values(m, w, goal, world=False)
    log_z, _, _ = dense_log_z(dense_model(m, w), 3 * m.width + 4)
    free = ~m.obstacles().astype(bool)
    np.testing.assert_allclose(V[free], -log_z.reshape(m.height, m.width)[free], atol=1e-6)
    assert np.all(np.isinf(V[~free]))


def test_expected_visits_match_a_dense_solve():
    m = tiny_map()
    w = [-1.0, -2.0, 0.5]
    start, goal = (0, 0), (4, 3)
    D = rabrl.expected_visits(m, w, start, goal, world=False)
    g = 3 * m.width + 4
    _, M, z = dense_log_z(dense_model(m, w), g)
    n = M.shape[0]
    P = np.zeros_like(M)
    ok = z > 0
    P[ok] = M[ok] * z[None, :] / z[ok][:, None]  # pi(s -> s') = e^-c z(s') / z(s)
    P[g, :] = 0.0
    e = np.zeros(n)
    e[0] = 1.0
    ref = np.linalg.solve(np.eye(n) - P.T, e)
    ref[g] = 0.0
    # The policy comes from V, which the solver holds to 1e-6 nats: visits to ~1e-6 relative.
    np.testing.assert_allclose(D.ravel(), ref, rtol=1e-5, atol=1e-6 * ref.max())


def test_likelihood_gradient_is_the_finite_difference():
    m = rabrl.read_map(SMALL_MAP)
    demos = rabrl.read_demonstrations(SMALL_DEMOS, m)
    w = np.array([-0.7, -1.3, 0.4])
    out = rabrl.likelihood(m, demos, w)
    for d, demo in zip(out["demonstrations"], demos):
        fd = []
        for k in range(3):
            h = 1e-5
            up, dn = w.copy(), w.copy()
            up[k] += h
            dn[k] -= h
            lu = rabrl.likelihood(m, [demo], up)["sum_log_likelihood"]
            ld = rabrl.likelihood(m, [demo], dn)["sum_log_likelihood"]
            fd.append((lu - ld) / (2 * h))
        np.testing.assert_allclose(d["gradient_wrt_tau_w"], fd, atol=1e-5)


def test_likelihood_of_drives_sharing_a_goal_is_each_drives_own():
    # A goal's drives are solved once and their flows swept together (in lanes where their
    # corridors coincide, once for a repeated drive): each drive's result is its own, alone.
    m = rabrl.read_map(SMALL_MAP)
    demos = rabrl.read_demonstrations(SMALL_DEMOS, m)
    w = np.array([-0.7, -1.3, 0.4])
    group = [demos[0], demos[1], demos[0]]
    out = rabrl.likelihood(m, group, w)["demonstrations"]
    for d, demo in zip(out, group):
        alone = rabrl.likelihood(m, [demo], w)["demonstrations"][0]
        assert d["demo"] == demo.name
        assert d["log_likelihood"] == alone["log_likelihood"]
        np.testing.assert_allclose(d["expected_feature_counts"], alone["expected_feature_counts"],
                                   rtol=1e-10)
    np.testing.assert_array_equal(out[0]["expected_feature_counts"],
                                  out[2]["expected_feature_counts"])


def test_learn_gives_what_the_command_line_writes(tmp_path):
    m = rabrl.read_map(SMALL_MAP)
    demos = rabrl.read_demonstrations(SMALL_DEMOS, m)
    p = rabrl.learn(m, demos, threads=2)
    subprocess.run([RABRL, "--quiet", "--threads", "2", "learn", "--map", SMALL_MAP, "--demos",
                    SMALL_DEMOS, "--out", str(tmp_path / "m")], check=True)
    model = json.load(open(tmp_path / "m" / "model.json"))
    for k, name in enumerate(p.features):
        assert p.entropies[k] == model["per_feature"][name]["entropy"]
        assert p.selected[k] == model["per_feature"][name]["selected"]
        assert list(p.marginals[k]) == model["per_feature"][name]["marginal"]
    assert p.tau["median"] == model["tau"]["median"]
    assert p.map_vector == model["map_vector"]
    quadrature = model["tau"]["quadrature"]
    assert p.never_solved_classes == quadrature["classes_never_solved"]
    assert p.pruned_classes == quadrature["classes_bounded_negligible"]
    # The table: one row per vector; the posterior sums to one.
    assert p.vectors.shape == (len(p.posterior), 3)
    assert abs(p.posterior.sum() - 1.0) < 1e-12


def test_learn_takes_the_command_lines_solver_options(tmp_path):
    # sweep_order, max_orders and corridor_stretch are `learn --sweep-order --max-orders
    # --corridor-stretch`: the same options give the same posterior, bit for bit.
    m = rabrl.read_map(SMALL_MAP)
    demos = rabrl.read_demonstrations(SMALL_DEMOS, m)
    p = rabrl.learn(m, demos, threads=2, sweep_order="soft", max_orders=5, corridor_stretch=0)
    subprocess.run([RABRL, "--quiet", "--threads", "2", "learn", "--map", SMALL_MAP, "--demos",
                    SMALL_DEMOS, "--sweep-order", "soft", "--max-orders", "5",
                    "--corridor-stretch", "0", "--out", str(tmp_path / "m")], check=True)
    model = json.load(open(tmp_path / "m" / "model.json"))
    for k, name in enumerate(p.features):
        assert list(p.marginals[k]) == model["per_feature"][name]["marginal"]
    assert p.corridor_solves == 0  # corridors off
    assert rabrl.learn(m, demos, threads=2).corridor_solves > 0
    with pytest.raises(ValueError, match="max_orders must be in"):
        rabrl.learn(m, demos, max_orders=0)
    with pytest.raises(ValueError, match="corridor_stretch"):
        rabrl.learn(m, demos, corridor_stretch=0.5)


def test_learn_on_selected_features_is_the_command_lines(tmp_path):
    m = rabrl.read_map(SMALL_MAP)
    demos = rabrl.read_demonstrations(SMALL_DEMOS, m)
    p = rabrl.learn(m, demos, features=["asphalt", "grass"], tau=2.0)
    assert p.features == ["asphalt", "grass"]
    subprocess.run([RABRL, "--quiet", "learn", "--map", SMALL_MAP, "--demos", SMALL_DEMOS,
                    "--features", "asphalt,grass", "--tau", "2", "--out", str(tmp_path / "m")],
                   check=True)
    model = json.load(open(tmp_path / "m" / "model.json"))
    assert p.selected == model["weights"]
    with pytest.raises(ValueError, match="no feature 'gravel'"):
        rabrl.learn(m, demos, features=["gravel"])


def test_views_share_memory_with_the_cxx_result():
    m = rabrl.read_map(SMALL_MAP)
    a, b = m.labels(), m.labels()
    assert np.shares_memory(a, b) and not a.flags.owndata and not a.flags.writeable
    assert np.shares_memory(m.layer("mud"), m.layer("mud"))
    p = rabrl.learn(m, rabrl.read_demonstrations(SMALL_DEMOS, m), tau=2.0)
    x, y = p.log_posterior, p.log_posterior
    assert np.shares_memory(x, y) and not x.flags.writeable
    assert x.base is not None
    # An owned result: the costmap's buffer, moved into the array.
    c = rabrl.costmap(m, p.selected)
    assert not c.flags.owndata and c.base is not None and c.flags.writeable


def test_maps_from_arrays_round_trip():
    labels = np.array([[0, 1, 2], [2, 3, 0]])
    m = rabrl.map_from_labels(labels, ["grass", "mud", "asphalt", "building"],
                              obstacles=["building"], resolution=0.25, origin=(1.0, 2.0, 0.0))
    np.testing.assert_array_equal(m.labels(), labels)
    np.testing.assert_array_equal(m.obstacles(), labels == 3)
    assert m.feature_names == ["grass", "mud", "asphalt"]
    assert m.cell_to_world(0, 1) == (1.125, 2.125)
    layers = np.random.default_rng(1).random((2, 3, 4)).astype(np.float32)
    obst = np.zeros((3, 4), dtype=bool)
    obst[1, 2] = True
    f = rabrl.map_from_layers(layers, ["slope", "roughness"], obstacles=obst)
    np.testing.assert_array_equal(f.layer("roughness"), layers[1])
    assert f.obstacles()[1, 2] == 1


def test_unseen_class_maxent_keeps_its_initial_weight_and_rabrl_the_lowest():
    m = tiny_map()
    # A drive along the asphalt column; mud is on the map, so make a map without it.
    labels = np.array([[2, 2, 2, 0, 0], [0, 3, 2, 0, 0], [0, 0, 2, 0, 0], [0, 0, 2, 2, 2]])
    m = rabrl.map_from_labels(labels, ["grass", "mud", "asphalt", "building"],
                              obstacles=["building"])
    demo = rabrl.demonstration(m, "a", np.array([[0, 0], [1, 0], [2, 0], [2, 1], [2, 2], [2, 3],
                                                  [3, 3], [4, 3]]), world=False)
    r = rabrl.learn(m, [demo], method="maxent")
    assert r.weights[1] == 0.0
    p = rabrl.learn(m, [demo])
    assert p.seen == [True, False, True]
    assert p.entropies[1] == 1.0 and p.selected[1] == -2.0


def test_errors_are_value_errors_with_the_command_lines_message(tmp_path):
    bad = tmp_path / "missing.yaml"
    with pytest.raises(ValueError) as e:
        rabrl.read_map(str(bad))
    cli = subprocess.run([RABRL, "info", str(bad)], capture_output=True, text=True)
    assert cli.returncode != 0
    assert cli.stderr.strip() == "rabrl: error: " + str(e.value)
    m = rabrl.read_map(SMALL_MAP)
    with pytest.raises(ValueError, match="outside the map"):
        rabrl.demonstration(m, "x", np.array([[1.0, 1.0], [500.0, 1.0]]))
    with pytest.raises(ValueError, match="no feature 'gravel'"):
        rabrl.costmap(m, {"grass": 0, "gravel": 1})


def test_progress_callback_runs_and_its_exception_comes_back():
    m = rabrl.read_map(SMALL_MAP)
    demos = rabrl.read_demonstrations(SMALL_DEMOS, m)
    calls = []
    rabrl.learn(m, demos, progress=lambda done, total: calls.append((done, total)))
    assert calls and calls[-1][0] == calls[-1][1]

    def fail(done, total):
        raise KeyError("stop")
    with pytest.raises(KeyError):
        rabrl.learn(m, demos, progress=fail)


def test_the_gil_is_released_during_learn():
    m = rabrl.read_map(SMALL_MAP)
    demos = rabrl.read_demonstrations(SMALL_DEMOS, m)
    ticks = []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(1)
            done.wait(0.001)
    t = threading.Thread(target=count)
    t.start()
    rabrl.learn(m, demos, threads=1, tau_max=64.0)
    done.set()
    t.join()
    assert len(ticks) > 3  # the other thread ran while learn computed


def test_uncertain_terrain_policy_matches_the_command_line(tmp_path):
    m = rabrl.read_map(SMALL_MAP)
    demos = rabrl.read_demonstrations(SMALL_DEMOS, m)
    subprocess.run([RABRL, "--quiet", "learn", "--map", SMALL_MAP, "--demos", SMALL_DEMOS,
                    "--out", str(tmp_path / "m")], check=True)
    p = rabrl.learn(m, demos)
    uncertain = [f for f, r in zip(p.features, p.rules) if r == "lowest"]
    assert uncertain == ["mud"]
    c = rabrl.costmap(m, p.selected, uncertain=uncertain, policy="lethal")
    subprocess.run([RABRL, "costmap", "--map", SMALL_MAP, "--model", str(tmp_path / "m" / "model.json"),
                    "--uncertain", "lethal", "--out", str(tmp_path / "c")], check=True,
                   stdout=subprocess.DEVNULL)
    cli = np.load(tmp_path / "c.npy")
    np.testing.assert_array_equal(np.isinf(cli), np.isinf(c))
    np.testing.assert_allclose(cli[np.isfinite(cli)], c[np.isfinite(c)], rtol=1e-7)
    assert np.isinf(c[m.layer("mud") > 0.5]).all()


def assert_cli_costmap(tmp_path, costs, *options):
    """`rabrl costmap` on the small map with these options writes `costs` (to float32)."""
    subprocess.run([RABRL, "costmap", "--map", SMALL_MAP, *options, "--out", str(tmp_path / "c")],
                   check=True, stdout=subprocess.DEVNULL)
    cli = np.load(tmp_path / "c.npy")
    free = np.isfinite(costs)
    np.testing.assert_array_equal(np.isfinite(cli), free)
    np.testing.assert_allclose(cli[free], costs[free], rtol=1e-6)  # the .npy is float32


def test_risk_costmap_matches_the_command_line(tmp_path):
    m = rabrl.read_map(SMALL_MAP)
    subprocess.run([RABRL, "--quiet", "learn", "--map", SMALL_MAP, "--demos", SMALL_DEMOS,
                    "--out", str(tmp_path / "m")], check=True)
    p = rabrl.learn(m, rabrl.read_demonstrations(SMALL_DEMOS, m))
    c = rabrl.risk_costmap(m, p, "cvar:0.9")
    assert_cli_costmap(tmp_path, c, "--model", str(tmp_path / "m" / "model.json"), "--risk", "cvar:0.9")
    with pytest.raises(ValueError, match="cvar:A"):
        rabrl.risk_costmap(m, p, "cvar:1")


def test_plan_and_costmap_agree_with_the_command_line():
    m = rabrl.read_map(SMALL_MAP)
    c = rabrl.costmap(m, {"grass": -0.7, "mud": -1.25, "asphalt": 1})
    r = rabrl.plan(m, c, (1, 1), (19, 14))
    cli = subprocess.run([RABRL, "plan", "--map", SMALL_MAP, "--weights",
                          "grass=-0.7,mud=-1.25,asphalt=1", "--start", "1,1", "--goal", "19,14"],
                         capture_output=True, text=True, check=True).stdout
    fields = dict(line.split("#")[0].split(":", 1) for line in cli.splitlines())
    assert abs(float(fields["cost"]) - r["cost"]) < 1e-5
    assert abs(float(fields["length_m"]) - r["length_m"]) < 1e-5
    assert int(fields["cells"]) == len(r["cells"])
    assert np.isinf(c[m.obstacles().astype(bool)]).all()


def test_footprint_costmap_matches_the_command_line(tmp_path):
    m = rabrl.read_map(SMALL_MAP)
    w = {"grass": -1, "mud": -2, "asphalt": 1}
    c = rabrl.costmap(m, w, footprint_radius=0.75)
    assert_cli_costmap(tmp_path, c, "--weights", "grass=-1,mud=-2,asphalt=1", "--footprint-radius", "0.75")
    free = np.isfinite(c)
    point = rabrl.costmap(m, w)
    assert (c[free] >= point[free]).all() and (c[free] > point[free]).any()
    with pytest.raises(ValueError, match="footprint radius"):
        rabrl.costmap(m, w, footprint_radius=-1)


def test_example_script_writes_its_figure(tmp_path):
    out = tmp_path / "fig.png"
    subprocess.run([sys.executable, os.path.join(ROOT, "examples", "python", "learn_and_plot.py"),
                    "--out", str(out)], check=True, env={**os.environ, "MPLBACKEND": "Agg"})
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10000
