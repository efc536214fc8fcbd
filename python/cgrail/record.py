"""Recording an agent of your own: ``cgrail.RecordTrials`` (and ``RecordVectorTrials``).

>>> import gymnasium as gym, cgrail
>>> with cgrail.RecordTrials(gym.make("cgrail/OpenEnded-v0"), "mine.mcap", system="my-agent") as env:
...     obs, info = env.reset(seed=0)
...     ...                                  # your agent, as with any Gymnasium env

Every episode of ``cgrail/OpenEnded-v0`` is written as one trial of a cgrail
recording (format 5, docs/agents.md): its context (and whether it was drawn
from the seed's stream or fixed by ``options={"context": ...}``), the goal it
declared, every step's commands to the bit, how it ended, its reward, the
chained world-state digest, and, if you give them, your agent's own fields
(``env.set_fields(b"...")``, at most 4096 bytes per trial). Then every cgrail
command reads it: ``cgrail replay mine.mcap`` re-simulates the world from the
recorded commands and verifies every trial; ``summarize``, ``diff`` and
``export`` give the tables and plots they give for C-GRAIL, the paper's
performance metric per declared goal.

The recording starts at the first ``reset`` with a seed (trial 0 of that
seed's contexts, as ``cgrail record --seed`` numbers them; a reset without
one before it is an error) and holds that one seed's run: a reset with
another seed is an error until the recording is closed. An episode reset
before it ended (your agent gave up on it) is a trial too, without an end:
it counts as a failed attempt at its declared goal. ``close()`` (or leaving
the ``with`` block, or the wrapper being garbage collected, or an exception
such as Ctrl-C's ``KeyboardInterrupt`` unwinding past it) writes the episode
under way and closes the file: it is always a closed, valid recording. If
the process is killed outright, the file is cut: every trial before its last
second or so is intact, ``cgrail replay --partial`` verifies them and
``cgrail repair`` closes it.

Each recording is written by a thread of its own when the process may use
more than one core (the file's bytes are what writing it in the stepping
thread would give), so your agent's steps do not wait for the
compression: recording costs about 5% of the single env's step and 9-15%
of the vector env's in runs of 40,000 steps a world (docs/performance.md). A failed write (a full disk) is raised by a
later ``reset`` or by ``close()``.
"""

from __future__ import annotations

import os
from typing import Any, List, Optional, Sequence, Union

import gymnasium as gym

__all__ = ["RecordTrials", "RecordVectorTrials"]


class RecordTrials(gym.Wrapper):
    """Write every episode of a ``cgrail/OpenEnded-v0`` env as one trial of a cgrail recording (see the module doc).

    Parameters: ``env`` (a ``cgrail/OpenEnded-v0`` env, wrapped or not),
    ``path`` (the recording), ``system`` (your agent's name: 1 to 64
    letters, digits, ``-``, ``_``, ``.``; not one of cgrail's own systems),
    ``force`` (overwrite ``path`` if it exists; otherwise that is a
    ``FileExistsError``, raised here, before anything runs). Given the
    vector env (``gym.make_vec("cgrail/OpenEnded-v0", ...)``) it returns a
    ``RecordVectorTrials``: one recording per world.
    """

    def __new__(cls, env: Any, *args: Any, **kwargs: Any) -> Any:
        if type(getattr(env, "unwrapped", env)).__name__ == "OpenEndedVectorEnv":
            return RecordVectorTrials(env, *args, **kwargs)
        return super().__new__(cls)

    def __init__(self, env: gym.Env, path: Union[str, "os.PathLike[str]"], system: str, force: bool = False):
        from .open_ended import OpenEndedEnv

        base = env.unwrapped
        if not isinstance(base, OpenEndedEnv):
            raise TypeError(
                f"RecordTrials records cgrail/OpenEnded-v0 episodes; got {type(base).__name__} "
                "(make the env with gym.make('cgrail/OpenEnded-v0'))"
            )
        if not isinstance(system, str):
            raise TypeError(f"system={system!r}: give your agent's name as a str")
        super().__init__(env)
        self._world = base._world
        self.path = os.fspath(path)
        self.system = system
        self._world.record_to(self.path, system, bool(force))
        self._closed = False
        self._written: Optional[int] = None

    def set_fields(self, fields: Union[bytes, bytearray, memoryview]) -> None:
        """Your agent's own fields for the episode under way (at most 4096 bytes), written with it."""
        if not isinstance(fields, (bytes, bytearray, memoryview)):
            raise TypeError(f"fields of type {type(fields).__name__}: give bytes (e.g. json.dumps(...).encode())")
        self._world.set_fields(bytes(fields))

    @property
    def trials_recorded(self) -> int:
        """Trials written so far (the episode under way is written when the next starts or at close)."""
        if self._written is not None:
            return self._written
        return int(self._world.trials_recorded)

    def close(self) -> None:
        """Write the episode under way and close the recording; then close the env."""
        if not self._closed:
            self._closed = True
            n = self._world.finish_recording()
            self._written = 0 if n is None else int(n)
        super().close()

    def __del__(self) -> None:
        try:
            if not getattr(self, "_closed", True):
                self._closed = True
                self._world.finish_recording()
        except Exception:
            pass


class RecordVectorTrials(gym.vector.VectorWrapper):
    """Record every world of ``cgrail/OpenEnded-v0``'s vector env: one recording per world (see the module doc).

    ``path`` names world ``i``'s file with ``{i}`` (``"runs/mine-{i}.mcap"``);
    world ``i`` runs seed ``seed + i`` (the vector env's seeding), so each
    file is what ``RecordTrials`` of a single env reset with that seed
    would write, trial for trial. ``set_fields`` takes one ``bytes`` (or
    ``None``) per world; ``trials_recorded`` is a list; ``close()`` closes
    every file. ``cgrail.RecordTrials(vector_env, ...)`` makes one.
    """

    def __init__(self, env: Any, path: Union[str, "os.PathLike[str]"], system: str, force: bool = False):
        from .open_ended import OpenEndedVectorEnv

        base = env.unwrapped
        if not isinstance(base, OpenEndedVectorEnv):
            raise TypeError(f"RecordVectorTrials records cgrail/OpenEnded-v0's vector env; got {type(base).__name__}")
        if not isinstance(system, str):
            raise TypeError(f"system={system!r}: give your agent's name as a str")
        pattern = os.fspath(path)
        if "{i}" not in pattern:
            raise ValueError(
                f"path={pattern!r}: a vector env writes one recording per world: give a path with {{i}}, "
                "e.g. 'runs/mine-{i}.mcap' (world i runs seed + i)"
            )
        super().__init__(env)
        self._worlds = base._worlds
        #: Each world's recording, by world.
        self.paths: List[str] = [pattern.replace("{i}", str(i)) for i in range(base.num_envs)]
        self.system = system
        for i, p in enumerate(self.paths):
            self._worlds.record_to(i, p, system, bool(force))
        self._closed = False
        self._written: Optional[List[int]] = None

    def set_fields(self, fields: Sequence[Optional[Union[bytes, bytearray, memoryview]]]) -> None:
        """Your agent's own fields for each world's episode under way (one ``bytes`` or ``None`` per world)."""
        if len(fields) != len(self.paths):
            raise ValueError(f"{len(fields)} fields for {len(self.paths)} worlds: give one bytes (or None) per world")
        for i, f in enumerate(fields):
            if f is None:
                continue
            if not isinstance(f, (bytes, bytearray, memoryview)):
                raise TypeError(f"fields[{i}] of type {type(f).__name__}: give bytes or None")
            self._worlds.set_fields(i, bytes(f))

    @property
    def trials_recorded(self) -> List[int]:
        """Trials written so far, per world."""
        if self._written is not None:
            return list(self._written)
        return [int(self._worlds.trials_recorded(i)) for i in range(len(self.paths))]

    def close(self, **kwargs: Any) -> None:
        """Write every world's episode under way and close every recording; then close the env."""
        if not self._closed:
            self._closed = True
            self._written = [int(n or 0) for n in self._worlds.finish_recordings()]
        super().close(**kwargs)

    def __del__(self) -> None:
        try:
            if not getattr(self, "_closed", True):
                self._closed = True
                self._worlds.finish_recordings()
        except Exception:
            pass
