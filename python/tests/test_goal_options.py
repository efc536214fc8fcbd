"""reset(options=...) of cgrail/Reach-v0 and cgrail/OpenEnded-v0: "goal" (a sphere by name or
index, or its change image), "context", an unknown option refused; the packed change map."""

import json
from pathlib import Path

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import cgrail  # noqa: E402,F401  (registers the envs)
from gymnasium.utils.env_checker import data_equivalence  # noqa: E402
from gymnasium.vector import AutoresetMode  # noqa: E402

REACH, OPEN = "cgrail/Reach-v0", "cgrail/OpenEnded-v0"
TRAJECTORY = Path(__file__).parent / "data" / "reach_trajectory.json"


def right_arm_reaches():
    """The fixture's right-arm task: context 56, one reach each of the left, centre and right sphere."""
    task = json.loads(TRAJECTORY.read_text())["tasks"][1]
    assert (task["arm"], task["context"]) == ("right", 56)
    return [np.array(e["action"], np.float32) for e in task["episodes"] if e["sphere"] >= 0]


def reach_change_images():
    """{sphere: the change map the Reach env's observation gave when the right arm lit it}."""
    env = gym.make(REACH, arm="right", context=56, change_map=True)
    env.reset(seed=0)
    images = {}
    for action in right_arm_reaches():
        env.reset()
        done = False
        while not done:
            obs, _, done, _, info = env.step(action)
        images[info["sphere"]] = obs["change"]
    assert sorted(images) == [0, 1, 2]
    return images


def open_change_images():
    """The same reaches in OpenEnded-v0 (the right arm commanded, the left still)."""
    env = gym.make(OPEN)
    env.reset(seed=0)
    images = {}
    for action in right_arm_reaches():
        env.reset(options={"context": 56})
        done = False
        while not done:
            obs, _, done, _, info = env.step(np.stack([np.zeros(4, np.float32), action]))
        assert info["arm"] == 1
        images[info["sphere"]] = obs["change"]
    assert sorted(images) == [0, 1, 2]
    return images


def test_the_change_map_is_packed_and_part_of_the_sphere_s_change_image():
    for images, env_id in [(reach_change_images(), REACH), (open_change_images(), OPEN)]:
        goal_images = gym.make(env_id).unwrapped.goal_images
        assert goal_images.shape == (3, 60, 10) and goal_images.dtype == np.uint8
        full = np.unpackbits(goal_images, axis=-1)
        assert full.shape == (3, 60, 80) and (full.sum(axis=(1, 2)) > 20).all()
        # The spheres' images are disjoint, and more than a pixel apart.
        assert not (full[0] & full[1]).any() and not (full[1] & full[2]).any()
        for s, packed in images.items():
            assert packed.shape == (60, 10) and packed.dtype == np.uint8
            m = np.unpackbits(packed, axis=-1)
            # What the arm hides at the touch does not change: part of the sphere's image.
            assert 0 < m.sum() <= full[s].sum() and not (m & ~full[s]).any()
    # The same reach lights the same pixels in both envs.
    assert all(np.array_equal(reach_change_images()[s], open_change_images()[s]) for s in range(3))


@pytest.mark.parametrize("env_id", [REACH, OPEN])
def test_a_goal_given_as_its_change_image_is_that_sphere(env_id):
    env = gym.make(env_id).unwrapped
    images = open_change_images()
    for s in range(3):
        packed = images[s]
        dense = np.unpackbits(packed, axis=-1)
        norm1 = dense / np.sqrt(dense.sum())  # the paper's map, norm 1
        for image in (packed, dense, dense.astype(bool), norm1, env.goal_images[s]):
            _, info = env.reset(seed=0, options={"goal": image})
            assert info["goal"] == s
    # And it is the pursued goal: the reach of the centre sphere earns +1 only with the centre declared.
    action = right_arm_reaches()[1]
    for goal, want in [(images[1], 1.0), (images[0], 0.0), ("centre", 1.0), (2, 0.0)]:
        if env_id == REACH:
            env = gym.make(REACH, arm="right", goal="left")
            env.reset(seed=0, options={"goal": goal, "context": 56})
            cmd = action
        else:
            env.reset(options={"goal": goal, "context": 56})
            cmd = np.stack([np.zeros(4, np.float32), action])
        done = False
        while not done:
            _, reward, done, _, info = env.step(cmd)
        assert (info["sphere"], reward) == (1, want)


@pytest.mark.parametrize("env_id", [REACH, OPEN])
def test_an_image_of_no_sphere_is_refused_naming_the_problem(env_id):
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    full = np.unpackbits(env.goal_images, axis=-1)
    stray = full[0].copy()
    stray[0, 0] = 1  # a corner far from every sphere
    cases = [
        (np.zeros((60, 80)), "empty change image"),
        (np.zeros((60, 10), np.uint8), "empty change image"),
        (stray, "matches no sphere's: 1 of its"),
        (full[0] | full[2], r"covers more than one sphere \(left, right\)"),
        (np.ones((60, 80)), "matches no sphere's"),
        (np.zeros((80, 60)), r"shape \(80, 60\)"),
        (np.full((60, 80), np.nan), "NaN"),
    ]
    for image, words in cases:
        with pytest.raises(ValueError, match=words):
            env.reset(options={"goal": image})


@pytest.mark.parametrize("env_id", [REACH, OPEN])
def test_context_and_goal_options_hold_for_one_episode_and_unknown_ones_are_refused(env_id):
    env = gym.make(env_id).unwrapped
    base_goal = 0 if env_id == REACH else -1  # Reach-v0's goal="left"; OpenEnded-v0 declares none
    obs, info = env.reset(seed=3, options={"context": "0b000000111", "goal": "right"})
    assert (info["context"], info["goal"]) == (7, 2)
    assert obs["obstacles"].tolist() == [1, 1, 1, 0, 0, 0, 0, 0, 0]
    _, info = env.reset()
    assert info["goal"] == base_goal
    # The fixed context drew nothing: the next contexts are those of a run without it.
    fresh = gym.make(env_id).unwrapped
    assert info["context"] == fresh.reset(seed=3)[1]["context"]
    assert env.reset(options={"context": 0, "goal": None})[1]["goal"] == base_goal
    with pytest.raises(ValueError, match=r"options \['contxt'\]: cgrail/.*takes \['goal', 'context'\]"):
        env.reset(options={"contxt": 7})
    with pytest.raises(ValueError, match=r"options \['reset_mask'\]"):
        env.reset(options={"reset_mask": np.array([True])})  # a vector env's option
    with pytest.raises(ValueError, match="contexts are 0..511"):
        env.reset(options={"context": 512})
    with pytest.raises(ValueError, match=r'options\["goal"\]=5: the goals are the spheres 0 \(left\)'):
        env.reset(options={"goal": 5})
    with pytest.raises(TypeError, match=r'options\["goal"\]=1.5'):
        env.reset(options={"goal": 1.5})


@pytest.mark.parametrize("env_id, arm_shape", [(REACH, (4,)), (OPEN, (2, 4))])
def test_the_vector_envs_take_the_options_once_or_per_env_as_sync_vector_env(env_id, arm_shape):
    n = 3
    images = open_change_images()
    ours = gym.make_vec(env_id, num_envs=n, change_map=True)
    sync = gym.make_vec(env_id, num_envs=n, vectorization_mode="sync", change_map=True)
    for options in [{"goal": images[2]}, {"goal": "centre", "context": 9}, {"goal": np.unpackbits(images[0], axis=-1)}]:
        assert data_equivalence(ours.reset(seed=5, options=options), sync.reset(seed=5, options=options), exact=True)
        zeros = np.zeros((n,) + arm_shape, np.float32)
        assert data_equivalence(ours.step(zeros), sync.step(zeros), exact=True)
    _, info = ours.reset(seed=1, options={"goal": [images[1], "left", None], "context": [1, None, "0b11"]})
    assert info["context"][[0, 2]].tolist() == [1, 3]
    assert info["goal"].tolist() == [1, 0, 0 if env_id == REACH else -1]
    _, info = ours.reset(options={"goal": np.stack([images[2], images[0], images[1]])})
    assert info["goal"].tolist() == [2, 0, 1]
    mask = np.array([False, True, False])
    _, info = ours.reset(options={"reset_mask": mask, "goal": "right"})
    assert info["goal"].tolist() == [0, 2, 0] and info["_goal"].tolist() == mask.tolist()
    with pytest.raises(ValueError, match=r"one per env \(got 2\)"):
        ours.reset(options={"goal": [0, 1]})
    with pytest.raises(ValueError, match=r"options \['gaol'\]"):
        ours.reset(options={"gaol": 1})
    with pytest.raises(ValueError, match="matches no sphere's"):
        ours.reset(options={"goal": np.ones((60, 80))})


def test_a_declared_goal_holds_for_its_episode_and_autoresets_declare_the_env_s_goal():
    # SyncVectorEnv's autoreset calls env.reset() without options, so the
    # next episode declares the env's goal= (none by default); ours does too.
    vec = gym.make_vec(OPEN, num_envs=2, goal="left", max_episode_steps=5, autoreset_mode=AutoresetMode.NEXT_STEP)
    _, info = vec.reset(seed=0, options={"goal": ["right", None]})
    assert info["goal"].tolist() == [2, 0]
    zeros = np.zeros((2, 2, 4), np.float32)
    for _ in range(5):
        *_, trunc, info = vec.step(zeros)
    assert trunc.all()
    _, _, _, _, info = vec.step(zeros)
    assert info["goal"].tolist() == [0, 0] and info["steps"].tolist() == [0, 0]
