"""Tests of the hlmpc Python module against the command-line programs (run by CTest:
PYTHONPATH=<build>/python HLMPC_BIN=<build>/bin python3 -m pytest python/tests)."""
import json
import os
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import hlmpc

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(os.path.dirname(HERE))
BIN = os.environ.get("HLMPC_BIN", os.path.join(SOURCE, "build", "bin"))
INSTANCE = os.path.join(SOURCE, "tests", "data", "instance.json")
BAD_INSTANCE = os.path.join(SOURCE, "tests", "data", "bad_instance.json")
SHIPPED = os.path.join(SOURCE, "policies", "mpc-crl.json")


def run(*args):
    done = subprocess.run([os.path.join(BIN, args[0]), *args[1:]], capture_output=True,
                          text=True, check=False)
    return done


def test_solve_agrees_with_hlmpc_solve():
    with open(INSTANCE) as f:
        instance = json.load(f)
    for solver in (None, "structured"):
        mine = hlmpc.solve(instance, solver=solver)
        cli = json.loads(run("hlmpc-solve", *(["--solver", solver] if solver else []),
                             INSTANCE).stdout)
        assert mine["status"] == cli["status"] == "converged"
        assert mine["iterations"] == cli["iterations"]
        assert abs(mine["cost"] - cli["cost"]) <= 1e-12 * abs(cli["cost"])
        assert mine["x"].shape == (51, 6) and mine["u"].shape == (50, 2)
        np.testing.assert_allclose(mine["x"], np.array(cli["x"]), rtol=0, atol=1e-12)
        np.testing.assert_allclose(mine["u"], np.array(cli["u"]), rtol=0, atol=1e-12)


def test_solve_with_rate_bounds():
    with open(INSTANCE) as f:
        instance = json.load(f)
    instance["u_prev"] = [1.0, 0.3]
    limited = hlmpc.solve(instance, mpc="rate-limited")
    assert limited["status"] == "converged"
    rates = np.diff(np.vstack([instance["u_prev"], limited["u"]]), axis=0) / 0.1
    assert np.all(np.abs(rates[:, 0]) <= 10.0 + 1e-7)
    assert np.all(np.abs(rates[:, 1]) <= 0.5 + 1e-7)
    own = hlmpc.solve(dict(instance, input_rate_lower=[None, -0.2], input_rate_upper=[None, 0.2]))
    assert np.all(np.abs(np.diff(own["u"][:, 1])) <= 0.02 + 1e-9)
    with pytest.raises(ValueError, match="u_prev"):
        hlmpc.solve(dict(instance, u_prev=[0.0, 0.9]), mpc="rate-limited")
    with pytest.raises(ValueError, match="mpc"):
        hlmpc.solve(instance, mpc="car")


def test_evaluate_reports_comfort_and_takes_the_mpc():
    paper = hlmpc.evaluate("mpc-he", trials=3, seed=5, mpc="paper")
    limited = hlmpc.evaluate("mpc-he", trials=3, seed=5, mpc="rate-limited")
    assert paper["mpc"] == "paper" and limited["mpc"] == "rate-limited"
    assert limited["comfort"]["steering_rate_rad_s"]["max"] <= 0.5 + 1e-6
    assert limited["comfort"]["steering_reversals"] == 0
    assert paper["comfort"]["steering_rate_rad_s"]["max"] > 5.0
    with pytest.raises(ValueError, match="mpc"):
        hlmpc.evaluate("mpc-he", trials=1, seed=5, mpc="fast")


def test_the_goal_moves_by_default_and_stays_on_request():
    moving = hlmpc.evaluate("mpc-he", trials=4, seed=5)
    static = hlmpc.evaluate("mpc-he", trials=4, seed=5, goal="static")
    assert static["goal"] == "static" and moving["goal"] == "moving"
    again = hlmpc.evaluate("mpc-he", trials=4, seed=5, goal="moving")
    assert again["trial_durations"] == moving["trial_durations"]
    assert static["trial_durations"] != moving["trial_durations"]
    env = hlmpc.LaneChangeEnv(goal="static")
    env.reset(5)
    assert env.rollout(np.zeros(13))["outcome"] in ("success", "collision", "timeout")
    with pytest.raises(ValueError, match="goal"):
        hlmpc.evaluate("mpc-he", trials=1, seed=5, goal="ahead")
    with pytest.raises(ValueError, match="goal"):
        hlmpc.DecisionEnv(goal="ahead")


def test_solve_accepts_numpy_arrays():
    with open(INSTANCE) as f:
        instance = json.load(f)
    instance["x0"] = np.array(instance["x0"])
    assert hlmpc.solve(instance)["status"] == "converged"


def test_solve_bad_input_raises_with_the_cli_message():
    with open(BAD_INSTANCE) as f:
        bad = json.load(f)
    cli = run("hlmpc-solve", BAD_INSTANCE)
    assert cli.returncode == 2
    with pytest.raises(ValueError) as error:
        hlmpc.solve(bad)
    assert str(error.value) in cli.stderr
    assert 'z[11] = "x"' in str(error.value)
    with pytest.raises(ValueError, match="solver"):
        hlmpc.solve(bad[0], solver="simplex")


@pytest.mark.parametrize("method", ["mpc-he", "mpc-crl"])
def test_evaluate_agrees_with_hlmpc_eval(tmp_path, method):
    out = tmp_path / "eval.json"
    cli = run("hlmpc-eval", "--method", method, "--trials", "12", "--seed", "41", "--threads", "2",
              "--json", str(out))
    assert cli.returncode == 0, cli.stderr
    expected = json.loads(out.read_text())
    mine = hlmpc.evaluate(method, trials=12, seed=41, threads=2)
    timing = {"wall_time_s", "mpc_solve_ms"}
    per_trial = {"trial_outcomes", "trial_durations"}  # the Python dict's own additions
    assert len(mine["trial_outcomes"]) == len(mine["trial_durations"]) == 12
    mine = {k: v for k, v in mine.items() if k not in per_trial}
    assert set(mine) == set(expected)
    assert {k: v for k, v in mine.items() if k not in timing} == \
        {k: v for k, v in expected.items() if k not in timing}


def test_evaluate_bad_arguments():
    with pytest.raises(ValueError, match="method"):
        hlmpc.evaluate("mpc-xx", trials=2, seed=1)
    with pytest.raises(ValueError, match="trials"):
        hlmpc.evaluate("mpc-he", trials=0, seed=1)
    with pytest.raises(ValueError, match="curriculum"):
        hlmpc.evaluate("mpc-he", trials=2, seed=1, curriculum=4)


def test_env_rollout_matches_the_policy_evaluation():
    policy = hlmpc.load_policy(SHIPPED)
    env = hlmpc.LaneChangeEnv()
    obs = env.reset(123)
    assert obs.shape == (10,)
    z = policy.decide(obs)
    assert z.shape == (env.decision_size,)
    result = env.rollout(z, record=True)
    assert result["outcome"] in ("success", "collision", "timeout")
    assert result["states"].shape == (result["steps"], 6)
    assert result["inputs"].shape == (result["steps"], 2)
    assert len(result["traffic"]) == result["steps"]
    assert result["traffic"][0].shape[1] == 6
    assert result["reward"] == result["r_lc"]
    again = env.rollout(z)
    assert "states" not in again
    assert again["outcome"] == result["outcome"] and again["duration"] == result["duration"]


def test_rollouts_same_outcomes_with_one_and_two_threads():
    policy = hlmpc.load_policy(SHIPPED)
    env = hlmpc.LaneChangeEnv()
    seeds = list(range(100, 108))
    zs = np.array([policy.decide(env.reset(s)) for s in seeds])
    one = env.rollouts(zs, seeds, threads=1)
    two = env.rollouts(zs, seeds, threads=2)
    assert [r["outcome"] for r in one] == [r["outcome"] for r in two]
    assert [r["duration"] for r in one] == [r["duration"] for r in two]
    assert [r["reward"] for r in one] == [r["reward"] for r in two]


def test_rollouts_release_the_gil():
    # A Python thread counts while a batch runs in C++: with the GIL released it counts through
    # the whole call; holding it, it could count only in the one switch interval (5 ms) before the
    # call began. No wall-clock ratio: the machine may be shared (CTest runs tests side by side).
    policy = hlmpc.load_policy(SHIPPED)
    env = hlmpc.LaneChangeEnv()
    z = policy.decide(env.reset(200))
    switch = sys.getswitchinterval()
    count = [0]
    stop = threading.Event()

    def counter():
        while not stop.is_set():
            count[0] += 1

    thread = threading.Thread(target=counter)
    thread.start()
    try:
        time.sleep(0.1)
        batch = 8
        while True:  # a batch long enough to tell the two apart, whatever the machine's speed
            seeds = list(range(200, 200 + batch))
            start, t = count[0], time.perf_counter()
            env.rollouts(np.tile(z, (batch, 1)), seeds, threads=2)
            during, duration = count[0] - start, time.perf_counter() - t
            if duration > 20 * switch or batch >= 4096:
                break
            batch *= 2
        # The counter's own rate, over the same time (main thread asleep, GIL free).
        start = count[0]
        time.sleep(duration)
        alone = count[0] - start
    finally:
        stop.set()
        thread.join()
    assert duration > 20 * switch, duration
    assert during > 0.1 * alone, (during, alone, duration)


def test_env_bad_input():
    env = hlmpc.LaneChangeEnv()
    with pytest.raises(ValueError, match="reset"):
        env.rollout(np.zeros(13))
    env.reset(1)
    with pytest.raises(ValueError, match="13"):
        env.rollout(np.zeros(4))
    with pytest.raises(ValueError, match="non-finite"):
        env.rollout(np.full(13, np.nan))
    with pytest.raises(ValueError, match="rows"):
        env.rollouts(np.zeros((2, 13)), [1, 2, 3])
    with pytest.raises(ValueError, match="scenario"):
        hlmpc.LaneChangeEnv(scenario="moon")


def play(env, policy, seed):
    """One episode of `env` driven by `policy`'s decisions; returns (outcome, time, reward sum)."""
    obs, info = env.reset(seed=seed)
    assert obs.shape == (env.observation_size,) and info["time"] == 0.0
    total, done = 0.0, False
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy.decide(obs[:10], obs[10]))
        total += reward
        done = terminated or truncated
    assert terminated == (info["outcome"] == "success") or info["outcome"] == "collision"
    return info["outcome"], obs[10], total


def test_decision_env_episodes_are_the_evaluations(tmp_path):
    path = str(tmp_path / "reactive.json")
    hlmpc.save_policy(path, hlmpc.new_policy(seed=3, hidden=[32, 32], decision_period=0.5))
    policy = hlmpc.load_policy(path)
    assert policy.decision_period == 0.5
    ev = hlmpc.evaluate("mpc-crl", trials=4, seed=17, policy=path, threads=2)
    assert ev["decision_period"] == 0.5 and ev["decisions_per_episode"] > 1
    env = hlmpc.DecisionEnv(decision_period=policy.decision_period)
    assert (env.observation_size, env.decision_size, env.decision_period) == (11, 13, 0.5)
    for i in range(4):
        outcome, end, total = play(env, policy, hlmpc.trial_seed(17, i))
        assert outcome == ev["trial_outcomes"][i]
        assert end == pytest.approx(ev["trial_durations"][i], abs=1e-9)
        if outcome == "success":
            assert total == 100.0
        elif outcome == "timeout":
            assert total == 0.0
    # Decided once, the rewards add up to the R_LC of the same episode run in one piece.
    once = hlmpc.DecisionEnv(decision_period="once")
    shipped = hlmpc.load_policy(SHIPPED)
    rollout_env = hlmpc.LaneChangeEnv()
    for seed in (123, 124, 125):
        whole = rollout_env.rollout(shipped.decide(rollout_env.reset(seed)))
        outcome, end, total = play(once, shipped, seed)
        assert outcome == whole["outcome"] and end == pytest.approx(whole["duration"])
        assert total == pytest.approx(whole["r_lc"], rel=1e-12, abs=1e-12)


def test_decision_env_batches_in_threads_and_bad_input():
    policy = hlmpc.load_policy(SHIPPED)
    results = []
    for threads in (1, 2):
        envs = [hlmpc.DecisionEnv(decision_period=1.0) for _ in range(4)]
        obs = [env.reset(seed=300 + k)[0] for k, env in enumerate(envs)]
        zs = np.array([policy.decide(o[:10]) for o in obs])
        results.append([(r[1], r[2], r[3], r[0][10]) for r in hlmpc.step_batch(envs, zs, threads)])
    assert results[0] == results[1]
    env = hlmpc.DecisionEnv()
    with pytest.raises(ValueError, match="reset"):
        env.step(np.zeros(13))
    env.reset(seed=1)
    with pytest.raises(ValueError, match="13"):
        env.step(np.zeros(4))
    with pytest.raises(ValueError, match="decision_period"):
        hlmpc.DecisionEnv(decision_period=0.0)
    with pytest.raises(ValueError, match="decision_period sometimes"):
        hlmpc.DecisionEnv(decision_period="sometimes")
    with pytest.raises(ValueError, match="twice"):
        hlmpc.step_batch([env, env], np.zeros((2, 13)))


def test_policy_files_cross_between_python_and_cpp(tmp_path):
    # C++ -> Python: the shipped file (written by hlmpc-policy) loads and decides.
    policy = hlmpc.load_policy(SHIPPED)
    assert policy.layout == "augmented"
    assert policy.sizes == [10, 128, 128, 128, 128, 13]
    assert policy.parameters.shape == (52621,)
    # Python -> C++: a policy written here evaluates in hlmpc-eval exactly like the original.
    path = tmp_path / "policy.json"
    hlmpc.save_policy(str(path), policy)
    ours = tmp_path / "ours.json"
    theirs = tmp_path / "theirs.json"
    assert run("hlmpc-eval", "--method", "mpc-crl", "--policy", str(path), "--trials", "8",
               "--json", str(ours)).returncode == 0
    assert run("hlmpc-eval", "--method", "mpc-crl", "--policy", SHIPPED, "--trials", "8",
               "--json", str(theirs)).returncode == 0
    a, b = json.loads(ours.read_text()), json.loads(theirs.read_text())
    assert a["success"] == b["success"] and a["steps"] == b["steps"]
    # Changed parameters survive the round trip and change the decision.
    fresh = hlmpc.new_policy(seed=3)
    obs = hlmpc.LaneChangeEnv().reset(9)
    before = fresh.decide(obs)
    fresh.parameters = fresh.parameters * 0.5
    hlmpc.save_policy(str(path), fresh)
    back = hlmpc.load_policy(str(path))
    np.testing.assert_array_equal(back.parameters, fresh.parameters)
    np.testing.assert_array_equal(back.decide(obs), fresh.decide(obs))
    assert not np.array_equal(back.decide(obs), before)


def test_a_new_policy_records_its_goal_for_the_programs(tmp_path):
    for goal in ("moving", "static"):
        path = tmp_path / f"{goal}.json"
        policy = hlmpc.new_policy(seed=3, goal=goal) if goal == "static" else hlmpc.new_policy(seed=3)
        assert policy.training["goal"] == goal
        hlmpc.save_policy(str(path), policy)
        assert hlmpc.evaluate("mpc-crl", trials=2, seed=5, policy=str(path))["goal"] == goal
    with pytest.raises(ValueError, match="goal"):
        hlmpc.new_policy(goal="ahead")


def test_policy_bad_paths(tmp_path):
    with pytest.raises(ValueError, match="is a directory"):
        hlmpc.load_policy(str(tmp_path))
    empty = tmp_path / "empty.json"
    empty.write_text("")
    with pytest.raises(ValueError, match="is empty"):
        hlmpc.load_policy(str(empty))
    with pytest.raises(ValueError, match="does not exist"):
        hlmpc.load_policy(str(tmp_path / "none.json"))
    corrupt = tmp_path / "corrupt.json"
    corrupt.write_text('{"format": "hlmpc-policy"}')
    with pytest.raises(ValueError, match="policy file"):
        hlmpc.load_policy(str(corrupt))
    with pytest.raises(ValueError, match="parameter count = 3"):
        hlmpc.new_policy().parameters = np.zeros(3)
