"""The C-GRAIL world as a Gymnasium environment: ``cgrail/Reach-v0``.

>>> import gymnasium as gym, cgrail
>>> env = gym.make("cgrail/Reach-v0", goal="left", arm="left")
>>> obs, info = env.reset(seed=0)
>>> obs["joints"].shape, obs["obstacles"].shape
((4,), (9,))

One episode is one trial of the experiment as the pursued goal's expert
lives it (the paper's Section IV-A and Appendix): the arm ``arm`` starts at
the start posture in a context of present obstacles and moves until its
scoop's touch sensor touches a present object or ``world.max_steps`` (800)
steps have passed. Every step runs in Rust (``cgrail::sim::World``).

- **Observation** (a ``Dict``): ``"joints"``, the arm's 4 joint angles in
  radians (shoulder pitch, roll, yaw, elbow; float64, within the joint
  limits); ``"obstacles"``, the context's 9 bits (``MultiBinary(9)``, bit
  ``i`` = obstacle ``i`` present; obstacle ``3 t + k`` is plate ``k`` (left,
  middle, right) of sphere ``t``); with ``change_map=True`` also
  ``"change"``, the camera's 80x60 change map (float64 (60, 80), norm 1,
  all zeros except on the step that lights a sphere), GRAIL's goal input.
- **Action**: ``Box(-1, 1, (4,), float32)``; joint ``j`` moves by
  ``a[j] * max_delta[j]`` radians (``world.max_delta_deg`` times
  ``world.joint_delta_scale``, 0.75 degrees by default), so 1 is the
  fastest step; beyond ``±1`` acts as ``±1``, NaN as 0.
- **Reward** (the config's ``agent.reward_*``, the Appendix's values by
  default): +1 touching the pursued sphere, 0 another sphere, -1 an
  obstacle, each ending the episode (``terminated``); -0.5 at the 800th
  step without a touch.
- **The step limit** is reported as ``terminated=True`` with its -0.5, as
  the paper's experts see it (the trial ends, the critic does not
  bootstrap). ``timeout_truncates=True`` reports it as ``truncated=True``
  (same reward) for learners that treat a time limit as a cut. The env
  keeps its own limit: do not wrap it in a ``TimeLimit`` of 800.
- **Context**: ``context=None`` draws a new context at every episode from
  the contexts stream of the seed, exactly as ``cgrail record`` draws its
  trials' contexts (``world.context_draw``), so after ``reset(seed=s)`` the
  episodes meet the contexts of ``cgrail record --seed s``'s trials. An int
  (0..511) or a string (``"0b000000111"``) fixes it.
- **Seeding** follows Gymnasium: ``reset(seed=s)`` reseeds (and
  ``np_random`` with it); ``reset()`` continues the stream; the first
  ``reset()`` without a seed takes one from ``np_random`` (from entropy).
  The world itself draws nothing, so a seed and a sequence of actions
  give the same observations bit for bit, on any machine.
- **Info**: ``context`` (the episode's 9-bit context), ``steps`` (steps so
  far), ``sphere`` and ``obstacle`` (the index of the object touched at
  this step, -1 for none).
- ``render_mode="rgb_array"``: ``render()`` is the fixed camera's image,
  uint8 (60, 80, 3): arms blue, spheres red (green once touched),
  obstacles brown.

``config`` is a TOML file or a mapping of its tables, as for ``cgrail.run``.

The vector env (``gym.make_vec("cgrail/Reach-v0", num_envs=N,
vectorization_mode="vector_entry_point")``) steps N worlds in one call with
the GIL released and resets an ended episode at the next step (Gymnasium's
next-step autoreset, as ``SyncVectorEnv``); it equals N single envs, env
``i`` seeded with ``seed + i``.
"""

from __future__ import annotations

import json
import os
from typing import Any, Mapping, Optional, Tuple, Union

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _cgrail

__all__ = ["ReachEnv", "ReachVectorEnv", "ENV_ID"]

#: The id under which ``import cgrail`` registers the env.
ENV_ID = "cgrail/Reach-v0"

_MAX_SEED = 2**64 - 1
_INFO_KEYS = ("context", "steps", "sphere", "obstacle")


def _config_args(config: Union[str, "os.PathLike[str]", Mapping[str, Any], None]) -> dict:
    if config is None:
        return {}
    if isinstance(config, Mapping):
        return {"config_json": json.dumps(config)}
    if isinstance(config, (str, os.PathLike)):
        return {"config_file": os.fspath(config)}
    raise TypeError(f"config={config!r}: give None, a TOML file's path, or a mapping of its tables")


def _check_seed(seed: Any) -> int:
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"seed={seed!r}: give an int in 0..2**64-1 or None")
    if not 0 <= int(seed) <= _MAX_SEED:
        raise ValueError(f"seed={seed}: give an int in 0..2**64-1 (cgrail's seeds are 64-bit) or None")
    return int(seed)


def _worlds(n: int, goal, arm, context, config, change_map, timeout_truncates) -> _cgrail.Worlds:
    if not isinstance(arm, str):
        raise TypeError(f"arm={arm!r}: give \"left\" or \"right\"")
    return _cgrail.Worlds(
        n,
        goal,
        arm,
        context,
        change_map=bool(change_map),
        timeout_truncates=bool(timeout_truncates),
        **_config_args(config),
    )


def _observation_space(worlds: _cgrail.Worlds, change_map: bool) -> spaces.Dict:
    low, high = worlds.joint_limits
    d = {
        "joints": spaces.Box(np.array(low), np.array(high), (4,), np.float64),
        "obstacles": spaces.MultiBinary(9),
    }
    if change_map:
        d["change"] = spaces.Box(0.0, 1.0, (60, 80), np.float64)
    return spaces.Dict(d)


class ReachEnv(gym.Env):
    """``cgrail/Reach-v0``: reach sphere ``goal`` with arm ``arm`` (see the module's doc).

    Parameters: ``goal`` ("left", "centre", "right"), ``arm`` ("left",
    "right"), ``context`` (None, 0..511 or "0b..."), ``config`` (TOML path
    or mapping), ``change_map`` (add the 80x60 change map),
    ``timeout_truncates`` (report the step limit as truncated),
    ``render_mode`` (None or "rgb_array").
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(
        self,
        goal: Union[str, int] = "left",
        arm: str = "left",
        context: Union[None, int, str] = None,
        config: Union[str, "os.PathLike[str]", Mapping[str, Any], None] = None,
        change_map: bool = False,
        timeout_truncates: bool = False,
        render_mode: Optional[str] = None,
    ):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode={render_mode!r}: give None or \"rgb_array\"")
        self.render_mode = render_mode
        self._worlds = _worlds(1, goal, arm, context, config, change_map, timeout_truncates)
        self._change = bool(change_map)
        self.observation_space = _observation_space(self._worlds, self._change)
        self.action_space = spaces.Box(-1.0, 1.0, (4,), np.float32)
        #: The largest joint step, radians, per joint (what an action of 1 moves).
        self.max_delta = np.array(self._worlds.max_delta)
        #: Steps after which an episode ends without a touch.
        self.max_steps = self._worlds.max_steps

    def _split(self, batch) -> Tuple[dict, tuple, dict]:
        joints, obstacles, change, reward, term, trunc, context, steps, sphere, obstacle = batch
        obs = {"joints": joints[0], "obstacles": obstacles[0]}
        if self._change:
            obs["change"] = change[0]
        info = {
            "context": int(context[0]),
            "steps": int(steps[0]),
            "sphere": int(sphere[0]),
            "obstacle": int(obstacle[0]),
        }
        return obs, (float(reward[0]), bool(term[0]), bool(trunc[0])), info

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        if seed is not None:
            seed = _check_seed(seed)
        super().reset(seed=seed)
        if seed is not None:
            self._worlds.seed(0, seed)
        elif not self._worlds.seeded(0):
            self._worlds.seed(0, int(self.np_random.integers(0, 2**63)))
        obs, _, info = self._split(self._worlds.reset())
        return obs, info

    def step(self, action):
        a = np.asarray(action, dtype=np.float32)
        if a.shape != (4,):
            raise ValueError(f"action of shape {a.shape}: give 4 numbers in [-1, 1] (one per joint)")
        obs, (reward, terminated, truncated), info = self._split(self._worlds.step(a.reshape(1, 4)))
        return obs, reward, terminated, truncated, info

    def render(self):
        if self.render_mode == "rgb_array":
            return self._worlds.render(0)
        return None


class ReachVectorEnv(VectorEnv):
    """``num_envs`` copies of ``cgrail/Reach-v0`` stepped in Rust in one call (GIL released).

    ``gym.make_vec("cgrail/Reach-v0", num_envs=N,
    vectorization_mode="vector_entry_point", goal=..., ...)`` builds it, with
    the parameters of ``ReachEnv``. Next-step autoreset: the step after an
    env's episode ends starts its next one (its action ignored, reward 0,
    both flags false), as ``SyncVectorEnv`` does. ``reset(seed=s)`` seeds
    env ``i`` with ``s + i`` (or give a list of seeds);
    ``options={"reset_mask": mask}`` resets only where the mask is true.
    Infos: ``context``, ``steps``, ``sphere``, ``obstacle`` as int64 arrays,
    each with its ``_key`` mask.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        goal: Union[str, int] = "left",
        arm: str = "left",
        context: Union[None, int, str] = None,
        config: Union[str, "os.PathLike[str]", Mapping[str, Any], None] = None,
        change_map: bool = False,
        timeout_truncates: bool = False,
        render_mode: Optional[str] = None,
    ):
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs={num_envs!r}: give a positive int")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode={render_mode!r}: give None or \"rgb_array\"")
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self._worlds = _worlds(self.num_envs, goal, arm, context, config, change_map, timeout_truncates)
        self._change = bool(change_map)
        self.single_observation_space = _observation_space(self._worlds, self._change)
        self.single_action_space = spaces.Box(-1.0, 1.0, (4,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.max_delta = np.array(self._worlds.max_delta)
        self.max_steps = self._worlds.max_steps

    def _split(self, batch, mask: Optional[np.ndarray] = None):
        """Observations, rewards, flags and infos (for a partial reset, infos only where ``mask``)."""
        joints, obstacles, change, reward, term, trunc, context, steps, sphere, obstacle = batch
        obs = {"joints": joints, "obstacles": obstacles}
        if self._change:
            obs["change"] = change
        info = {}
        for key, value in zip(_INFO_KEYS, (context, steps, sphere, obstacle)):
            if mask is None:
                info[key], info["_" + key] = value, np.ones(self.num_envs, dtype=bool)
            else:
                info[key], info["_" + key] = np.where(mask, value, 0), mask.copy()
        return obs, reward, term, trunc, info

    def reset(self, *, seed=None, options: Optional[dict] = None):
        n = self.num_envs
        mask = None
        if options and "reset_mask" in options:
            mask = np.asarray(options["reset_mask"])
            if mask.dtype != np.bool_ or mask.shape != (n,) or not mask.any():
                raise ValueError(f"options['reset_mask']: give a bool array of shape ({n},) with a True")
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
            seeds = [_check_seed(seed + i) for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"{len(seeds)} seeds for {n} environments: give one int, or one per environment")
            seeds = [None if s is None else _check_seed(s) for s in seeds]
        super().reset(seed=seed if isinstance(seed, (int, np.integer)) else None)
        for i, s in enumerate(seeds):
            if mask is not None and not mask[i]:
                continue
            if s is not None:
                self._worlds.seed(i, s)
            elif not self._worlds.seeded(i):
                self._worlds.seed(i, int(self.np_random.integers(0, 2**63)))
        obs, _, _, _, info = self._split(self._worlds.reset(None if mask is None else mask.tolist()), mask)
        return obs, info

    def step(self, actions):
        return self._split(self._worlds.step(actions, autoreset=True))

    def render(self):
        if self.render_mode == "rgb_array":
            return tuple(self._worlds.render_all())
        return None


def register() -> None:
    """Register ``cgrail/Reach-v0`` with Gymnasium (``import cgrail`` does it)."""
    if ENV_ID not in gym.registry:
        gym.register(
            id=ENV_ID,
            entry_point="cgrail.envs:ReachEnv",
            vector_entry_point="cgrail.envs:ReachVectorEnv",
        )
