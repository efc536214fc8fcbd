"""cgrail/Reach-v0: Gymnasium's checker, bit equality with the Rust World, seeding, errors, the vector env."""

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import cgrail  # noqa: E402  (registers cgrail/Reach-v0)
from gymnasium.utils.env_checker import check_env, data_equivalence  # noqa: E402
from conftest import FIXTURES  # noqa: E402

ID = "cgrail/Reach-v0"
# Made by `cargo run --release --example reach_trajectory > python/tests/data/reach_trajectory.json`
# (examples/reach_trajectory.rs: the same episodes on cgrail::sim::World, without this package).
TRAJECTORY = Path(__file__).parent / "data" / "reach_trajectory.json"
LIT_GREEN = np.array([0x2C, 0xA0, 0x2C], dtype=np.uint8)


def fnv1a64(data: bytes, h: int = 0xCBF29CE484222325) -> int:
    for b in data:
        h = ((h ^ b) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"render_mode": "rgb_array"},
        {"goal": "centre", "arm": "right", "change_map": True, "timeout_truncates": True},
        {"context": "0b000000111"},
    ],
)
def test_check_env_passes_without_a_warning(kwargs, monkeypatch):
    # check_env makes the env in every declared render mode; "human" needs pygame.
    try:
        import pygame  # noqa: F401
    except ImportError:
        modes = {**cgrail.envs.ReachEnv.metadata, "render_modes": ["rgb_array"]}
        monkeypatch.setattr(cgrail.envs.ReachEnv, "metadata", modes)
    env = gym.make(ID, **kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any warning of the checker fails the test
        check_env(env.unwrapped)
    assert env.unwrapped.spec.id == ID
    env.close()


def episodes_of(task):
    env = gym.make(ID, goal=task["goal"], arm=task["arm"], context=task["context"], change_map=True)
    for i, ep in enumerate(task["episodes"]):
        obs, info = env.reset(seed=task["seed"]) if i == 0 else env.reset()
        action = np.array(ep["action"], dtype=np.float32)
        joints = [obs["joints"]]
        done = False
        while not done:
            obs, reward, terminated, truncated, info = env.step(action)
            joints.append(obs["joints"])
            done = terminated or truncated
        yield ep, joints, obs, reward, terminated, truncated, info


def env_images(task):
    return gym.make(ID, arm=task["arm"]).unwrapped.goal_images


def test_episodes_equal_the_rust_world_bit_for_bit():
    doc = json.loads(TRAJECTORY.read_text())
    seen = 0
    for task in doc["tasks"]:
        for ep, joints, obs, reward, terminated, truncated, info in episodes_of(task):
            assert info["context"] == ep["context"]
            assert obs["obstacles"].tolist() == [(ep["context"] >> k) & 1 for k in range(9)]
            assert [j.tolist() for j in joints[:3]] == ep["first_joints"]
            assert joints[-1].tolist() == ep["last_joints"]
            digest = fnv1a64(b"".join(j.astype("<f8").tobytes() for j in joints))
            assert f"{digest:016x}" == ep["joints_fnv1a64"]
            assert info["steps"] == ep["steps"] == len(joints) - 1
            assert reward == ep["reward"]
            # The env ends every episode (terminated); at the step limit the
            # registration's TimeLimit also says truncated.
            assert terminated and truncated == ep["timeout"]
            assert (info["sphere"], info["obstacle"]) == (ep["sphere"], ep["obstacle"])
            # The change map comes packed, 8 pixels a byte: unpacked, the (60, 80) map of 0 and 1.
            assert obs["change"].shape == (60, 10) and obs["change"].dtype == np.uint8
            change = np.unpackbits(obs["change"], axis=-1)
            assert change.shape == (60, 80) and int(change.sum()) == ep["change_pixels"]
            if ep["change_pixels"]:
                assert info["sphere"] >= 0 and np.all(change <= np.unpackbits(env_images(task)[info["sphere"]], axis=-1))
            seen += 1
    outcomes = {(e["sphere"] >= 0, e["obstacle"] >= 0, e["timeout"], e["reward"]) for t in doc["tasks"] for e in t["episodes"]}
    assert seen == 16 and len(outcomes) == 4  # goal, another sphere, an obstacle, the step limit


def test_contexts_are_those_of_a_recorded_run_with_the_seed():
    pa = pytest.importorskip("pyarrow")
    recorded = pa.table(cgrail.read(FIXTURES / "c-grail-seed0.mcap")).column("context").to_pylist()
    env = gym.make(ID)
    ours = [env.reset(seed=0)[1]["context"]] + [env.reset()[1]["context"] for _ in recorded[1:]]
    assert ours == recorded and len(set(ours)) > 50


def test_the_step_limit_is_terminated_or_truncated_with_its_reward():
    for truncates in (False, True):
        env = gym.make(ID, context=0, timeout_truncates=truncates)
        env.reset(seed=1)
        rewards = []
        for _ in range(env.unwrapped.max_steps):
            obs, r, terminated, truncated, info = env.step(np.zeros(4, np.float32))
            rewards.append(r)
        assert rewards[:-1] == [0.0] * 799 and rewards[-1] == -0.5
        # truncated by the registered TimeLimit either way; terminated too in the paper's reading.
        assert (terminated, truncated) == (not truncates, True)
        assert info["steps"] == 800 and (info["sphere"], info["obstacle"]) == (-1, -1)


def test_an_action_of_one_moves_each_joint_by_its_step_limit_and_beyond_one_acts_as_one():
    env = gym.make(ID, context=0)
    q0 = env.reset(seed=0)[0]["joints"]
    md = env.unwrapped.max_delta
    q1 = env.step(np.array([1, -1, 0.5, 7], np.float32))[0]["joints"]
    assert np.allclose(q1 - q0, [md[0], -md[1], 0.5 * md[2], md[3]], rtol=0, atol=1e-15)
    q2 = env.step(np.array([np.nan, 0, 0, 0], np.float32))[0]["joints"]
    assert q2.tolist() == q1.tolist()


def test_seeding_follows_gymnasium():
    a, b = gym.make(ID), gym.make(ID)
    ctx = lambda env, seed: [env.reset(seed=seed)[1]["context"]] + [env.reset()[1]["context"] for _ in range(30)]
    assert ctx(a, 5) == ctx(b, 5) == ctx(a, 5)
    assert ctx(a, 5) != ctx(a, 6)
    # Unseeded envs draw their stream's seed from np_random (OS entropy), so they differ.
    c, d = gym.make(ID), gym.make(ID)
    assert [c.reset()[1]["context"] for _ in range(30)] != [d.reset()[1]["context"] for _ in range(30)]
    # A seeded np_random decides the stream of a later unseeded reset: same seed, same contexts.
    e, f = gym.make(ID), gym.make(ID)
    e.unwrapped._np_random, f.unwrapped._np_random = np.random.default_rng(1), np.random.default_rng(1)
    assert [e.reset()[1]["context"] for _ in range(30)] == [f.reset()[1]["context"] for _ in range(30)]


def test_render_is_the_camera_and_a_touched_sphere_turns_green():
    task = json.loads(TRAJECTORY.read_text())["tasks"][1]  # right arm, a fixed context
    goal_reach = task["episodes"][1]
    env = gym.make(ID, goal=task["goal"], arm=task["arm"], context=task["context"], render_mode="rgb_array")
    env.reset(seed=0)
    img = env.render()
    assert img.shape == (60, 80, 3) and img.dtype == np.uint8
    green = lambda im: int(np.all(im == LIT_GREEN, axis=-1).sum())
    assert green(img) == 0 and len(np.unique(img.reshape(-1, 3), axis=0)) == 4  # background, arm, spheres, obstacles
    done = False
    while not done:
        _, reward, done, _, _ = env.step(np.array(goal_reach["action"], np.float32))
    assert reward == 1.0 and green(env.render()) > 0
    assert gym.make(ID).unwrapped.render() is None  # no render_mode: no image


@pytest.mark.parametrize(
    "kwargs, error, words",
    [
        ({"goal": "top"}, ValueError, "goal='top'"),
        ({"goal": 3}, ValueError, "goal=3"),
        ({"arm": "middle"}, ValueError, "arm=\"middle\""),
        ({"context": 512}, ValueError, "context=512"),
        ({"context": "0b2"}, ValueError, "context=\"0b2\""),
        ({"context": 1.5}, TypeError, "context=1.5"),
        ({"config": {"world": {"max_steps": 0}}}, cgrail.ConfigError, "world.max_steps"),
        ({"config": 3}, TypeError, "config=3"),
    ],
)
def test_bad_arguments_raise_naming_the_problem(kwargs, error, words):
    with pytest.raises(error) as e:
        gym.make(ID, **kwargs)
    assert words.replace("'", '"') in str(e.value).replace("'", '"')


def test_bad_calls_raise_naming_the_problem():
    with pytest.raises(ValueError, match="render_mode='ansi'"):
        cgrail.envs.ReachEnv(render_mode="ansi")
    env = gym.make(ID, context=0).unwrapped
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(np.zeros(4, np.float32))
    with pytest.raises(ValueError, match="0..2\\*\\*64-1"):
        env.reset(seed=-1)
    with pytest.raises(ValueError, match="0..2\\*\\*64-1"):
        env.reset(seed=2**64)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape \\(3,\\)"):
        env.step(np.zeros(3, np.float32))
    for _ in range(800):
        *_, terminated, truncated, _ = env.step(np.zeros(4, np.float32))
    assert terminated
    with pytest.raises(RuntimeError, match="episode ended"):
        env.step(np.zeros(4, np.float32))


def reach_actions(rng, n, steps):
    """Noisy direct reaches (the fixture's actions), so episodes end often: touches and timeouts."""
    doc = json.loads(TRAJECTORY.read_text())
    base = np.array([e["action"] for e in doc["tasks"][0]["episodes"]], np.float32)
    blocks = rng.integers(0, len(base), size=(steps // 100 + 1, n))  # one reach for 100 steps
    pick = base[np.repeat(blocks, 100, axis=0)[:steps]]
    return np.clip(pick + rng.normal(0, 0.2, size=pick.shape), -1, 1).astype(np.float32)


@pytest.mark.parametrize(
    "kwargs",
    [{}, {"change_map": True, "timeout_truncates": True}, {"goal": "right", "arm": "right", "context": 0b111000000}],
)
def test_the_vector_env_equals_n_single_envs(kwargs):
    n, steps = 7, 1200
    ours = gym.make_vec(ID, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    sync = gym.make_vec(ID, num_envs=n, vectorization_mode="sync", **kwargs)
    assert ours.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    assert ours.single_observation_space == sync.single_observation_space
    assert ours.observation_space == sync.observation_space and ours.action_space == sync.action_space
    a, b = ours.reset(seed=11), sync.reset(seed=11)
    assert data_equivalence(a, b, exact=True)
    ends, end_rewards = 0, set()
    for t, actions in enumerate(reach_actions(np.random.default_rng(4), n, steps)):
        a, b = ours.step(actions), sync.step(actions)
        assert data_equivalence(a, b, exact=True), f"step {t}"
        done = a[2] | a[3]
        ends += int(np.sum(done))
        end_rewards |= set(a[1][done].tolist())
    assert ends > 2 * n and len(end_rewards) >= 2  # the comparison covered autoresets after touches
    # Partial reset and per-env seeds.
    mask = np.array([True, False] * 3 + [True])
    a = ours.reset(seed=[3, 4, 5, 6, 7, 8, 9], options={"reset_mask": mask})
    b = sync.reset(seed=[3, 4, 5, 6, 7, 8, 9], options={"reset_mask": mask})
    assert data_equivalence(a, b, exact=True)


def test_vector_env_n_equals_single_env_i_with_seed_plus_i():
    n = 4
    vec = gym.make_vec(ID, num_envs=n, vectorization_mode="vector_entry_point")
    _, info = vec.reset(seed=20)
    singles = [gym.make(ID).reset(seed=20 + i)[1]["context"] for i in range(n)]
    assert info["context"].tolist() == singles


def test_vector_env_bad_arguments_raise():
    with pytest.raises(ValueError, match="num_envs=0"):
        gym.make_vec(ID, num_envs=0, vectorization_mode="vector_entry_point")
    vec = gym.make_vec(ID, num_envs=3, vectorization_mode="vector_entry_point")
    with pytest.raises(RuntimeError, match="never reset; call reset"):
        vec.step(np.zeros((3, 4), np.float32))
    vec.reset(seed=0)
    with pytest.raises(ValueError, match="shape \\(3, 4\\)"):
        vec.step(np.zeros((2, 4), np.float32))
    with pytest.raises(ValueError, match="2 seeds for 3"):
        vec.reset(seed=[1, 2])
    with pytest.raises(ValueError, match="reset_mask"):
        vec.reset(options={"reset_mask": [True]})
    obs, *_ = vec.step(np.zeros((3, 4)))  # float64 actions are taken as float32
    assert obs["joints"].shape == (3, 4) and obs["obstacles"].dtype == np.int8
    frames = gym.make_vec(ID, num_envs=2, vectorization_mode="vector_entry_point", render_mode="rgb_array")
    frames.reset(seed=0)
    assert [f.shape for f in frames.render()] == [(60, 80, 3)] * 2
