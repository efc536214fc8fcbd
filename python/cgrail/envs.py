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
  ``"change"``, the camera's 80x60 change map, GRAIL's goal input, packed
  8 pixels a byte: uint8 (60, 10), all zeros except on the step that
  lights a sphere (the episode's last). ``np.unpackbits(obs["change"],
  axis=-1)`` is the (60, 80) map of 0 and 1 (on a batch too); the paper's
  map, norm 1, is ``m / np.sqrt(m.sum())``. Packed, it costs the vector
  env 3 to 6%; the dense float64 map it replaces made it about 4 times
  slower (``python/benches/change_map_steps.py``).
- **Action**: ``Box(-1, 1, (4,), float32)``; joint ``j`` moves by
  ``a[j] * max_delta[j]`` radians (``world.max_delta_deg`` times
  ``world.joint_delta_scale``: 0.75 degrees by default, the shoulder
  pitch 1.125), so 1 is the
  fastest step; beyond ``±1`` acts as ``±1``, NaN as 0.
- **Reward** (the config's ``agent.reward_*``, the Appendix's values by
  default): +1 touching the pursued sphere, 0 another sphere, -1 an
  obstacle, each ending the episode (``terminated``); -0.5 at the 800th
  step without a touch.
- **The step limit** (``world.max_steps``, 800). The registration says
  ``max_episode_steps=800``, so ``gym.make`` wraps the env in Gymnasium's
  ``TimeLimit`` and the last step reports ``truncated=True``, as Gymnasium's
  convention has it, and ``env.spec.max_episode_steps`` is 800 for the
  tools that read it. The env itself reports that step as
  ``terminated=True`` too, with its -0.5, by default: that is the paper's
  reading, kept because cgrail reproduces the paper (its experts' critic
  does not bootstrap at the end of a trial: the timeout is a terminal
  penalty, not a cut). For Gymnasium's reading alone
  (``terminated=False, truncated=True``: a learner bootstraps from the last
  state) pass ``timeout_truncates=True``. With a config that changes
  ``world.max_steps``, give ``gym.make`` the same ``max_episode_steps``.
- **A step counter**: the observation has none (the paper's experts see
  joints and context only);
  ``gymnasium.wrappers.TimeAwareObservation(env, flatten=False)`` adds it
  as ``"time"``.
- **Context**: ``context=None`` draws a new context at every episode from
  the contexts stream of the seed, exactly as ``cgrail record`` draws its
  trials' contexts (``world.context_draw``), so after ``reset(seed=s)`` the
  episodes meet the contexts of ``cgrail record --seed s``'s trials. An int
  (0..511) or a string (``"0b000000111"``) fixes it.
- **Options** of ``reset``, for the episode it starts (later resets go back
  to the env's ``goal`` and ``context``): ``"context"`` (an int or a string
  as above; draws none from the stream) and ``"goal"``, the sphere pursued:
  ``"left"``, ``"centre"``, ``"right"``, 0, 1, 2, or the sphere's change
  image, as the observation gives it (uint8 (60, 10), packed) or as a
  (60, 80) map (nonzero pixels changed: the unpacked map, or the paper's
  norm-1 map). An image is sphere ``s``'s when every changed pixel is on
  ``s``'s change image or next to one of its pixels (``goal_images``
  holds the three, uint8 (3, 60, 10): what lighting each makes with
  nothing in front of it; a touch's map is part of it, the arm hiding the
  rest); an image of no sphere, or of two, is a ``ValueError`` saying so.
  Any other key is a ``ValueError``.
- **Seeding** follows Gymnasium: ``reset(seed=s)`` reseeds (and
  ``np_random`` with it); ``reset()`` continues the stream; the first
  ``reset()`` without a seed takes one from ``np_random`` (from entropy).
  The world itself draws nothing, so a seed and a sequence of actions
  give the same observations bit for bit, on any machine.
- **Info**: ``context`` (the episode's 9-bit context), ``steps`` (steps so
  far), ``goal`` (the sphere this episode pursues), ``sphere`` and
  ``obstacle`` (the index of the object touched at this step, -1 for none).
- ``render_mode="rgb_array"``: ``render()`` is the fixed camera's image,
  uint8 (60, 80, 3): arms blue, spheres red (green once touched),
  obstacles brown. ``render_mode="human"`` shows it in a pygame window,
  six times larger, at every reset and step (``pip install pygame``);
  without pygame ``gym.make`` refuses it at once, naming pygame.
- **Wrappers**: ``NormalizeObservation`` and the other wrappers that want a
  ``Box`` observation take the ``Dict`` after
  ``gymnasium.wrappers.FlattenObservation`` (joints, then obstacles, then
  the change map): ``NormalizeObservation(FlattenObservation(env))``.
- **State**: ``get_state()`` returns bytes from which ``set_state(state)``
  continues bit for bit (a planner's look-ahead); the env pickles and
  ``copy.deepcopy``-s, so it goes to ``AsyncVectorEnv``'s subprocesses too.

``config`` is a TOML file or a mapping of its tables, as for ``cgrail.run``.

The vector env (``gym.make_vec("cgrail/Reach-v0", num_envs=N)``, whose
default ``vectorization_mode`` is ``"vector_entry_point"``) steps N worlds
in one call with the GIL released, on several threads if asked
(``threads=``), and equals N single envs, env ``i`` seeded with ``seed + i``: see
``ReachVectorEnv``.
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
from gymnasium.error import DependencyNotInstalled

from . import _cgrail

__all__ = ["ReachEnv", "ReachVectorEnv", "ENV_ID"]

#: The id under which ``import cgrail`` registers the env.
ENV_ID = "cgrail/Reach-v0"

_MAX_SEED = 2**64 - 1
_INFO_KEYS = ("context", "steps", "goal", "sphere", "obstacle")
_SPHERES = {"left": 0, "centre": 1, "center": 1, "right": 2}
#: The options ``reset`` takes (a vector env also takes ``"reset_mask"``).
_OPTIONS = ("goal", "context")
#: The packed change map's shape: 80 pixels a row, 8 a byte (``np.unpackbits(m, axis=-1)`` is the (60, 80) map).
CHANGE_SHAPE = (60, 10)


def _packed_image(image: np.ndarray) -> bytes:
    """A goal's change image as the 600 bytes of the packed map."""
    if image.shape == CHANGE_SHAPE and image.dtype == np.uint8:
        return image.tobytes()
    if image.shape == (60, 80) and image.dtype.kind in "biuf":
        if image.dtype.kind == "f" and not np.isfinite(image).all():
            raise ValueError('options["goal"]: a change image with NaN or infinite pixels')
        return np.packbits(image != 0, axis=-1).tobytes()
    raise ValueError(
        f'options["goal"]: an image of shape {image.shape} ({image.dtype}): give a sphere\'s change image '
        "as the observation gives it (uint8 (60, 10), packed) or as a (60, 80) map (nonzero: changed)"
    )


def _goal_option(goal: Any, match, name: str = 'options["goal"]') -> Optional[int]:
    """A goal: None, a sphere by name or index, or (with ``match``, which names its sphere) its change image."""
    if goal is None:
        return None
    if isinstance(goal, np.ndarray) and goal.ndim > 0 and match is not None:
        return int(match(_packed_image(goal)))
    if isinstance(goal, np.ndarray) and goal.ndim == 0:
        goal = goal.item()
    image = " or a change image" if match is not None else ""
    if isinstance(goal, str):
        if goal in _SPHERES:
            return _SPHERES[goal]
        raise ValueError(f'{name}={goal!r}: give "left", "centre" or "right" (or 0, 1, 2{image}), or None')
    if isinstance(goal, (bool, np.bool_)) or not isinstance(goal, (int, np.integer)):
        raise TypeError(f'{name}={goal!r}: give "left", "centre" or "right" (or 0, 1, 2{image}), or None')
    if not 0 <= int(goal) <= 2:
        raise ValueError(f"{name}={goal}: the goals are the spheres 0 (left), 1 (centre), 2 (right)")
    return int(goal)


def _context_option(context: Any) -> Optional[int]:
    """A reset's context: None (drawn), an int 0..511 or a string such as ``"0b000000111"``."""
    if context is None:
        return None
    if isinstance(context, str):
        text = context.strip().replace("_", "")
        try:
            if text[:2].lower() == "0b":
                value = int(text[2:], 2)
            elif text[:2].lower() == "0x":
                value = int(text[2:], 16)
            else:
                value = int(text)
        except ValueError:
            raise ValueError(f'options["context"]={context!r}: give 0..511 or a string such as "0b000000111"') from None
    elif isinstance(context, (bool, np.bool_)) or not isinstance(context, (int, np.integer)):
        raise TypeError(f'options["context"]={context!r}: give None, an int in 0..511 or a string such as "0b000000111"')
    else:
        value = int(context)
    if not 0 <= value <= 511:
        raise ValueError(f'options["context"]={context!r}: contexts are 0..511 (bit i = obstacle i present)')
    return value


def _per_env(name: str, value: Any, n: int, parse, image_ndim: int = 2) -> Optional[list]:
    """An option given once for every env or once per env (a sequence of ``n``), as ints (-1: none)."""
    if value is None:
        return None
    one = isinstance(value, (str, int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if isinstance(value, np.ndarray):
        one = value.ndim == 0 or (name == "goal" and value.ndim == image_ndim)
    if one:
        v = parse(value.item() if isinstance(value, np.ndarray) and value.ndim == 0 else value)
        return [-1 if v is None else v] * n
    try:
        values = list(value)
    except TypeError:
        values = [value] * n  # not a sequence: parse names what is wrong with it
    if len(values) != n:
        raise ValueError(f'options["{name}"]: give one value for every env or {n}, one per env (got {len(values)})')
    return [-1 if (v := parse(x)) is None else v for x in values]


def _reset_options(options: Optional[dict], n: int, match, env_id: str, extra: tuple = ()):
    """``options``' contexts and goals, one per env (-1: the env's own), or None; an unknown key is an error."""
    options = dict(options or {})
    unknown = sorted(set(options) - set(_OPTIONS) - set(extra))
    if unknown:
        raise ValueError(f"options {unknown}: {env_id} takes {list(_OPTIONS + extra)}")
    contexts = _per_env("context", options.get("context"), n, _context_option)
    goals = _per_env("goal", options.get("goal"), n, lambda g: _goal_option(g, match))
    return contexts, goals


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


def _worlds(n: int, goal, arm, context, config, change_map, timeout_truncates, threads=1, time_limit=None):
    if not isinstance(arm, str):
        raise TypeError(f"arm={arm!r}: give \"left\" or \"right\"")
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1):
        raise ValueError(f"threads={threads!r}: give None (every core, for many environments) or a positive int")
    return _cgrail.Worlds(
        n,
        goal,
        arm,
        context,
        change_map=bool(change_map),
        timeout_truncates=bool(timeout_truncates),
        threads=None if threads is None else int(threads),
        time_limit=time_limit,
        **_config_args(config),
    )


def _render_mode(render_mode: Optional[str]) -> Optional[str]:
    if render_mode not in (None, "rgb_array", "human"):
        raise ValueError(f"render_mode={render_mode!r}: give None, \"rgb_array\" or \"human\" (needs pygame)")
    if render_mode == "human":
        try:
            import pygame  # noqa: F401
        except ImportError:
            raise DependencyNotInstalled(
                "render_mode=\"human\" shows the camera in a pygame window: pip install pygame, "
                "or use render_mode=\"rgb_array\" and draw the frames yourself"
            ) from None
    return render_mode


class _Window:
    """The pygame window of ``render_mode="human"`` (as Gymnasium's ``HumanRendering`` draws it)."""

    def __init__(self, fps: int):
        import pygame

        self.pygame, self.fps = pygame, fps
        self.window = self.clock = None

    def show(self, frame: np.ndarray) -> None:
        pygame = self.pygame
        size = (frame.shape[1] * 6, frame.shape[0] * 6)
        if self.window is None:
            pygame.init()
            pygame.display.init()
            self.window = pygame.display.set_mode(size)
            self.clock = pygame.time.Clock()
        surf = pygame.surfarray.make_surface(np.transpose(frame, (1, 0, 2)))
        self.window.blit(pygame.transform.scale(surf, size), (0, 0))
        pygame.event.pump()
        self.clock.tick(self.fps)
        pygame.display.flip()

    def close(self) -> None:
        if self.window is not None:
            self.pygame.display.quit()
            self.pygame.quit()
            self.window = None


def _observation_space(worlds: _cgrail.Worlds, change_map: bool) -> spaces.Dict:
    low, high = worlds.joint_limits
    d = {
        "joints": spaces.Box(np.array(low), np.array(high), (4,), np.float64),
        "obstacles": spaces.MultiBinary(9),
    }
    if change_map:
        d["change"] = spaces.Box(0, 255, CHANGE_SHAPE, np.uint8)
    return spaces.Dict(d)


class ReachEnv(gym.Env):
    """``cgrail/Reach-v0``: reach sphere ``goal`` with arm ``arm`` (see the module's doc).

    Parameters: ``goal`` ("left", "centre", "right"), ``arm`` ("left",
    "right"), ``context`` (None, 0..511 or "0b..."), ``config`` (TOML path
    or mapping), ``change_map`` (add the packed 80x60 change map),
    ``timeout_truncates`` (report the step limit as truncated only, not
    terminated), ``render_mode`` (None, "rgb_array", or "human" with pygame).
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 30}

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
        self.render_mode = _render_mode(render_mode)
        self._window = _Window(self.metadata["render_fps"]) if render_mode == "human" else None
        self._worlds = _worlds(1, goal, arm, context, config, change_map, timeout_truncates)
        self._change = bool(change_map)
        self.observation_space = _observation_space(self._worlds, self._change)
        self.action_space = spaces.Box(-1.0, 1.0, (4,), np.float32)
        #: The largest joint step, radians, per joint (what an action of 1 moves).
        self.max_delta = np.array(self._worlds.max_delta)
        #: Steps after which an episode ends without a touch.
        self.max_steps = self._worlds.max_steps

    def _split(self, batch) -> Tuple[dict, tuple, dict]:
        joints, obstacles, change, reward, term, trunc, context, steps, goal, sphere, obstacle = batch
        obs = {"joints": joints[0], "obstacles": obstacles[0]}
        if self._change:
            obs["change"] = change[0]
        info = {
            "context": int(context[0]),
            "steps": int(steps[0]),
            "goal": int(goal[0]),
            "sphere": int(sphere[0]),
            "obstacle": int(obstacle[0]),
        }
        return obs, (float(reward[0]), bool(term[0]), bool(trunc[0])), info

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        contexts, goals = _reset_options(options, 1, self._worlds.goal_of_image, ENV_ID)
        if seed is not None:
            seed = _check_seed(seed)
        super().reset(seed=seed)
        if seed is not None:
            self._worlds.seed(0, seed)
        elif not self._worlds.seeded(0):
            self._worlds.seed(0, int(self.np_random.integers(0, 2**63)))
        obs, _, info = self._split(self._worlds.reset(None, contexts, goals))
        if self._window is not None:
            self._window.show(self._worlds.render(0))
        return obs, info

    def step(self, action):
        a = np.asarray(action, dtype=np.float32)
        if a.shape != (4,):
            raise ValueError(f"action of shape {a.shape}: give 4 numbers in [-1, 1] (one per joint)")
        obs, (reward, terminated, truncated), info = self._split(self._worlds.step(a.reshape(1, 4)))
        if self._window is not None:
            self._window.show(self._worlds.render(0))
        return obs, reward, terminated, truncated, info

    def render(self):
        if self.render_mode == "rgb_array":
            return self._worlds.render(0)
        return None

    @property
    def goal_images(self) -> np.ndarray:
        """Every sphere's change image (left, centre, right), packed as the observation's: uint8 (3, 60, 10)."""
        return self._worlds.goal_images

    def close(self):
        if self._window is not None:
            self._window.close()

    def get_state(self) -> bytes:
        """The episode's whole state (the world, its step count, the contexts stream), as bytes."""
        return self._worlds.get_state()

    def set_state(self, state: bytes) -> None:
        """Go back to what ``get_state()`` returned: the steps after it are the same, bit for bit."""
        if not isinstance(state, (bytes, bytearray)):
            raise TypeError(f"state of type {type(state).__name__}: give the bytes get_state() returned")
        self._worlds.set_state(bytes(state))

    def __getstate__(self):
        d = self.__dict__.copy()
        d["_window"] = None  # a window does not travel; the copy renders to none
        return d


class ReachVectorEnv(VectorEnv):
    """``num_envs`` copies of ``cgrail/Reach-v0`` stepped in Rust in one call (GIL released).

    ``gym.make_vec("cgrail/Reach-v0", num_envs=N, goal=..., ...)`` builds it
    (its default ``vectorization_mode`` is ``"vector_entry_point"``), with
    the parameters of ``ReachEnv`` and:

    - ``autoreset_mode``: Gymnasium's ``AutoresetMode`` (or its value, e.g.
      ``"SameStep"``). ``NEXT_STEP`` (the default, as ``SyncVectorEnv``):
      the step after an env's episode ends starts its next one (its action
      ignored, reward 0, both flags false). ``SAME_STEP``: the step that ends
      an episode returns the next episode's first observation, the last one
      in ``info["final_obs"]`` and its info in ``info["final_info"]``.
      ``DISABLED``: ended envs wait for
      ``reset(options={"reset_mask": mask})``. Gymnasium passes a vector
      entry point its arguments only as keywords, so give
      ``autoreset_mode=...`` itself, not
      ``vector_kwargs={...}`` (which Gymnasium refuses here).
    - ``threads``: the threads that step the worlds: ``1`` (the default),
      ``K`` (each stepping at least 64 worlds), or ``None``: a core per
      1,024 worlds, at most every core. The results are the same bytes on
      any number of threads. More threads pay only where cores are free:
      on a machine whose cores other jobs keep busy a second thread finds
      none and slows the step (docs/performance.md has the figures).
    - ``max_episode_steps`` (Gymnasium passes the registration's 800): the
      step that reaches it reports ``truncated=True``, as ``TimeLimit``
      does on the single env.

    ``reset(seed=s)`` seeds env ``i`` with ``s + i`` (or give a list of
    seeds); ``options={"reset_mask": mask}`` resets only where the mask is
    true. ``"goal"`` and ``"context"`` take one value for every env (as
    ``SyncVectorEnv`` passes its options to each) or a sequence of one per
    env (a (N, 60, 10) array: a change image per env). Infos: ``context``,
    ``steps``, ``goal``, ``sphere``, ``obstacle`` as int64 arrays, each with
    its ``_key`` mask. ``render()`` is one uint8 array
    (N, 60, 80, 3) of every env's camera image (iterating it gives the
    frames, as ``SyncVectorEnv``'s tuple does).

    ``make_vec(..., wrappers=[...])`` (wrappers of each single env) needs
    ``vectorization_mode="sync"`` or ``"async"``, which build N ``ReachEnv``;
    on this env use Gymnasium's vector wrappers
    (``gymnasium.wrappers.vector``), e.g. ``NormalizeObservation`` after
    ``FlattenObservation``.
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
        autoreset_mode: Union[AutoresetMode, str] = AutoresetMode.NEXT_STEP,
        threads: Optional[int] = 1,
        max_episode_steps: Optional[int] = None,
    ):
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs={num_envs!r}: give a positive int")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode={render_mode!r}: give None or \"rgb_array\"")
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            names = ", ".join(f"AutoresetMode.{m.name}" for m in AutoresetMode)
            raise ValueError(f"autoreset_mode={autoreset_mode!r}: give one of {names}") from None
        if max_episode_steps is not None and (
            isinstance(max_episode_steps, bool)
            or not isinstance(max_episode_steps, (int, np.integer))
            or max_episode_steps < 1
        ):
            raise ValueError(f"max_episode_steps={max_episode_steps!r}: give a positive int or None")
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self.autoreset_mode = mode
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self._worlds = _worlds(
            self.num_envs, goal, arm, context, config, change_map, timeout_truncates, threads,
            None if max_episode_steps is None else int(max_episode_steps),
        )
        self._change = bool(change_map)
        self.single_observation_space = _observation_space(self._worlds, self._change)
        self.single_action_space = spaces.Box(-1.0, 1.0, (4,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.max_delta = np.array(self._worlds.max_delta)
        self.max_steps = self._worlds.max_steps

    def _split(self, batch, mask: Optional[np.ndarray] = None):
        """Observations, rewards, flags and infos (for a partial reset, infos only where ``mask``)."""
        joints, obstacles, change, reward, term, trunc, context, steps, goal, sphere, obstacle = batch
        obs = {"joints": joints, "obstacles": obstacles}
        if self._change:
            obs["change"] = change
        info = {}
        every = np.ones(self.num_envs, dtype=bool) if mask is None else None  # one fresh mask for every key
        for key, value in zip(_INFO_KEYS, (context, steps, goal, sphere, obstacle)):
            if mask is None:
                info[key], info["_" + key] = value, every
            else:
                info[key], info["_" + key] = np.where(mask, value, 0), mask.copy()
        return obs, reward, term, trunc, info

    def reset(self, *, seed=None, options: Optional[dict] = None):
        n = self.num_envs
        contexts, goals = _reset_options(options, n, self._worlds.goal_of_image, ENV_ID, ("reset_mask",))
        mask = None
        if options and "reset_mask" in options:
            mask = np.asarray(options["reset_mask"])
            if mask.dtype != np.bool_ or mask.shape != (n,) or not mask.any():
                raise ValueError(f"options['reset_mask']: give a bool array of shape ({n},) with a True")
        seeds: list = []
        if seed is None:
            seeds = [None] * n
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
        obs, _, _, _, info = self._split(self._worlds.reset(None if mask is None else mask.tolist(), contexts, goals), mask)
        return obs, info

    def step(self, actions):
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            return self._split(self._worlds.step(actions, autoreset=True))
        obs, reward, term, trunc, info = self._split(self._worlds.step(actions, autoreset=False))
        done = term | trunc
        if self.autoreset_mode == AutoresetMode.DISABLED or not done.any():
            return obs, reward, term, trunc, info
        # Same-step autoreset, as SyncVectorEnv: the ended envs' last
        # observation and info go to final_obs / final_info, and they start
        # their next episode now.
        final_obs = np.full(self.num_envs, None, dtype=object)
        final_info = {}
        for i in np.flatnonzero(done):
            final_obs[i] = {k: v[i] for k, v in obs.items()}
        for key in _INFO_KEYS:
            final_info[key], final_info["_" + key] = np.where(done, info[key], 0), done.copy()
        new_obs, _, _, _, new_info = self._split(self._worlds.reset(done.tolist()), done)
        for k in obs:
            obs[k] = np.where(done.reshape((-1,) + (1,) * (obs[k].ndim - 1)), new_obs[k], obs[k])
        for key in _INFO_KEYS:
            info[key] = np.where(done, new_info[key], info[key])
        info["final_obs"], info["_final_obs"] = final_obs, done.copy()
        info["final_info"], info["_final_info"] = final_info, done.copy()
        return obs, reward, term, trunc, info

    def render(self):
        if self.render_mode == "rgb_array":
            return self._worlds.render_all()
        return None

    @property
    def threads(self) -> int:
        """The threads that step the worlds."""
        return self._worlds.threads

    @property
    def goal_images(self) -> np.ndarray:
        """Every sphere's change image (left, centre, right), packed as the observation's: uint8 (3, 60, 10)."""
        return self._worlds.goal_images

    def get_state(self) -> bytes:
        """Every env's state (worlds, step counts, contexts streams), as bytes."""
        return self._worlds.get_state()

    def set_state(self, state: bytes) -> None:
        """Go back to what ``get_state()`` returned."""
        if not isinstance(state, (bytes, bytearray)):
            raise TypeError(f"state of type {type(state).__name__}: give the bytes get_state() returned")
        self._worlds.set_state(bytes(state))


def register() -> None:
    """Register ``cgrail/Reach-v0`` with Gymnasium (``import cgrail`` does it)."""
    if ENV_ID not in gym.registry:
        gym.register(
            id=ENV_ID,
            entry_point="cgrail.envs:ReachEnv",
            vector_entry_point="cgrail.envs:ReachVectorEnv",
            # The default config's world.max_steps: gym.make adds TimeLimit,
            # and spec.max_episode_steps says it (see the module's doc).
            max_episode_steps=800,
        )
