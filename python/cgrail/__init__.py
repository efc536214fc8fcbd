"""cgrail from Python: read recordings as Arrow tables, run and summarise experiments.

>>> import cgrail, polars as pl
>>> path = cgrail.run(system="c-grail", seed=0, trials=2000, out="runs/c-grail-0.mcap")
>>> df = pl.from_arrow(cgrail.read(path))         # one row per trial
>>> cgrail.summarize([path])["format"]
'cgrail-summary/2'

Every call is the library behind the ``cgrail`` command line: ``run`` writes
the bytes ``cgrail record`` writes, ``read`` gives the rows of
``cgrail export --format csv`` (and the list fields the CSV flattens) as a
``pyarrow.Table``, and ``summarize``, ``replay``, ``diff`` and ``eval`` the
documents of those commands' ``--format json``. ``pip install`` also puts
the ``cgrail`` command itself on PATH (the same program as
``cargo install``'s).

With Gymnasium installed, ``import cgrail`` also registers the world as the
environment ``cgrail/Reach-v0`` (``cgrail.envs``):
``gym.make("cgrail/Reach-v0", goal="left", arm="left")``, and
``gym.make_vec("cgrail/Reach-v0", num_envs=N)`` for N worlds stepped in
Rust in one call; and the open-ended experiment for an agent of your own
as ``cgrail/OpenEnded-v0`` (``cgrail.open_ended``): both arms, no reward
unless an episode declares its goal (``env.reset(options={"goal":
"left"})``). ``evaluate`` scores a policy of your own as ``cgrail eval``
scores a recorded agent.
"""

from __future__ import annotations

import json
import os
import sys
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Iterable, Mapping, Optional, Union

if TYPE_CHECKING:
    import pyarrow

from . import _cgrail
from ._cgrail import (
    ConfigError,
    DamagedRecording,
    Error,
    RecordingError,
    Table,
)

__version__: str = _cgrail.__version__

__all__ = [
    "ConfigError",
    "DamagedRecording",
    "Error",
    "RecordingError",
    "SYSTEMS",
    "Table",
    "diff",
    "eval",
    "evaluate",
    "read",
    "replay",
    "run",
    "stream",
    "summarize",
]

#: The four systems of the paper (Section IV-B), as ``run(system=...)`` names them.
SYSTEMS = ("bandit", "c-transfer", "smart-c-bandit", "c-grail")

PathLike = Union[str, "os.PathLike[str]"]


class RecordingWarning(UserWarning):
    """A recording read or summarised is cut, damaged or unfinished."""


__all__.append("RecordingWarning")


_MAX_U64 = 2**64 - 1


def _count(name: str, value: Any, *, low: int = 0, high: int = _MAX_U64, none: bool = False) -> Optional[int]:
    """``value`` as an int in ``low..=high``; a TypeError or ValueError naming ``name`` otherwise."""
    if value is None and none:
        return None
    if isinstance(value, bool) or not hasattr(value, "__index__"):
        raise TypeError(f"{name}={value!r}: give an int from {low} to {high}" + (" or None" if none else ""))
    v = value.__index__()
    if not low <= v <= high:
        raise ValueError(f"{name}={v}: give an int from {low} to {high}" + (" or None" if none else ""))
    return v


def _int(name: str, value: Any, *, low: int = 0, high: int = _MAX_U64) -> int:
    """``_count`` of an argument that cannot be None."""
    v = _count(name, value, low=low, high=high)
    assert v is not None
    return v


def stream(path: PathLike, partial: bool = False) -> Table:
    """The trials of one recording as a ``cgrail.Table``: an Arrow stream, not yet read.

    For Arrow readers other than pyarrow (``polars.DataFrame(t)``, DuckDB,
    ...): the table holds the file's bytes and streams its rows in record
    batches as the reader asks, through the Arrow PyCapsule interface. Its
    columns, schema metadata and errors are those of ``read``.
    """
    table = _cgrail.read(os.fspath(path), partial)
    if table.warning is not None:
        warnings.warn(table.warning, RecordingWarning, stacklevel=2)
    return table


#: The columns ``read`` puts first when it reads several recordings: the run each row comes from.
RUN_COLUMNS = ("path", "system", "seed", "config_fingerprint")

# Nullable integer and boolean columns, as pandas' own nullable dtypes:
# `table.to_pandas()` then keeps them integers with <NA>, not float64 with NaN.
_PANDAS_NULLABLE = {
    "goal": "UInt8",
    "sphere": "UInt8",
    "expert": "UInt32",
    "transfer_teacher": "UInt32",
    "transfer_copied": "boolean",
    "object": "UInt8",
    "discovered_sphere": "UInt8",
    "transfer_teacher_context": "UInt16",
}


# The integer columns an outside agent's trials do not have (null there).
_OUTSIDE_NULLABLE = {"new_contexts": "UInt32", "contexts_total": "UInt32", "experts_total": "UInt32"}


def _pandas_metadata(names, outside: bool = False) -> bytes:
    nullable = {**_PANDAS_NULLABLE, **(_OUTSIDE_NULLABLE if outside else {})}
    columns = [
        {"name": n, "field_name": n, "pandas_type": nullable[n].lower(), "numpy_type": nullable[n], "metadata": None}
        for n in names
        if n in nullable
    ]
    return json.dumps({"index_columns": [], "column_indexes": [], "columns": columns, "creator": {"library": "cgrail"}}).encode()


def _with_pandas(table, outside: bool = False):
    meta = dict(table.schema.metadata or {})
    outside = outside or meta.get(b"cgrail.outside") == b"true"
    meta[b"pandas"] = _pandas_metadata(table.column_names, outside)
    return table.replace_schema_metadata(meta)


def _run_meta(table) -> dict:
    return {k.decode()[len("cgrail."):]: v.decode() for k, v in (table.schema.metadata or {}).items() if k.startswith(b"cgrail.")}


def read(path: Union[PathLike, Iterable[PathLike]], partial: bool = False) -> "pyarrow.Table":
    """The trials of a recording, one row per trial, as a ``pyarrow.Table``.

    The columns are those of ``cgrail export --format csv`` (same names, same
    values; an empty CSV cell is a null), then the list fields: see
    ``Table``. Every Arrow reader takes it: ``polars.from_arrow(t)`` (or
    ``pl.DataFrame(t)``), ``t.to_pandas()`` (the nullable integer columns
    come as pandas' ``UInt8``/``UInt32``/``boolean`` with ``<NA>``; or
    ``t.to_pandas(types_mapper=pd.ArrowDtype)`` for Arrow-backed columns),
    DuckDB. ``pd.DataFrame(t)`` is not one of them: pandas' constructor takes
    no Arrow table.

    The schema's metadata says which run it is: ``cgrail.system``,
    ``cgrail.seed``, ``cgrail.trials``, ``cgrail.config_fingerprint``,
    ``cgrail.config`` (the TOML), ``cgrail.version`` (that recorded it),
    ``cgrail.format_version``, ``cgrail.path`` and, for a cut or damaged file,
    ``cgrail.warning`` (bytes keys and values, as Arrow keeps them). An
    outside agent's recording (``cgrail.RecordTrials``) adds
    ``cgrail.outside`` (``true``); the columns of what C-GRAIL's agent
    decides (``prior``, ``posterior``, ``delta_c``, ``goal_value``,
    ``new_contexts``, ``noise_sd``, ``contexts_total``, ``experts_total``)
    are null there, and an episode reset before it ended has the outcome
    ``abandoned``.

    Several recordings (a list, or a folder: its ``*.mcap`` by name) give one
    table whose first columns say each row's run (``RUN_COLUMNS``: ``path``,
    ``system``, ``seed``, ``config_fingerprint``), and whose metadata key
    ``cgrail.runs`` is the JSON list of every run's metadata.

    The whole file is checked now. A cut or damaged file raises
    ``DamagedRecording`` (the message is the CLI's, naming what is lost)
    unless ``partial=True``, which reads its intact trials and warns. A
    missing file raises ``FileNotFoundError``, a file that is not a
    recording ``RecordingError``. For an Arrow stream without pyarrow, see
    ``stream``.
    """
    import pyarrow as pa

    if isinstance(path, (str, os.PathLike)) and not Path(path).is_dir():
        return _with_pandas(pa.table(stream(path, partial)))
    paths = _expand(path)
    if not paths:
        raise ValueError("read([]): give at least one recording")
    tables = []
    runs = []
    for p in paths:
        t = pa.table(_cgrail.read(p, partial))
        meta = _run_meta(t)
        if "warning" in meta:
            warnings.warn(meta["warning"], RecordingWarning, stacklevel=2)
        runs.append(meta)
        n = t.num_rows
        columns = {
            "path": pa.array([meta["path"]] * n, pa.string()),
            "system": pa.array([meta["system"]] * n, pa.string()),
            "seed": pa.array([int(meta["seed"])] * n, pa.uint64()),
            "config_fingerprint": pa.array([meta["config_fingerprint"]] * n, pa.string()),
        }
        for i, name in enumerate(RUN_COLUMNS):
            t = t.add_column(i, pa.field(name, columns[name].type, nullable=False), columns[name])
        tables.append(t.replace_schema_metadata(None))
    # An outside agent's table has nullable columns where cgrail's own has
    # none: the combined table takes the nullable field.
    fields = [pa.field(f.name, f.type, any(t.schema.field(f.name).nullable for t in tables)) for f in tables[0].schema]
    table = pa.concat_tables([t.cast(pa.schema(fields)) for t in tables])
    shared = {k: v for k, v in runs[0].items() if all(r.get(k) == v for r in runs)}
    meta = {f"cgrail.{k}".encode(): v.encode() for k, v in shared.items() if k not in ("path", "warning")}
    meta[b"cgrail.runs"] = json.dumps(runs).encode()
    return _with_pandas(table.replace_schema_metadata(meta), any(r.get("outside") == "true" for r in runs))


def _interactive() -> bool:
    """A terminal on stderr, or a notebook (an IPython kernel)."""
    if "ipykernel" in sys.modules:
        return True
    return sys.stderr is not None and hasattr(sys.stderr, "isatty") and sys.stderr.isatty()


def _progress(progress: Union[bool, None, Callable[[int, int], Any]]):
    """The callback for ``run(progress=...)`` and a function that closes it."""
    if callable(progress):
        return progress, lambda: None
    if progress is None:
        progress = _interactive()
    if not progress:
        return None, lambda: None
    try:
        from tqdm.auto import tqdm  # notebook widgets where available
    except ImportError:
        state = {"last": -1}

        def plain(done: int, total: int) -> None:
            pct = 100 * done // max(total, 1)
            if pct != state["last"]:
                state["last"] = pct
                print(f"\rrecording: {done}/{total} trials ({pct}%)", end="", file=sys.stderr, flush=True)

        return plain, lambda: print(file=sys.stderr) if state["last"] >= 0 else None
    bar = None

    def update(done: int, total: int) -> None:
        nonlocal bar
        if bar is None:
            bar = tqdm(total=total, desc="recording", unit="trials")
        bar.update(done - bar.n)

    return update, lambda: bar.close() if bar is not None else None


def run(
    system: str = "c-grail",
    seed: int = 0,
    trials: int = 50000,
    config: Union[PathLike, Mapping[str, Any], None] = None,
    out: Optional[PathLike] = None,
    *,
    force: bool = False,
    checkpoint_every: Optional[int] = None,
    checkpoint_budget_mb: Optional[int] = None,
    progress: Union[bool, None, Callable[[int, int], Any]] = None,
) -> Path:
    """Run an experiment and record every trial, as ``cgrail record`` does.

    The file at ``out`` (default ``{system}-seed{seed}.mcap``) holds the same
    bytes as
    ``cgrail record --system SYSTEM --seed SEED --trials TRIALS [--config FILE] -o OUT``
    writes. ``config`` is a TOML file (as ``cgrail config`` prints) or a
    mapping of the same tables, e.g. ``{"agent": {"goal_tau": 0.02}}``;
    fields left out keep their defaults.
    ``checkpoint_every`` and ``checkpoint_budget_mb`` are the CLI's
    ``--checkpoint-every`` and ``--checkpoint-budget``: a checkpoint of the
    agent's whole state every that many trials (``0``: none but the
    recording's end), within that many megabytes. ``seed`` is 0 to
    2**64-1, ``trials`` 1 to 10,000,000; a bad value raises ``ValueError``
    or ``TypeError`` naming the argument. A folder of ``out`` that does not
    exist is created, as ``cgrail record -o`` does; an existing ``out`` is
    replaced only with ``force=True``.

    ``progress``: ``None`` shows a bar (tqdm when installed) only on a
    terminal or in a notebook, ``True`` always, ``False`` never; a callable
    gets ``(done, total)`` every 0.1 s.

    The run releases the GIL. Ctrl-C (KeyboardInterrupt) finishes the
    current trial, closes a valid file that ``cgrail record --resume OUT``
    completes, and is then raised. Returns the path of the recording.
    """
    if not isinstance(system, str):
        raise TypeError(f"system={system!r}: give one of {', '.join(SYSTEMS)}")
    seed = _int("seed", seed)
    trials = _int("trials", trials, low=1, high=10_000_000)
    checkpoint_every = _count("checkpoint_every", checkpoint_every, none=True)
    checkpoint_budget_mb = _count("checkpoint_budget_mb", checkpoint_budget_mb, none=True)
    config_file, config_json = _config(config)
    callback, close = _progress(progress)
    try:
        path, _written, _asked, _interrupted = _cgrail.run(
            system,
            seed,
            trials,
            out=None if out is None else os.fspath(out),
            config_file=config_file,
            config_json=config_json,
            force=force,
            checkpoint_every=checkpoint_every,
            checkpoint_budget_mb=checkpoint_budget_mb,
            progress=callback,
        )
    finally:
        close()
    return Path(path)


def _config(config) -> tuple:
    """``(config_file, config_json)`` of ``run(config=...)``."""
    if config is None:
        return None, None
    if isinstance(config, Mapping):
        try:
            return None, json.dumps(config)
        except TypeError as e:
            raise TypeError(f"config: {e}; give a dict of tables of numbers, strings, booleans and lists") from None
    if isinstance(config, (str, os.PathLike)):
        return os.fspath(config), None
    raise TypeError(f"config={config!r}: give None, a TOML file's path, or a dict of its tables")


def _expand(paths: Union[PathLike, Iterable[PathLike]]) -> list:
    """Files as given; a folder stands for its ``*.mcap`` files by name, without Foxglove copies."""
    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    out = []
    for p in paths:
        p = Path(p)
        if p.is_dir():
            found = sorted(
                str(f)
                for f in p.iterdir()
                if f.name.endswith(".mcap") and not f.name.endswith(".foxglove.mcap")
            )
            if not found:
                raise FileNotFoundError(f"{p}: no .mcap recordings in this directory")
            out.extend(found)
        else:
            out.append(str(p))
    return out


def summarize(paths: Union[PathLike, Iterable[PathLike]], every: Optional[int] = None) -> dict:
    """The ``cgrail summarize --format json`` document of the recordings, as a dict.

    ``paths`` is one recording, or several, or folders (every ``*.mcap`` in
    them, by name). ``every`` is the CLI's ``--every``: trials between two
    curve points. Its ``format`` field names the document's version
    (``cgrail-summary/2``). A cut or damaged recording is summarised from
    its intact trials with a ``RecordingWarning``, as the CLI warns.
    """
    text, notes = _cgrail.summarize(_expand(paths), _count("every", every, low=1, none=True))
    for note in notes:
        warnings.warn(note, RecordingWarning, stacklevel=2)
    return json.loads(text)


def evaluate(
    policy: Callable[[dict], Any],
    episodes: int = 10,
    *,
    name: str = "policy",
    trials: int = 0,
    batch: int = 1024,
    config: Union[PathLike, Mapping[str, Any], None] = None,
) -> dict:
    """Evaluate a goal-conditioned policy on the paper's ground truth: the ``cgrail eval --format json`` document.

    Every goal (the three spheres) in every one of the 512 contexts,
    ``episodes`` times, each episode one episode of ``cgrail/OpenEnded-v0``
    with its goal declared and its context fixed. ``policy`` is called with
    a batch of up to ``batch`` running episodes, a dict of numpy arrays:
    ``"joints"`` (B, 2, 4), ``"obstacles"`` (B, 9), ``"lit"`` (B, 3), as the
    env observes them, and ``"goal"``, ``"context"``, ``"steps"`` (B,); it
    returns both arms' commands, (B, 2, 4) in [-1, 1]. Success is touching
    the goal's sphere; a touch of another sphere or an obstacle, or the step
    limit, fails. The document has the format and fields of ``cgrail eval``'s
    (``format``: ``cgrail-eval/1``; ``file`` and ``system`` are ``name``,
    ``evaluations[0].trials`` is ``trials``, what the policy had learned
    from; ``rcf`` is 0 and ``unseen_contexts`` 0: a policy has no
    goal-contexts), so it sits beside a C-GRAIL checkpoint's in one table.
    A policy that returns another shape or a value that is not finite, or
    raises, gets an error naming the goal, context and step. The world
    draws nothing: the document is a function of the policy's answers.
    """
    import numpy as np

    if isinstance(episodes, bool) or not isinstance(episodes, int) or not 1 <= episodes <= 100_000:
        raise ValueError(f"episodes={episodes!r}: give an int in 1..100000 (per goal and context)")
    if isinstance(batch, bool) or not isinstance(batch, int) or batch < 1:
        raise ValueError(f"batch={batch!r}: give a positive int (episodes per call of the policy)")
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 0:
        raise ValueError(f"trials={trials!r}: give a non-negative int (what the policy had learned from)")
    config_file, config_json = _config(config)

    def where(obs: dict) -> str:
        return f"goal {int(obs['goal'][0])}, context {int(obs['context'][0])}, step {int(obs['steps'][0]) + 1}"

    def call(obs: dict):
        try:
            out = policy(obs)
        except Exception as e:
            raise RuntimeError(f"the policy raised at {where(obs)} (the first episode of its batch): {e!r}") from e
        try:
            a = np.asarray(out, dtype=np.float64)
        except (TypeError, ValueError) as e:
            raise ValueError(f"the policy returned {type(out).__name__} at {where(obs)}: give a (B, 2, 4) array ({e})") from None
        n = len(obs["goal"])
        if a.shape != (n, 2, 4):
            raise ValueError(f"the policy returned shape {a.shape} at {where(obs)}: give ({n}, 2, 4), both arms' commands per episode")
        return np.ascontiguousarray(a)

    text = _cgrail.evaluate_policy(call, episodes, batch, trials, str(name), config_file=config_file, config_json=config_json)
    return json.loads(text)


def replay(path: PathLike, start: Optional[int] = None, stop: Optional[int] = None, partial: bool = False) -> dict:
    """Re-execute a recording and check every trial: ``cgrail replay --format json``'s document.

    ``start`` and ``stop`` are ``--from`` and ``--to`` (verify trials
    ``start..stop``, re-executing from the latest checkpoint at or before
    ``start``); ``partial`` is ``--partial``. The document's ``status`` is
    ``"verified"``, ``"partial"``, ``"diverged"`` (with ``divergence``: the
    trial and field) or ``"incomplete"`` (a cut or damaged file; also
    warned as a ``RecordingWarning``), as the CLI's exit codes 0, 0, 1, 2.
    """
    start = _count("start", start, none=True)
    stop = _count("stop", stop, none=True)
    text, note = _cgrail.replay(os.fspath(path), start, stop, bool(partial))
    if note is not None:
        warnings.warn(note, RecordingWarning, stacklevel=2)
    return json.loads(text)


def diff(a: PathLike, b: PathLike) -> dict:
    """Compare two recordings: ``cgrail diff --format json A B``'s document.

    The settings that differ, the first divergent trial and field, and what
    it did to each goal's learning curve. A cut or damaged file is compared
    on its intact trials, with a ``RecordingWarning``.
    """
    text, notes = _cgrail.diff(os.fspath(a), os.fspath(b))
    for note in notes:
        warnings.warn(note, RecordingWarning, stacklevel=2)
    return json.loads(text)


def eval(
    path: PathLike,
    at: Optional[int] = None,
    *,
    checkpoints: bool = False,
    episodes: Optional[int] = None,
    noise: str = "agent",
    partial: bool = False,
    threads: Optional[int] = None,
) -> dict:
    """Evaluate a recorded agent in all 512 contexts: ``cgrail eval --format json``'s document.

    ``at`` (``--at``: after that many trials; default the end), or
    ``checkpoints=True`` (at every checkpoint and the end); ``episodes`` per
    goal and context (default 10); ``noise`` ``"agent"`` or ``"none"``;
    ``partial`` accepts a cut or damaged recording (with a
    ``RecordingWarning``); ``threads`` (default: every core) does not
    change the result. Runs with the GIL released.
    """
    if at is not None and checkpoints:
        raise ValueError("at= and checkpoints=True: give one (the state after `at` trials, or every checkpoint)")
    at = _count("at", at, none=True)
    episodes = _count("episodes", episodes, low=1, high=2**32 - 1, none=True)
    threads = _count("threads", threads, low=1, high=1024, none=True)
    text, note = _cgrail.eval(os.fspath(path), at, bool(checkpoints), episodes, noise, bool(partial), threads or 0)
    if note is not None:
        warnings.warn(note, RecordingWarning, stacklevel=2)
    return json.loads(text)


def _register_envs() -> None:
    """Register ``cgrail/Reach-v0`` and ``cgrail/OpenEnded-v0`` when Gymnasium is installed (it is optional)."""
    try:
        import gymnasium  # noqa: F401
    except ImportError:
        return
    from . import envs, open_ended
    from .record import RecordTrials, RecordVectorTrials

    envs.register()
    open_ended.register()
    globals()["RecordTrials"] = RecordTrials
    globals()["RecordVectorTrials"] = RecordVectorTrials
    __all__.extend(["RecordTrials", "RecordVectorTrials"])


def __getattr__(name: str) -> Any:
    if name in ("RecordTrials", "RecordVectorTrials"):
        raise AttributeError("cgrail.RecordTrials needs Gymnasium: pip install gymnasium")
    raise AttributeError(f"module 'cgrail' has no attribute {name!r}")


_register_envs()
