"""Types of the native module ``cgrail._cgrail`` (use it through ``cgrail``)."""

from typing import Any, Callable, List, Optional, Tuple, Union

__version__: str

class Error(Exception):
    """Base class of cgrail's own errors."""

class RecordingError(Error):
    """A file that is not a readable cgrail recording."""

class DamagedRecording(RecordingError):
    """A cut or damaged recording (read it with partial=True to use its intact trials)."""

class ConfigError(Error):
    """A config that cannot be used: a value out of range, a file that does not parse."""

class Table:
    """The trials of a recording, one row per trial.

    Columns: those of ``cgrail export --format csv`` (trial, context, goal,
    sphere, arm, expert, prior, posterior, delta_c, goal_value,
    transfer_teacher, transfer_copied, outcome, object, success, steps,
    new_contexts, rcf_added, discovered_sphere, noise_sd, contexts_total,
    experts_total, perf_left, perf_centre, perf_right, state_digest), then
    goal_contexts (list<uint16>), goal_probabilities (list<float64>),
    expert_probabilities (list<float64>), new_context_list (list<struct<goal,
    context, experts: list<uint32>, initialised_from>>), rcf_added_list
    (list<struct<goal, bits>>), discovered_goals (list<struct<goal,
    sphere>>), transfer_teacher_context (uint16).

    Read it with any Arrow reader: ``pyarrow.table(t)``, ``polars.DataFrame(t)``
    (``cgrail.read`` is ``pyarrow.table`` of it). It holds the recording's
    bytes, not its rows: each reading streams record batches of 16,384
    rows, decoded as the reader asks for them. The schema's metadata names
    the run (``cgrail.system``, ``cgrail.seed``, ...; see ``cgrail.read``).
    """

    @property
    def num_rows(self) -> int: ...
    @property
    def column_names(self) -> List[str]: ...
    @property
    def path(self) -> str:
        """The recording the table was read from."""
    @property
    def warning(self) -> Optional[str]:
        """What a cut, damaged or interrupted recording lacks, or None."""
    def __len__(self) -> int: ...
    def __arrow_c_stream__(self, requested_schema: Optional[object] = None) -> object: ...
    def __arrow_c_schema__(self) -> object: ...

def read(path: str, partial: bool = False) -> Table: ...
def run(
    system: str,
    seed: int,
    trials: int,
    out: Optional[str] = None,
    config_file: Optional[str] = None,
    config_json: Optional[str] = None,
    force: bool = False,
    checkpoint_every: Optional[int] = None,
    checkpoint_budget_mb: Optional[int] = None,
    progress: Optional[Callable[[int, int], Any]] = None,
) -> Tuple[str, int, int, bool]: ...
def summarize(paths: List[str], every: Optional[int] = None) -> Tuple[str, List[str]]: ...
def cli(argv: List[str]) -> int:
    """The ``cgrail`` command line in this process; returns its exit code."""
def replay(path: str, start: Optional[int] = None, stop: Optional[int] = None, partial: bool = False) -> Tuple[str, Optional[str]]: ...
def diff(a: str, b: str) -> Tuple[str, List[str]]: ...
def eval(
    path: str,
    at: Optional[int] = None,
    checkpoints: bool = False,
    episodes: Optional[int] = None,
    noise: str = "agent",
    partial: bool = False,
    threads: int = 0,
) -> Tuple[str, Optional[str]]: ...

class Worlds:
    """``n`` worlds of one reaching task (``cgrail/Reach-v0``), stepped together in Rust.

    Use it through ``cgrail.envs`` (``gym.make("cgrail/Reach-v0")``). ``reset``
    and ``step`` return ``(joints (n, 4) float64, obstacles (n, 9) int8,
    change (n, 60, 10) uint8 (packed) or None, reward (n,) float64,
    terminated (n,) bool, truncated (n,) bool, context, steps, goal, sphere,
    obstacle (n,) int64)``.
    """

    def __init__(
        self,
        n: int,
        goal: Union[str, int, None] = None,
        arm: str = "left",
        context: Union[int, str, None] = None,
        config_file: Optional[str] = None,
        config_json: Optional[str] = None,
        change_map: bool = False,
        timeout_truncates: bool = False,
        threads: Optional[int] = 1,
        time_limit: Optional[int] = None,
        config_toml: Optional[str] = None,
    ) -> None: ...
    def __len__(self) -> int: ...
    @property
    def threads(self) -> int: ...
    def get_state(self) -> bytes: ...
    def set_state(self, state: bytes) -> None: ...
    @property
    def max_steps(self) -> int: ...
    @property
    def max_delta(self) -> List[float]: ...
    @property
    def joint_limits(self) -> Tuple[List[float], List[float]]: ...
    @property
    def context(self) -> Optional[int]: ...
    @property
    def goal(self) -> int: ...
    @property
    def goal_images(self) -> Any: ...
    def goal_of_image(self, packed: bytes) -> int: ...
    def seeded(self, i: int) -> bool: ...
    def seed(self, i: int, seed: int) -> None: ...
    def reset(
        self, mask: Optional[List[bool]] = None, contexts: Optional[List[int]] = None, goals: Optional[List[int]] = None
    ) -> Tuple[Any, ...]: ...
    def step(self, actions: Any, autoreset: bool = False) -> Tuple[Any, ...]: ...
    def render(self, i: int) -> Any: ...
    def render_all(self) -> Any: ...

class OpenWorld:
    """One open-ended world (``cgrail::open::OpenEnded``), under ``cgrail/OpenEnded-v0``."""

    def __init__(self, config_file: Optional[str] = None, config_json: Optional[str] = None) -> None: ...
    @property
    def max_steps(self) -> int: ...
    @property
    def max_delta(self) -> List[float]: ...
    @property
    def joint_limits(self) -> Tuple[List[float], List[float]]: ...
    @property
    def goal_images(self) -> Any: ...
    def goal_of_image(self, packed: bytes) -> int: ...
    def seeded(self) -> bool: ...
    def seed(self, seed: int) -> None: ...
    def reset(self, context: Optional[int] = None, goal: Optional[int] = None) -> Tuple[Any, int, Any, int]: ...
    def step(self, commands: Any) -> Tuple[Any, ...]: ...
    def record_to(self, path: str, system: str, force: bool = False) -> None: ...
    def set_fields(self, fields: bytes) -> None: ...
    @property
    def trials_recorded(self) -> int: ...
    def finish_recording(self) -> Optional[int]: ...

def open_reference(
    seed: int, episodes: int, config_file: Optional[str] = None, config_json: Optional[str] = None
) -> List[Tuple[int, int, float, int, int, int, int]]: ...

def evaluate_policy(
    policy: Any,
    episodes: int,
    batch: int,
    trials: int,
    name: str,
    config_file: Optional[str] = None,
    config_json: Optional[str] = None,
) -> str: ...

class OpenWorlds:
    """``n`` open-ended worlds stepped together, under ``cgrail/OpenEnded-v0``'s vector env."""

    def __init__(
        self,
        n: int,
        config_file: Optional[str] = None,
        config_json: Optional[str] = None,
        goal: Union[str, int, None] = None,
        change_map: bool = False,
        timeout_truncates: bool = False,
        threads: Optional[int] = 1,
        time_limit: Optional[int] = None,
    ) -> None: ...
    def record_to(self, i: int, path: str, system: str, force: bool = False) -> None: ...
    def set_fields(self, i: int, fields: bytes) -> None: ...
    def trials_recorded(self, i: int) -> int: ...
    def finish_recording(self, i: int) -> Optional[int]: ...
    def finish_recordings(self) -> List[Optional[int]]: ...
    def __len__(self) -> int: ...
    @property
    def threads(self) -> int: ...
    @property
    def max_steps(self) -> int: ...
    @property
    def goal_images(self) -> Any: ...
    def goal_of_image(self, packed: bytes) -> int: ...
    def seeded(self, i: int) -> bool: ...
    def seed(self, i: int, seed: int) -> None: ...
    def reset(
        self, mask: Optional[List[bool]] = None, contexts: Optional[List[int]] = None, goals: Optional[List[int]] = None
    ) -> Tuple[Any, ...]: ...
    def step(self, commands: Any, autoreset: bool = False) -> Tuple[Any, ...]: ...
