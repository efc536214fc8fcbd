"""cgrail/OpenEnded-v0: the open-ended experiment for an agent of one's own, against the Rust reference."""

import csv
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env, data_equivalence
from gymnasium.vector import AutoresetMode

import cgrail
from cgrail import _cgrail
from cgrail.open_ended import OpenEndedEnv


def reference_commands(e: int, k: int) -> np.ndarray:
    """python/src/open.rs's reference_commands, in the same f32 arithmetic."""
    bias = np.array([0.6, 0.3, -0.2, 0.5], dtype=np.float32)
    a = np.empty((2, 4), dtype=np.float32)
    for arm in range(2):
        for j in range(4):
            n = (k * 7 + j * 13 + arm * 5 + e * 3) % 41
            a[arm, j] = (np.float32(n) / np.float32(20.0) - np.float32(1.0)) * np.float32(0.5) + bias[j]
    return a


@pytest.mark.parametrize("kwargs", [{}, {"change_map": False}, {"goal": "left", "timeout_truncates": True}])
def test_passes_gymnasium_s_checker_without_a_warning(kwargs):
    env = gym.make("cgrail/OpenEnded-v0", **kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any warning of the checker fails the test
        check_env(env.unwrapped)
    assert env.spec.max_episode_steps == 800
    assert ("change" in env.observation_space.spaces) == kwargs.get("change_map", True)


def test_time_varying_commands_give_the_rust_reference_s_states_bit_for_bit():
    episodes = 12
    want = _cgrail.open_reference(4, episodes)
    env = OpenEndedEnv()
    got = []
    ends = set()
    for e in range(episodes):
        goal = e % 4 if e % 4 < 3 else None
        obs, info = env.reset(seed=4 if e == 0 else None, options={"goal": goal})
        assert info["goal"] == (-1 if goal is None else goal)
        k = 0
        while True:
            obs, reward, terminated, truncated, info = env.step(reference_commands(e, k))
            k += 1
            if terminated or truncated:
                break
        assert obs["joints"].shape == (2, 4)
        ends.add((info["arm"], reward))
        got.append((info["context"], info["steps"], reward, info["arm"], info["sphere"], info["obstacle"], info["digest"]))
    assert got == want
    # Both arms touched, with the goal's reward and another sphere's (time-outs: the test below).
    assert {arm for arm, _ in ends} == {0, 1} and {r for _, r in ends} == {0.0, 1.0}, ends


def test_episodes_meet_the_contexts_of_cgrail_record_s_trials(cli, tmp_path):
    out = tmp_path / "run.mcap"
    cli("record", "--trials", "30", "--seed", "9", "-o", out)
    cli("export", out, "--format", "csv", "-o", tmp_path / "run.csv")
    with open(tmp_path / "run.csv", newline="") as f:
        contexts = [int(r["context"]) for r in csv.DictReader(f)]
    env = OpenEndedEnv()
    seen = [env.reset(seed=9)[1]["context"]]
    for _ in range(29):
        seen.append(env.reset()[1]["context"])
    assert seen == contexts


def test_a_fixed_context_and_a_declared_goal_apply_to_one_episode():
    env = OpenEndedEnv()
    obs, info = env.reset(seed=0, options={"context": "0b000000111"})
    assert info["context"] == 7
    assert obs["obstacles"].tolist() == [1, 1, 1, 0, 0, 0, 0, 0, 0]
    # Standing still times out: -0.5 for a declared goal, 0 without one.
    for goal, reward in [("centre", -0.5), (None, 0.0)]:
        env.reset(options={"goal": goal, "context": 0})
        for _ in range(env.max_steps):
            obs, r, terminated, truncated, info = env.step(np.zeros((2, 4), np.float32))
        assert (r, terminated, truncated, info["steps"]) == (reward, True, False, 800)
    truncating = OpenEndedEnv(timeout_truncates=True)
    truncating.reset(seed=0, options={"goal": 0})
    for _ in range(truncating.max_steps):
        _, r, terminated, truncated, _ = truncating.step(np.zeros((2, 4), np.float32))
    assert (terminated, truncated) == (False, True)


def test_bad_options_and_actions_are_refused_naming_them():
    env = OpenEndedEnv()
    with pytest.raises(ValueError, match=r"options \['contxt'\]"):
        env.reset(seed=0, options={"contxt": 3})
    with pytest.raises(ValueError, match="0 \\(left\\), 1 \\(centre\\), 2 \\(right\\)"):
        env.reset(options={"goal": 5})
    with pytest.raises(ValueError, match='give "left", "centre" or "right"'):
        env.reset(options={"goal": "up"})
    with pytest.raises(ValueError, match="contexts are 0..511"):
        env.reset(options={"context": 600})
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(4,\)"):
        env.step(np.zeros(4, np.float32))
    with pytest.raises(ValueError, match="render"):
        OpenEndedEnv(render_mode="rgb_array")


def commands(n: int, k: int) -> np.ndarray:
    """Every env's reference commands at step k (env i as episode i)."""
    return np.stack([reference_commands(i, k) for i in range(n)])


@pytest.mark.parametrize(
    "mode, kwargs",
    [
        (AutoresetMode.NEXT_STEP, {}),
        (AutoresetMode.NEXT_STEP, {"change_map": False, "goal": "centre"}),
        (AutoresetMode.SAME_STEP, {}),
        (AutoresetMode.SAME_STEP, {"goal": 2, "timeout_truncates": True}),
        ("SameStep", {"max_episode_steps": 60}),
        (AutoresetMode.NEXT_STEP, {"max_episode_steps": 60, "change_map": False}),
    ],
)
def test_the_vector_env_equals_sync_vector_env_in_every_autoreset_mode(mode, kwargs):
    n, steps = 5, 900
    ours = gym.make_vec("cgrail/OpenEnded-v0", num_envs=n, autoreset_mode=mode, **kwargs)
    sync = gym.make_vec(
        "cgrail/OpenEnded-v0", num_envs=n, vectorization_mode="sync", vector_kwargs={"autoreset_mode": AutoresetMode(mode)}, **kwargs
    )
    assert ours.metadata["autoreset_mode"] == AutoresetMode(mode) == sync.metadata["autoreset_mode"]
    assert ours.single_observation_space == sync.single_observation_space
    assert ours.observation_space == sync.observation_space and ours.action_space == sync.action_space
    options = {"goal": "right"}
    assert data_equivalence(ours.reset(seed=3, options=options), sync.reset(seed=3, options=options), exact=True)
    ends, lit = 0, 0
    for k in range(steps):
        a, b = ours.step(commands(n, k)), sync.step(commands(n, k))
        assert data_equivalence(a, b, exact=True), f"step {k}"
        done = a[2] | a[3]
        ends += int(done.sum())
        if "change" in a[0]:  # the lighting step's map: in the observation, or in final_obs (same-step)
            last = [o["change"] for o in a[4].get("final_obs", [None] * n) if o is not None]
            lit += sum(int(m.any()) for m in list(a[0]["change"]) + last)
    assert ends > n
    if "change" in a[0] and "max_episode_steps" not in kwargs:
        assert lit > 0
    # Partial reset with per-env seeds.
    mask = np.array([True, False, True, False, True])
    a = ours.reset(seed=[3, 4, 5, 6, 7], options={"reset_mask": mask, "context": 9})
    b = sync.reset(seed=[3, 4, 5, 6, 7], options={"reset_mask": mask, "context": 9})
    assert data_equivalence(a, b, exact=True)


def test_disabled_autoreset_waits_for_a_masked_reset_that_declares_the_next_goal():
    # The way to pick every episode's goal: ended envs wait, a masked reset declares their next goal.
    n, steps = 4, 900
    mode = AutoresetMode.DISABLED
    ours = gym.make_vec("cgrail/OpenEnded-v0", num_envs=n, autoreset_mode=mode)
    sync = gym.make_vec("cgrail/OpenEnded-v0", num_envs=n, vectorization_mode="sync", vector_kwargs={"autoreset_mode": mode})
    assert data_equivalence(ours.reset(seed=8), sync.reset(seed=8), exact=True)
    episodes = 0
    for k in range(steps):
        a, b = ours.step(commands(n, k)), sync.step(commands(n, k))
        assert data_equivalence(a, b, exact=True), f"step {k}"
        done = a[2] | a[3]
        if done.any():
            with pytest.raises(RuntimeError, match="episode ended"):
                ours.step(commands(n, k))
            options = {"reset_mask": done, "goal": episodes % 3}
            assert data_equivalence(ours.reset(options=options), sync.reset(options=options), exact=True)
            episodes += int(done.sum())
    assert episodes > n


def test_many_worlds_step_on_threads_with_the_same_bytes_as_one():
    n, steps = 300, 400
    one = gym.make_vec("cgrail/OpenEnded-v0", num_envs=n, threads=1)
    two = gym.make_vec("cgrail/OpenEnded-v0", num_envs=n, threads=2)
    assert (one.unwrapped.threads, two.unwrapped.threads) == (1, 2)
    assert data_equivalence(one.reset(seed=7), two.reset(seed=7), exact=True)
    ends = 0
    for k in range(steps):
        a, b = one.step(commands(n, k)), two.step(commands(n, k))
        assert data_equivalence(a, b, exact=True), f"step {k}"
        ends += int(np.sum(a[2] | a[3]))
    assert ends > 10
    with pytest.raises(ValueError, match="threads=0"):
        gym.make_vec("cgrail/OpenEnded-v0", num_envs=2, threads=0)
    assert gym.make_vec("cgrail/OpenEnded-v0", num_envs=2048, threads=None).unwrapped.threads >= 1


def test_the_vector_env_refuses_bad_shapes_and_options():
    vec = gym.make_vec("cgrail/OpenEnded-v0", num_envs=3)
    with pytest.raises(ValueError, match=r"one per env \(got 2\)"):
        vec.reset(seed=0, options={"goal": [0, 1]})
    with pytest.raises(ValueError, match=r"options \['gaol'\]"):
        vec.reset(seed=0, options={"gaol": 1})
    with pytest.raises(RuntimeError, match="never reset"):
        vec.step(np.zeros((3, 2, 4), np.float32))
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=r"give \(3, 2, 4\)"):
        vec.step(np.zeros((3, 4), np.float32))
    with pytest.raises(ValueError, match="2 seeds for 3"):
        vec.reset(seed=[1, 2])
    with pytest.raises(ValueError, match="reset_mask"):
        vec.reset(options={"reset_mask": [True]})
    with pytest.raises(ValueError, match="autoreset_mode='sometimes'"):
        gym.make_vec("cgrail/OpenEnded-v0", num_envs=2, autoreset_mode="sometimes")
    with pytest.raises(ValueError, match="goal='up'"):
        gym.make_vec("cgrail/OpenEnded-v0", num_envs=2, goal="up")
