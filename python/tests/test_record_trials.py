"""cgrail.RecordTrials: an outside agent's episodes recorded, then read, replayed, summarized by cgrail."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import gymnasium as gym
import numpy as np
import pytest

import cgrail


def commands(e: int, k: int) -> np.ndarray:
    """Time-varying commands of episode e at step k (float32, as the env's actions)."""
    t = np.float32(k) * np.float32(0.05) + np.float32(e) * np.float32(0.7)
    phases = np.arange(8, dtype=np.float32)
    a = np.sin(t * (np.float32(1) + np.float32(0.3) * phases) + phases).astype(np.float32)
    return a.reshape(2, 4)


def record(path, episodes=40, seed=3, **kwargs):
    """A scripted agent: goals declared in some episodes, a fixed context in others, one given up on."""
    digests = []
    with cgrail.RecordTrials(gym.make("cgrail/OpenEnded-v0"), path, system="scripted", **kwargs) as env:
        obs, info = env.reset(seed=seed)
        for e in range(episodes):
            if e > 0:
                options = {}
                if e % 3 == 1:
                    options["goal"] = ["left", "centre", "right"][e % 3]
                if e % 5 == 2:
                    options["context"] = (e * 37) % 512
                obs, info = env.reset(options=options)
            env.set_fields(json.dumps({"episode": e}).encode())
            for k in range(env.unwrapped.max_steps):
                if e == 7 and k == 12:
                    break  # given up on: reset before it ended
                obs, reward, terminated, truncated, info = env.step(commands(e, k))
                if terminated or truncated:
                    break
            digests.append(int(info["digest"]))
    return digests


def test_every_episode_is_a_trial_that_replays_bit_for_bit(tmp_path, cli):
    p = tmp_path / "mine.mcap"
    digests = record(p)
    rep = cgrail.replay(p)
    assert rep["status"] == "verified", rep
    assert rep["checked"] == 40
    assert cli("replay", p).returncode == 0
    t = cgrail.read(p)
    assert t.num_rows == 40
    assert t.schema.metadata[b"cgrail.system"] == b"scripted"
    df = t.to_pandas()
    # The world digest after each trial is the env's own.
    assert [int(x, 16) for x in df["state_digest"]] == digests
    # Declared goals by sphere; fixed contexts as given.
    assert df["goal"][1] == 1 and df["goal"][4] == 1 and df["goal"][7] == 1
    assert df["context"][2] == (2 * 37) % 512
    # The same agent records the same bytes.
    q = tmp_path / "again.mcap"
    record(q)
    assert p.read_bytes() == q.read_bytes()


def test_summarize_gives_the_paper_s_metric_beside_a_c_grail_run(tmp_path, cli):
    p = tmp_path / "mine.mcap"
    record(p, episodes=60)
    c = tmp_path / "c-grail.mcap"
    cgrail.run(system="c-grail", seed=0, trials=60, out=c)
    s = json.loads(cli("summarize", "--format", "json", p, c).stdout)
    assert [r["system"] for r in s["runs"]] == ["scripted", "c-grail"]
    assert s["runs"][0]["outside"] is True
    assert len(s["groups"]) == 2


def test_fields_and_an_abandoned_episode_are_in_the_record(tmp_path):
    p = tmp_path / "mine.mcap"
    record(p, episodes=10)
    out = subprocess.run(
        [sys.executable, "-c", "import cgrail,sys; print(cgrail.replay(sys.argv[1])['status'])", str(p)],
        capture_output=True,
        text=True,
        check=True,
    )
    assert out.stdout.strip() == "verified"
    df = cgrail.read(p).to_pandas()
    assert int(df["steps"][7]) == 12
    assert df["outcome"][7] == "abandoned"  # a trial without an end
    assert not bool(df["success"][7])


def test_misuse_is_refused_naming_what_to_do(tmp_path):
    p = tmp_path / "mine.mcap"
    p.write_bytes(b"")
    with pytest.raises(FileExistsError, match="force=True"):
        cgrail.RecordTrials(gym.make("cgrail/OpenEnded-v0"), p, system="mine")
    with pytest.raises(ValueError, match="cgrail.s own"):
        cgrail.RecordTrials(gym.make("cgrail/OpenEnded-v0"), tmp_path / "a.mcap", system="c-grail")
    with pytest.raises(ValueError, match="letters"):
        cgrail.RecordTrials(gym.make("cgrail/OpenEnded-v0"), tmp_path / "a.mcap", system="my agent")
    with pytest.raises(TypeError, match="OpenEnded-v0"):
        cgrail.RecordTrials(gym.make("cgrail/Reach-v0"), tmp_path / "a.mcap", system="mine")
    env = cgrail.RecordTrials(gym.make("cgrail/OpenEnded-v0"), tmp_path / "b.mcap", system="mine")
    env.reset(seed=1)
    with pytest.raises(RuntimeError, match="another seed"):
        env.reset(seed=2)
    with pytest.raises(ValueError, match="4096"):
        env.set_fields(b"x" * 5000)
    env.step(np.zeros((2, 4), np.float32))
    assert env.trials_recorded == 0  # the episode under way is written at close
    env.close()
    assert env.trials_recorded == 1
    assert cgrail.replay(tmp_path / "b.mcap")["status"] == "verified"


SCRIPT = textwrap.dedent(
    """
    import sys, gymnasium as gym, numpy as np, cgrail
    env = cgrail.RecordTrials(gym.make("cgrail/OpenEnded-v0"), sys.argv[1], system="looper")
    if sys.argv[2] == "with":
        env = env.__enter__()
    env.reset(seed=0)
    print("started", flush=True)
    rng = np.random.default_rng(0)
    while True:  # until Ctrl-C
        obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, (2, 4)).astype(np.float32))
        if term or trunc:
            env.reset()
    """
)


@pytest.mark.parametrize("how", ["with", "bare"])
def test_ctrl_c_leaves_a_closed_valid_file(tmp_path, cli, how):
    p = tmp_path / "looper.mcap"
    script = tmp_path / "looper.py"
    script.write_text(SCRIPT)
    proc = subprocess.Popen([sys.executable, str(script), str(p), how], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "started"
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert "KeyboardInterrupt" in err
    doctor = cli("doctor", p, check=False)
    assert doctor.returncode == 0, doctor.stdout + doctor.stderr
    assert "intact" in doctor.stdout.splitlines()[0]
    rep = cgrail.replay(p)
    assert rep["status"] == "verified", rep
    assert rep["checked"] > 10


def test_tables_leave_what_an_outside_agent_does_not_have_null(tmp_path, cli):
    p = tmp_path / "mine.mcap"
    record(p, episodes=10)
    t = cgrail.read(p)
    assert t.schema.metadata[b"cgrail.outside"] == b"true"
    for name in ("prior", "posterior", "delta_c", "goal_value", "new_contexts", "noise_sd", "contexts_total", "experts_total"):
        assert t.column(name).null_count == 10, name
    df = t.to_pandas()
    assert str(df["contexts_total"].dtype) == "UInt32"
    assert df["outcome"][7] == "abandoned"
    assert df["outcome"][0] != "abandoned"
    # The CSV says the same (an empty cell is a null).
    csv = cli("export", "--format", "csv", "-o", "-", p).stdout.splitlines()
    header = csv[0].split(",")
    row7 = dict(zip(header, csv[8].split(",")))
    assert row7["outcome"] == "abandoned" and row7["prior"] == "" and row7["contexts_total"] == ""
    # One table with a C-GRAIL run: its columns keep their values.
    c = tmp_path / "c-grail.mcap"
    cgrail.run(system="c-grail", seed=0, trials=20, out=c)
    both = cgrail.read([p, c]).to_pandas()
    assert both["contexts_total"][both["system"] == "c-grail"].notna().all()
    assert both["contexts_total"][both["system"] == "scripted"].isna().all()


@pytest.mark.parametrize("mode", ["NEXT_STEP", "SAME_STEP"])
def test_a_vector_env_records_one_file_per_world_as_single_envs_would(tmp_path, mode):
    from gymnasium.vector import AutoresetMode

    n, steps = 3, 2500
    rng = np.random.default_rng(1)
    actions = rng.uniform(-1, 1, (steps, n, 2, 4)).astype(np.float32)
    vec = gym.make_vec("cgrail/OpenEnded-v0", num_envs=n, goal="right", autoreset_mode=AutoresetMode[mode])
    rec = cgrail.RecordTrials(vec, tmp_path / "w-{i}.mcap", system="vec")
    assert isinstance(rec, cgrail.RecordVectorTrials)
    obs, info = rec.reset(seed=10)
    # What each world's single env gets: its commands, but not the step
    # that (in next-step mode) only resets it.
    per_world = [[] for _ in range(n)]
    resetting = np.zeros(n, bool)
    for t in range(steps):
        obs, reward, term, trunc, info = rec.step(actions[t])
        for i in range(n):
            if not resetting[i]:
                per_world[i].append(actions[t, i])
        ended = term | trunc
        resetting = ended if mode == "NEXT_STEP" else np.zeros(n, bool)
        if mode == "SAME_STEP":
            for i in np.flatnonzero(ended):
                per_world[i].append(None)  # an episode ends here; the next starts at once
    rec.close()
    assert all(k > 0 for k in rec.trials_recorded)
    for i in range(n):
        path = tmp_path / f"w-{i}.mcap"
        assert cgrail.replay(path)["status"] == "verified"
        # The same world as a single env, seed 10 + i, the same commands.
        single = tmp_path / f"single-{i}.mcap"
        with cgrail.RecordTrials(gym.make("cgrail/OpenEnded-v0"), single, system="vec") as env:
            env.reset(seed=10 + i, options={"goal": "right"})
            for a in per_world[i]:
                if a is None:
                    continue
                _, _, term, trunc, _ = env.step(a)
                if term or trunc:
                    env.reset(options={"goal": "right"})
        a, b = cgrail.read(path).to_pandas(), cgrail.read(single).to_pandas()
        m = min(len(a), len(b))
        assert m >= rec.trials_recorded[i] - 1
        assert list(a["state_digest"][:m]) == list(b["state_digest"][:m])


def test_a_vector_env_s_recordings_are_named_per_world(tmp_path):
    vec = gym.make_vec("cgrail/OpenEnded-v0", num_envs=2)
    with pytest.raises(ValueError, match="{i}"):
        cgrail.RecordTrials(vec, tmp_path / "one.mcap", system="vec")
    rec = cgrail.RecordTrials(vec, tmp_path / "w-{i}.mcap", system="vec")
    rec.reset(seed=0)
    rec.set_fields([b"a", None])
    with pytest.raises(ValueError, match="one bytes"):
        rec.set_fields([b"a"])
    rec.step(np.zeros((2, 2, 4), np.float32))
    rec.close()
    assert rec.trials_recorded == [1, 1]
    df = cgrail.read(tmp_path / "w-1.mcap").to_pandas()
    assert len(df) == 1
