"""Names from a recording reach the terminal as they are written, never as markup or escape
sequences (issue 26, item 15): ``/[bold red]hidden[/bold red]`` shows its brackets, and an ESC in
a topic, type, encoding, joint, label or file name is shown as ``\\x1b``, not sent to the
terminal. JSON keeps the exact names. Run through the installed console script, as a user
would, with its output piped (so rich adds no colour: any ESC would be the data's)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from mcap.writer import Writer

from proprio_logs.cli._common import printable, safe_text
from proprio_logs.writers import RecordingWriter

ESC = "\x1b"
HIDDEN = "/[bold red]hidden[/bold red]"
TITLE = f"/x{ESC}]0;TITLE\a"
JOINTS = ["[red]j1[/red]", f"j2{ESC}[31m", "j3\u202eevil"]
LABEL = f"[blink]activity[/blink]{ESC}[5m :cat:"
TYPE = f"pkg/[italic]Odd[/italic]{ESC}[2J"
ENCODING = f"enc{ESC}[8m"
T0 = 1_700_000_000_000_000_000
CLI = Path(sys.executable).parent / "proprio-logs"


@pytest.fixture(scope="module")
def recordings(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    folder = tmp_path_factory.mktemp("names")
    ros = folder / f"[bold]run{ESC}[2J.mcap"
    with RecordingWriter(ros, format="mcap-ros2") as w:
        for i in range(5):
            t = T0 + i * 100_000_000
            w.write(HIDDEN, "sensor_msgs/msg/JointState", t, {"name": JOINTS, "position": [0.0, 1.0, 2.0]})
            w.write(TITLE, "std_msgs/msg/String", t, {"data": "x"})
            w.write("/activity/commanded", "std_msgs/msg/String", t, {"data": LABEL})
    raw = folder / "types.mcap"
    with raw.open("wb") as f:
        mw = Writer(f)
        mw.start()
        sid = mw.register_schema(name=TYPE, encoding="jsonschema", data=b"{}")
        cid = mw.register_channel(topic="/odd", message_encoding=ENCODING, schema_id=sid)
        for i in range(3):
            mw.add_message(cid, log_time=T0 + i, publish_time=T0 + i, data=b"{}")
        mw.finish()
    return [ros, raw]


def _run(*args: str) -> subprocess.CompletedProcess[bytes]:
    if not CLI.exists():
        pytest.skip(f"the console script is not installed at {CLI}")
    env = {k: v for k, v in os.environ.items() if k not in ("FORCE_COLOR", "CLICOLOR_FORCE", "TTY_COMPATIBLE")}
    env["COLUMNS"] = "200"
    return subprocess.run([str(CLI), *args], capture_output=True, env=env, timeout=300, check=False)


def test_info_shows_names_literally_and_sends_no_escape(recordings: list[Path]) -> None:
    r = _run("info", *map(str, recordings))
    assert r.returncode == 0, r.stderr.decode()
    assert ESC.encode() not in r.stdout and ESC.encode() not in r.stderr
    text = r.stdout.decode()
    assert HIDDEN in text  # its brackets, not a bold red "/hidden"
    assert "/x\\x1b]0;TITLE\\x07" in text
    assert "[red]j1[/red], j2\\x1b[31m, j3\\u202eevil" in text and "\u202e" not in text
    assert "[blink]activity[/blink]\\x1b[5m :cat:" in text  # no markup, no escape, no emoji
    assert "pkg/[italic]Odd[/italic]\\x1b[2J" in text and "enc\\x1b[8m" in text
    assert "[bold]run\\x1b[2J.mcap" in text
    assert "uses message encoding 'enc\\x1b[8m'" in " ".join(r.stderr.decode().split())


def test_json_keeps_the_exact_names(recordings: list[Path]) -> None:
    r = _run("info", "--json", *map(str, recordings))
    assert r.returncode == 0, r.stderr.decode()
    assert ESC.encode() not in r.stdout  # JSON escapes it as \u001b
    ros, raw = json.loads(r.stdout)
    assert ros["path"] == str(recordings[0])
    topics = {t["topic"]: t for t in ros["topics"]}
    assert HIDDEN in topics and TITLE in topics and topics[HIDDEN]["joints"] == JOINTS
    assert list(ros["annotations"]) == [LABEL]
    assert [(t["type"], t["encoding"]) for t in raw["topics"]] == [(TYPE, ENCODING)]


def test_errors_name_the_file_literally(recordings: list[Path], tmp_path: Path) -> None:
    """No profile matches: the one-line error quotes the file and its topics."""
    for args in (["label", str(recordings[0]), "-o", str(tmp_path / "x.csv")], ["fuse", str(recordings[0])]):
        r = _run(*args)
        assert r.returncode == 2
        err = r.stderr.decode()
        assert ESC.encode() not in r.stderr and len(err.strip().splitlines()) == 1, err
        assert "[bold]run\\x1b[2J.mcap" in err and HIDDEN in err


def test_safe_text_escapes_markup_and_every_control_character() -> None:
    assert printable("plain /joint_states é 日本") == "plain /joint_states é 日本"
    controls = "".join(map(chr, [*range(0x20), 0x7F, *range(0x80, 0xA0), 0x2028, 0x2029, 0x202E, 0x2066]))
    shown = printable(controls)
    assert shown.isprintable() and shown.isascii()
    assert shown.startswith("\\x00\\x01") and "\\x1b" in shown and "\\x9b" in shown and shown.endswith("\\u202e\\u2066")
    assert safe_text(HIDDEN) == "/\\[bold red]hidden\\[/bold red]"
