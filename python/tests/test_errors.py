"""The library's refusals in Python's words: a parameter as its keyword, a replacement as force=True, the intact trials as partial=True, each kind its exception."""

import shutil

import pytest

import cgrail
from conftest import FIXTURES

REC = FIXTURES / "c-grail-seed0.mcap"


def test_a_parameter_out_of_range_names_its_keyword_not_a_flag():
    with pytest.raises(ValueError) as e:
        cgrail.replay(REC, start=30, stop=20)
    assert str(e.value).startswith("start=30: not before"), e.value
    with pytest.raises(ValueError) as e:
        cgrail.replay(REC, stop=10**6)
    assert str(e.value).startswith("stop=1000000: "), e.value
    with pytest.raises(ValueError) as e:
        cgrail.eval(REC, episodes=200_000)
    assert str(e.value).startswith("episodes=200000: out of range"), e.value
    assert "--" not in str(e.value)


def test_a_damaged_file_that_eval_needs_whole_says_partial_true(tmp_path):
    p = tmp_path / "cut.mcap"
    data = REC.read_bytes()
    p.write_bytes(data[: int(len(data) * 0.6)])
    with pytest.raises(cgrail.DamagedRecording) as e:
        cgrail.eval(p, episodes=1)
    msg = str(e.value)
    assert msg.startswith(f"{p}: truncated") and msg.endswith("pass partial=True to go on with the intact trials alone"), msg
    assert "--partial" not in msg


def test_an_existing_output_says_force_true(tmp_path):
    out = tmp_path / "run.mcap"
    out.write_bytes(b"keep me")
    with pytest.raises(FileExistsError) as e:
        cgrail.run(system="bandit", trials=5, out=out)
    assert "pass force=True" in str(e.value) and "--force" not in str(e.value)
    # A cut recording's temporary file: the same, saying it can be resumed.
    out.rename(tmp_path / "run.mcap.tmp")
    with pytest.raises(FileExistsError) as e:
        cgrail.run(system="bandit", trials=5, out=out)
    assert "a cut recording" in str(e.value) and "force=True" in str(e.value)
    assert (tmp_path / "run.mcap.tmp").read_bytes() == b"keep me"


def test_each_kind_of_file_its_exception(cli, tmp_path):
    notes = tmp_path / "notes.mcap"
    notes.write_text("not a recording")
    with pytest.raises(cgrail.RecordingError) as e:
        cgrail.read(notes)
    assert not isinstance(e.value, cgrail.DamagedRecording), e.value
    # A viewing copy written by `cgrail export` is not a recording either.
    copy = tmp_path / "view.mcap"
    cli("export", REC, "--format", "foxglove", "-o", copy)
    with pytest.raises(cgrail.RecordingError, match="viewing copy") as e:
        cgrail.read(copy)
    assert not isinstance(e.value, cgrail.DamagedRecording), e.value
