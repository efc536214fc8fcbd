"""The open-ended experiment for an agent of your own: ``cgrail/OpenEnded-v0``.

>>> import gymnasium as gym, cgrail
>>> env = gym.make("cgrail/OpenEnded-v0")
>>> obs, info = env.reset(seed=0)                     # the context of trial 0 of `cgrail record --seed 0`
>>> obs["joints"].shape, obs["obstacles"].shape, obs["lit"].shape, obs["change"].shape
((2, 4), (9,), (3,), (60, 10))
>>> obs, info = env.reset(options={"goal": "left"})   # this episode pursues the left sphere

One episode is one trial of the experiment as C-GRAIL lives it, without
C-GRAIL: the context drawn from the seed's contexts stream exactly as
``cgrail record`` draws each trial's (``world.context_draw``), both arms at
the start posture, every sphere unlit; the episode ends when either arm's
scoop touches a present object (a sphere or an obstacle) or after
``world.max_steps`` (800) steps. Every step runs in Rust
(``cgrail::open::OpenEnded``, whose tests replay C-GRAIL's own trials in it
step for step).

- **Observation** (a ``Dict``): ``"joints"``, both arms' joint angles in
  radians (float64 (2, 4): row 0 the left arm, row 1 the right; shoulder
  pitch, roll, yaw, elbow); ``"obstacles"``, the context's 9 bits
  (``MultiBinary(9)``, bit ``i`` = obstacle ``i`` present); ``"lit"``,
  which spheres are lit (``MultiBinary(3)``: left, centre, right); and
  ``"change"``, the camera's 80x60 change map (the paper's goal percept),
  packed 8 pixels a byte: uint8 (60, 10). A sphere lights when a scoop
  touches it, which ends the episode, so the map is zero but on an
  episode's last step when it lit a sphere. ``np.unpackbits(obs["change"],
  axis=-1)`` is the (60, 80) map of 0 and 1 (on a batch too); the paper's
  map, norm 1, is ``m / np.sqrt(m.sum())``. ``change_map=False`` leaves it
  out (it costs the vector env 0 to 5%:
  ``python/benches/change_map_steps.py``).
- **Action**: ``Box(-1, 1, (2, 4), float32)``, both arms' commands; joint
  ``j`` moves by ``a[j] * max_delta[j]`` radians (0.75 degrees by default,
  the shoulder pitch 1.125);
  beyond ``±1`` acts as ``±1``, NaN as 0. The left arm moves first: when it
  touches something, the right arm's command of that step is not applied.
- **Reward**: none by default (the open-ended phase: always 0).
  ``reset(options={"goal": g})`` declares the goal the agent pursues in that
  episode; then the paper's rewards for it apply (the config's
  ``agent.reward_*``: +1 for touching that sphere, 0 another sphere, -1 an
  obstacle, -0.5 at the last step without a touch) and the episode counts
  for that goal. ``g`` is a sphere (``"left"``, ``"centre"``, ``"right"`` or
  0, 1, 2) or its change image: as the observation gives it (uint8 (60,
  10), packed) or as a (60, 80) map (nonzero pixels changed: the unpacked
  map, or the paper's norm-1 map). An image is sphere ``s``'s when every
  changed pixel is on ``s``'s change image or next to one of its pixels
  (``env.unwrapped.goal_images``, uint8 (3, 60, 10), holds the three: what
  lighting each makes with nothing in front of it; a touch's map is part
  of it, the arm hiding the rest); an image of no sphere, or of two, is a
  ``ValueError`` saying so. ``goal=`` of ``make`` is the goal of every
  episode whose reset declares none (None by default).
- **Options** of ``reset``, for the episode it starts: ``"goal"`` (above)
  and ``"context"`` (an int 0..511 or a string such as ``"0b000000111"``:
  this episode's context, drawing none from the stream). Any other key is
  a ``ValueError``.
- **The step limit**: as for ``cgrail/Reach-v0``, the registration says
  ``max_episode_steps=800`` (Gymnasium's ``TimeLimit`` reports
  ``truncated=True`` there); the env itself reports the time-out as
  ``terminated=True``, the paper's reading, unless
  ``timeout_truncates=True``.
- **Seeding** as Gymnasium: ``reset(seed=s)`` starts ``s``'s contexts stream
  over; ``reset()`` continues it; the first ``reset()`` without a seed takes
  one from ``np_random``.
- **Info** (the same keys after ``reset`` and ``step``): ``context``,
  ``steps``, ``goal`` (the declared sphere, -1 for none), ``arm``,
  ``sphere``, ``obstacle`` (what was touched at this step and by which
  arm, -1 for none), ``digest`` (``np.uint64``: the chained digest of every
  world state since the seed; two runs with the same digest went through
  the same states, bit for bit).

``config`` is a TOML file or a mapping of its tables, as for ``cgrail.run``.
The vector env (``gym.make_vec("cgrail/OpenEnded-v0", num_envs=N)``)
steps N worlds in Rust in one call (on several threads if asked), in
Gymnasium's three autoreset modes, and equals N single envs
(``SyncVectorEnv``), env ``i`` seeded with ``seed + i``: see
``OpenEndedVectorEnv``. ``cgrail.RecordTrials`` (``cgrail.record``) records
an env's episodes as a cgrail recording. Not yet: rendering.
"""

from __future__ import annotations

import os  # noqa: F401  (os.PathLike in annotations)
from typing import Any, Mapping, Optional, Union

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _cgrail
from .envs import CHANGE_SHAPE, _check_seed, _config_args, _goal_option, _reset_options

__all__ = ["OpenEndedEnv", "OpenEndedVectorEnv", "ENV_ID"]

#: The id under which ``import cgrail`` registers the env.
ENV_ID = "cgrail/OpenEnded-v0"

_INFO_KEYS = ("context", "steps", "goal", "arm", "sphere", "obstacle", "digest")


def _observation_space(world, change_map: bool) -> spaces.Dict:
    low, high = world.joint_limits
    d = {
        "joints": spaces.Box(np.tile(low, (2, 1)), np.tile(high, (2, 1)), (2, 4), np.float64),
        "obstacles": spaces.MultiBinary(9),
        "lit": spaces.MultiBinary(3),
    }
    if change_map:
        d["change"] = spaces.Box(0, 255, CHANGE_SHAPE, np.uint8)
    return spaces.Dict(d)


def _make_goal(goal: Any) -> Optional[int]:
    """``goal=`` of the constructor: a sphere or None (a change image goes to ``reset``'s options)."""
    return _goal_option(goal, None, "goal")


class OpenEndedEnv(gym.Env):
    """``cgrail/OpenEnded-v0``: the open-ended experiment without an agent (see the module's doc).

    Parameters: ``config`` (TOML path or mapping), ``goal`` (the goal every
    episode declares unless its reset gives one: None, the default, for the
    open-ended phase), ``change_map`` (the packed change map in the
    observation; default True), ``timeout_truncates`` (report the step
    limit as truncated only, not terminated).
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        config: Union[str, "os.PathLike[str]", Mapping[str, Any], None] = None,
        goal: Union[str, int, None] = None,
        change_map: bool = True,
        timeout_truncates: bool = False,
        render_mode: Optional[str] = None,
    ):
        if render_mode is not None:
            raise ValueError(f"render_mode={render_mode!r}: cgrail/OpenEnded-v0 does not render yet; give None")
        self.render_mode = None
        self._default_goal = _make_goal(goal)
        self._world = _cgrail.OpenWorld(**_config_args(config))
        self._truncates = bool(timeout_truncates)
        self._change = bool(change_map)
        self.observation_space = _observation_space(self._world, self._change)
        self.action_space = spaces.Box(-1.0, 1.0, (2, 4), np.float32)
        #: The largest joint step, radians, per joint (what a command of 1 moves).
        self.max_delta = np.array(self._world.max_delta)
        #: Steps after which an episode ends without a touch.
        self.max_steps = self._world.max_steps
        self._goal = -1
        self._context = 0

    @property
    def goal_images(self) -> np.ndarray:
        """Every sphere's change image (left, centre, right), packed as the observation's: uint8 (3, 60, 10)."""
        return self._world.goal_images

    def _obs(self, joints, lit, change=None) -> dict:
        bits = np.array([(self._context >> k) & 1 for k in range(9)], dtype=np.int8)
        obs = {"joints": joints, "obstacles": bits, "lit": lit}
        if self._change:
            obs["change"] = change if change is not None else np.zeros(CHANGE_SHAPE, np.uint8)
        return obs

    def _info(self, steps: int, arm: int, sphere: int, obstacle: int, digest: int) -> dict:
        return {
            "context": self._context,
            "steps": steps,
            "goal": self._goal,
            "arm": arm,
            "sphere": sphere,
            "obstacle": obstacle,
            "digest": np.uint64(digest),
        }

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        contexts, goals = _reset_options(options, 1, self._world.goal_of_image, ENV_ID)
        context = None if contexts is None or contexts[0] < 0 else contexts[0]
        goal = self._default_goal if goals is None or goals[0] < 0 else goals[0]
        if seed is not None:
            seed = _check_seed(seed)
        super().reset(seed=seed)
        if seed is not None:
            self._world.seed(seed)
        elif not self._world.seeded():
            self._world.seed(int(self.np_random.integers(0, 2**63)))
        joints, self._context, lit, digest = self._world.reset(context, goal)
        self._goal = -1 if goal is None else goal
        return self._obs(joints, lit), self._info(0, -1, -1, -1, digest)

    def step(self, action):
        a = np.asarray(action, dtype=np.float32)
        if a.shape != (2, 4):
            raise ValueError(f"action of shape {a.shape}: give (2, 4), 4 numbers in [-1, 1] per arm (left, right)")
        joints, lit, reward, ended, timeout, arm, sphere, obstacle, steps, change, digest = self._world.step(a)
        terminated = ended and not (timeout and self._truncates)
        truncated = timeout and self._truncates
        return self._obs(joints, lit, change), reward, terminated, truncated, self._info(steps, arm, sphere, obstacle, digest)


class OpenEndedVectorEnv(VectorEnv):
    """``num_envs`` copies of ``cgrail/OpenEnded-v0`` stepped in Rust in one call (GIL released).

    ``gym.make_vec("cgrail/OpenEnded-v0", num_envs=N, ...)`` builds it (its
    default ``vectorization_mode`` is ``"vector_entry_point"``), with the
    parameters of ``OpenEndedEnv`` and, as ``cgrail.envs.ReachVectorEnv``:

    - ``autoreset_mode``: Gymnasium's ``AutoresetMode`` (or its value).
      ``NEXT_STEP`` (the default, as ``SyncVectorEnv``): the step after an
      env's episode ends starts its next one (its action ignored, reward 0,
      both flags false), drawing its context from its stream and declaring
      the env's ``goal`` (as ``SyncVectorEnv``'s ``env.reset()`` does: a goal
      a ``reset`` declared holds for that episode only). ``SAME_STEP``: the
      step that ends an episode returns the next episode's first
      observation, the last one in ``info["final_obs"]`` and its info in
      ``info["final_info"]``. ``DISABLED``: ended envs wait for
      ``reset(options={"reset_mask": mask})`` (the way to declare a new goal
      per episode without an extra reset).
    - ``threads``: ``1`` (the default), ``K`` (each stepping at least 64
      worlds), or ``None``: a core per 1,024 worlds, at most every core; the
      same bytes on any number.
    - ``max_episode_steps`` (Gymnasium passes the registration's 800): the
      step that reaches it reports ``truncated=True``, as ``TimeLimit``
      does on the single env.

    So it equals ``N`` single envs (``vectorization_mode="sync"``) step for
    step, in every autoreset mode. ``reset(seed=s)`` seeds env ``i`` with
    ``s + i`` (or give a list of seeds). Options of ``reset``: ``"goal"``
    and ``"context"`` (one for every env, or a sequence of ``num_envs``;
    a ``(num_envs, 60, 10)`` array is a change image per env) and
    ``"reset_mask"``. Observations are batched: ``"joints"`` (N, 2, 4),
    ``"obstacles"`` (N, 9), ``"lit"`` (N, 3), ``"change"`` (N, 60, 10);
    infos: ``context``, ``steps``, ``goal``, ``arm``, ``sphere``,
    ``obstacle`` as int64 arrays and ``digest`` as uint64, each with its
    ``_key`` mask.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int = 1,
        config: Union[str, "os.PathLike[str]", Mapping[str, Any], None] = None,
        goal: Union[str, int, None] = None,
        change_map: bool = True,
        timeout_truncates: bool = False,
        render_mode: Optional[str] = None,
        autoreset_mode: Union[AutoresetMode, str] = AutoresetMode.NEXT_STEP,
        threads: Optional[int] = 1,
        max_episode_steps: Optional[int] = None,
    ):
        if render_mode is not None:
            raise ValueError(f"render_mode={render_mode!r}: cgrail/OpenEnded-v0 does not render yet; give None")
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs={num_envs!r}: give a positive int")
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            names = ", ".join(f"AutoresetMode.{m.name}" for m in AutoresetMode)
            raise ValueError(f"autoreset_mode={autoreset_mode!r}: give one of {names}") from None
        if max_episode_steps is not None and (
            isinstance(max_episode_steps, bool) or not isinstance(max_episode_steps, (int, np.integer)) or max_episode_steps < 1
        ):
            raise ValueError(f"max_episode_steps={max_episode_steps!r}: give a positive int or None")
        if threads is not None and (isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1):
            raise ValueError(f"threads={threads!r}: give None (every core, for many environments) or a positive int")
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self.autoreset_mode = mode
        #: Gymnasium's time limit (the registration's 800): the step that reaches it reports truncated, as TimeLimit does.
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        self.num_envs = int(num_envs)
        self.render_mode = None
        self._change = bool(change_map)
        self._worlds = _cgrail.OpenWorlds(
            self.num_envs,
            goal=_make_goal(goal),
            change_map=self._change,
            timeout_truncates=bool(timeout_truncates),
            threads=None if threads is None else int(threads),
            time_limit=self.max_episode_steps,
            **_config_args(config),
        )
        single = OpenEndedEnv(config=config, change_map=self._change)
        self.single_observation_space = single.observation_space
        self.single_action_space = single.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        #: The largest joint step, radians, per joint (what a command of 1 moves).
        self.max_delta = single.max_delta
        #: Steps after which an episode ends without a touch.
        self.max_steps = self._worlds.max_steps

    @property
    def threads(self) -> int:
        """The threads that step the worlds."""
        return self._worlds.threads

    @property
    def goal_images(self) -> np.ndarray:
        """Every sphere's change image (left, centre, right), packed as the observation's: uint8 (3, 60, 10)."""
        return self._worlds.goal_images

    def _split(self, batch, mask: Optional[np.ndarray] = None):
        """Observations, rewards, flags and infos (for a partial reset, infos only where ``mask``)."""
        joints, obstacles, lit, change, reward, term, trunc, *values = batch
        obs = {"joints": joints, "obstacles": obstacles, "lit": lit}
        if self._change:
            obs["change"] = change
        info = {}
        every = np.ones(self.num_envs, dtype=bool) if mask is None else None  # one fresh mask for every key
        for key, value in zip(_INFO_KEYS, values):
            if mask is None:
                info[key], info["_" + key] = value, every
            else:
                info[key], info["_" + key] = np.where(mask, value, value.dtype.type(0)), mask.copy()
        return obs, reward, term, trunc, info

    def reset(self, *, seed=None, options: Optional[dict] = None):
        n = self.num_envs
        contexts, goals = _reset_options(options, n, self._worlds.goal_of_image, ENV_ID, ("reset_mask",))
        mask = None
        if options and "reset_mask" in options:
            mask = np.asarray(options["reset_mask"])
            if mask.dtype != np.bool_ or mask.shape != (n,) or not mask.any():
                raise ValueError(f"options['reset_mask']: give a bool array of shape ({n},) with a True")
        if seed is None:
            seeds: list = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
            seeds = [_check_seed(seed + i) for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"{len(seeds)} seeds for {n} environments: give one int, or one per environment")
            seeds = [None if s is None else _check_seed(s) for s in seeds]
        super().reset(seed=int(seed) if isinstance(seed, (int, np.integer)) else None)
        for i, s in enumerate(seeds):
            if mask is not None and not mask[i]:
                continue
            if s is not None:
                self._worlds.seed(i, s)
            elif not self._worlds.seeded(i):
                self._worlds.seed(i, int(self.np_random.integers(0, 2**63)))
        batch = self._worlds.reset(None if mask is None else mask.tolist(), contexts, goals)
        obs, _, _, _, info = self._split(batch, mask)
        return obs, info

    def step(self, actions):
        a = np.asarray(actions, dtype=np.float32)
        if a.shape != (self.num_envs, 2, 4):
            raise ValueError(f"actions of shape {a.shape}: give ({self.num_envs}, 2, 4), both arms' commands per env")
        a = np.ascontiguousarray(a)
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            return self._split(self._worlds.step(a, autoreset=True))
        obs, reward, term, trunc, info = self._split(self._worlds.step(a, autoreset=False))
        done = term | trunc
        if self.autoreset_mode == AutoresetMode.DISABLED or not done.any():
            return obs, reward, term, trunc, info
        # Same-step autoreset, as SyncVectorEnv: the ended envs' last
        # observation and info go to final_obs / final_info, and they start
        # their next episode now.
        final_obs = np.full(self.num_envs, None, dtype=object)
        for i in np.flatnonzero(done):
            final_obs[i] = {k: v[i] for k, v in obs.items()}
        final_info = {}
        for key in _INFO_KEYS:
            final_info[key], final_info["_" + key] = np.where(done, info[key], info[key].dtype.type(0)), done.copy()
        new_obs, _, _, _, new_info = self._split(self._worlds.reset(done.tolist()), done)
        for k in obs:
            obs[k] = np.where(done.reshape((-1,) + (1,) * (obs[k].ndim - 1)), new_obs[k], obs[k])
        for key in _INFO_KEYS:
            info[key] = np.where(done, new_info[key], info[key])
        info["final_obs"], info["_final_obs"] = final_obs, done.copy()
        info["final_info"], info["_final_info"] = final_info, done.copy()
        return obs, reward, term, trunc, info


def register() -> None:
    """Register ``cgrail/OpenEnded-v0`` with Gymnasium (``import cgrail`` does it)."""
    if ENV_ID not in gym.registry:
        gym.register(
            id=ENV_ID,
            entry_point="cgrail.open_ended:OpenEndedEnv",
            vector_entry_point="cgrail.open_ended:OpenEndedVectorEnv",
            max_episode_steps=800,
        )
