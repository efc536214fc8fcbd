"""cgrail.run records the bytes `cgrail record` writes; cgrail.summarize is `cgrail summarize --format json`."""

import json

import pytest

import cgrail
from conftest import FIXTURES

TRIALS = 120


def test_run_writes_the_bytes_of_cgrail_record(cli, tmp_path):
    ours = cgrail.run(system="c-grail", seed=3, trials=TRIALS, out=tmp_path / "py.mcap", checkpoint_every=50)
    cli("record", "--system", "c-grail", "--seed", 3, "--trials", TRIALS, "--checkpoint-every", 50, "-o", tmp_path / "cli.mcap")
    assert ours == tmp_path / "py.mcap"
    assert ours.read_bytes() == (tmp_path / "cli.mcap").read_bytes()


def test_run_with_a_config_mapping_equals_the_cli_with_that_toml(cli, tmp_path):
    toml = tmp_path / "cfg.toml"
    toml.write_text("[agent]\ngoal_tau = 0.02\n")
    a = cgrail.run(system="bandit", seed=1, trials=60, config={"agent": {"goal_tau": 0.02}}, out=tmp_path / "a.mcap")
    b = cgrail.run(system="bandit", seed=1, trials=60, config=toml, out=tmp_path / "b.mcap")
    cli("record", "--system", "bandit", "--seed", 1, "--trials", 60, "--config", toml, "-o", tmp_path / "c.mcap")
    assert a.read_bytes() == b.read_bytes() == (tmp_path / "c.mcap").read_bytes()
    default = cgrail.run(system="bandit", seed=1, trials=60, out=tmp_path / "d.mcap")
    assert default.read_bytes() != a.read_bytes()


def test_run_reports_progress_and_reads_back(tmp_path):
    seen = []
    p = cgrail.run(system="smart-c-bandit", seed=0, trials=40, out=tmp_path / "r.mcap", progress=lambda d, t: seen.append((d, t)))
    assert seen and seen[-1] == (40, 40)
    assert cgrail.read(p).num_rows == 40


def test_run_refuses_to_replace_a_file_without_force(tmp_path):
    p = tmp_path / "x.mcap"
    p.write_bytes(b"keep me")
    with pytest.raises(FileExistsError, match="force=True"):
        cgrail.run(trials=5, out=p)
    assert p.read_bytes() == b"keep me"
    cgrail.run(system="bandit", trials=5, out=p, force=True)
    assert cgrail.read(p).num_rows == 5


def test_run_rejects_bad_arguments_with_what_to_do(tmp_path):
    with pytest.raises(ValueError, match="unknown system 'grail'.*c-grail"):
        cgrail.run(system="grail", trials=5, out=tmp_path / "a.mcap")
    with pytest.raises(cgrail.ConfigError, match="agent.goal_tau"):
        cgrail.run(trials=5, config={"agent": {"goal_tau": -1.0}}, out=tmp_path / "b.mcap")
    with pytest.raises(FileNotFoundError, match="nope.toml"):
        cgrail.run(trials=5, config=tmp_path / "nope.toml", out=tmp_path / "c.mcap")
    with pytest.raises(ValueError, match="trials=0"):
        cgrail.run(trials=0, out=tmp_path / "d.mcap")
    assert not any(tmp_path.glob("*.mcap"))


def test_a_callback_error_stops_the_run_and_leaves_a_resumable_file(cli, tmp_path):
    class Stop(Exception):
        pass

    def stop(done, total):
        raise Stop

    out = tmp_path / "stopped.mcap"
    with pytest.raises(Stop):
        cgrail.run(system="bandit", seed=0, trials=100_000, out=out, progress=stop)
    # As after Ctrl-C: a valid file that `record --resume` completes.
    with pytest.warns(cgrail.RecordingWarning, match="interrupted"):
        t = cgrail.read(out)
    assert 0 < t.num_rows < 100_000
    doctor = cli("doctor", out, check=False)
    assert doctor.returncode == 0, doctor.stdout + doctor.stderr


def test_summarize_returns_the_cli_json_document(cli):
    paths = [FIXTURES / "c-grail-seed0.mcap", FIXTURES / "bandit-seed0.mcap"]
    doc = cgrail.summarize(paths)
    assert doc["format"] == "cgrail-summary/2"
    printed = cli("summarize", "--format", "json", *paths).stdout
    assert doc == json.loads(printed)
    assert cgrail.summarize(FIXTURES / "bandit-seed0.mcap", every=50) == json.loads(
        cli("summarize", "--format", "json", "--every", 50, FIXTURES / "bandit-seed0.mcap").stdout
    )


def test_summarize_of_a_folder_is_its_recordings_by_name(cli):
    assert cgrail.summarize(FIXTURES) == json.loads(cli("summarize", "--format", "json", FIXTURES).stdout)


def test_summarize_of_a_missing_file_names_it(tmp_path):
    with pytest.raises(FileNotFoundError, match="gone.mcap"):
        cgrail.summarize([tmp_path / "gone.mcap"])


def test_ctrl_c_closes_a_resumable_file_then_raises_keyboard_interrupt(cli, tmp_path):
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "interrupted.mcap"
    script = (
        "import cgrail, sys\n"
        "try:\n"
        f"    cgrail.run(system='bandit', seed=0, trials=1_000_000, out={str(out)!r}, progress=False)\n"
        "except KeyboardInterrupt:\n"
        "    sys.exit(130)\n"
        "sys.exit(0)\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", script])
    tmp = tmp_path / "interrupted.mcap.tmp"
    deadline = time.monotonic() + 60
    while not (tmp.exists() and tmp.stat().st_size > 20_000):
        assert proc.poll() is None and time.monotonic() < deadline, "the run did not start"
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=60) == 130
    # As `cgrail record` on Ctrl-C: a closed, valid file that --resume completes.
    assert out.exists() and not tmp.exists()
    with pytest.warns(cgrail.RecordingWarning, match="interrupted"):
        t = cgrail.read(out)
    assert 0 < t.num_rows < 1_000_000
    assert cli("doctor", out, check=False).returncode == 0


def test_progress_true_draws_a_bar_on_stderr_and_false_draws_none(tmp_path, capfd):
    cgrail.run(system="bandit", trials=30, out=tmp_path / "a.mcap", progress=True)
    err = capfd.readouterr().err
    assert "30" in err and ("recording" in err)
    cgrail.run(system="bandit", trials=30, out=tmp_path / "b.mcap", progress=False)
    assert capfd.readouterr().err == ""
