"""Bounds at the edge: a profile, a flag or a grid rate out of bounds is one short error naming the
value and the bound, before anything is parsed or allocated (issue 26, items 10, 11, 16)."""

from __future__ import annotations

import copy
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from proprio_logs.errors import FusionError, ProfileError
from proprio_logs.fusion import fuse
from proprio_logs.fusion.grid import anchor_t0, grid_times
from proprio_logs.ingest import open_recording
from proprio_logs.limits import MAX_ITEMS, MAX_PROFILE_CHARS, short_repr, text_problem
from proprio_logs.profiles import load_profile, loads_profile, parse_profile, profile_path
from proprio_logs.profiles.loader import SHIPPED_DIR

ROOT = Path(__file__).parents[2]
CLI = ROOT / ".venv" / "bin" / "proprio-logs"
SAMPLE = ROOT / "sample_logs" / "pepper_interference.mcap"
PEPPER = profile_path("pepper").read_text()


def _with(key: str, value: str) -> str:
    """The shipped Pepper profile's text with the top-level ``key = value`` line replaced."""
    text, n = re.subn(rf"(?m)^{key} = .*$", f"{key} = {value}", PEPPER)
    assert n == 1
    return text


def _error(text: str) -> str:
    with pytest.raises(ProfileError) as e:
        loads_profile(text, source="p.toml")
    msg = str(e.value)
    assert "\n" not in msg and len(msg) < 400, msg
    return msg


@pytest.mark.parametrize(
    ("value", "said"),
    [("100000", "100000"), ("1e12", "1000000000000.0"), ("nan", "nan"), ("inf", "inf"), ("1e-300", "1e-300")],
)
def test_rate_outside_the_grid_bounds_is_refused(value, said):
    msg = _error(_with("rate_hz", value))
    assert "'rate_hz' must be" in msg and f"got {said}." in msg
    if value != "nan":
        assert "from 0.001 to 1000 Hz" in msg


def test_rate_at_the_bounds_loads():
    assert loads_profile(_with("rate_hz", "1000")).rate_hz == 1000.0
    assert loads_profile(_with("rate_hz", "0.001")).rate_hz == 0.001


@pytest.mark.parametrize(
    ("key", "value", "bound"),
    [
        ("trim_s", "1e300", "at most 1e+06"),
        ("trim_s", "nan", "at most 1e+06"),
        ("trim_s", "-1", ">= 0"),
        ("max_gap_factor", "inf", "at most 1e+06"),
        ("max_gap_factor", "0.5", ">= 1"),
        ("trim_s", "1" + "0" * 400, "at most 1e+06"),  # an integer too large for a float
    ],
)
def test_durations_and_factors_are_finite_and_bounded(key, value, bound):
    msg = _error(_with(key, value))
    assert f"'{key}' must be" in msg and bound in msg


def test_an_integer_python_cannot_read_is_invalid_toml():
    assert "is not valid TOML: an integer has too many digits" in _error(_with("rate_hz", "1" * 5000))


def test_filter_cutoff_is_finite():
    text = PEPPER.replace("cutoff_hz = 0.3 }", "cutoff_hz = nan }", 1)
    assert "'sensors[1].outputs[1].cutoff_hz' must be a positive number (Hz) of at most 1000" in _error(text)


def _pepper_dict() -> dict:
    return copy.deepcopy(tomllib.loads(PEPPER))


def test_scaling_ranges_are_finite():
    d = _pepper_dict()
    d["sensors"][0]["lo"][3] = float("-inf")
    with pytest.raises(ProfileError, match=r"'sensors\[0\]\.lo' must be a list of 17 finite numbers \(not -inf at index 3\)"):
        parse_profile(d)


def test_a_huge_array_is_refused_and_not_quoted():
    d = _pepper_dict()
    d["sensors"][0]["lo"] = [0.5] * 2_000_000
    with pytest.raises(ProfileError) as e:
        parse_profile(d)
    msg = str(e.value)
    assert len(msg) < 300, len(msg)
    assert f"at most {MAX_ITEMS:,} of them, got [0.5, 0.5, 0.5, 0.5, ...] (2,000,000 items)." in msg


def test_a_long_name_is_refused_and_cut_short():
    d = _pepper_dict()
    d["classes"][1] = "x" * 100_000
    with pytest.raises(ProfileError, match="names of at most 256 characters") as e:
        parse_profile(d)
    assert len(str(e.value)) < 400


def test_too_many_attributes_in_all():
    d = _pepper_dict()
    d["sensors"] = [
        {"name": f"s{k}", "kind": "fields", "topic": "/t", "paths": [f"p{k}_{i}" for i in range(5000)]} for k in range(3)
    ]
    with pytest.raises(ProfileError, match=r"its sensors make 15,000 attributes \(at most 10,000\)"):
        parse_profile(d)


def test_unknown_long_key_is_cut_short():
    msg = _error("k" * 50_000 + " = 1\n" + PEPPER)
    assert "unknown key 'kkkkkkkk" in msg and "(50,000 characters)" in msg


@pytest.mark.parametrize(
    ("text", "said"),
    [
        ("x = " + "[" * 100_000 + "]" * 100_000, "nests brackets 100,000 deep (at most 32)"),
        ("x = " + "{a = " * 5_000 + "1" + "}" * 5_000, "nests brackets 5,000 deep (at most 32)"),
        ("a" + ".a" * 20_000 + " = 1", "has a dotted key of 20,001 parts (at most 32)"),
        ("[" + ".".join(['"q"'] * 40) + "]", "has a dotted key of 40 parts (at most 32)"),
    ],
)
def test_deep_toml_is_refused_before_parsing(text, said):
    """Without the scan, tomllib raises RecursionError on the first two and takes 2.4 GB on the third."""
    assert _error(text) == f"Profile p.toml {said}; a profile is a short, flat TOML file."


def test_scan_skips_strings_and_comments():
    brackets = "[" * 100
    text = _with("description", f'"{brackets}"') + f"# {brackets}\n" + f"# a.b.c{'.d' * 40}\n"
    assert text_problem(text, "toml") is None and loads_profile(text).name == "pepper"
    multiline = _with("description", '"""' + brackets + '\\""" ' + brackets + '"""')
    assert text_problem(multiline, "toml") is None
    assert text_problem('{"a": "' + "[" * 100 + '", "b": [[1]]}', "json") is None


def test_long_text_is_refused_before_parsing(tmp_path):
    assert "is 1,000,001 characters long (at most 1,000,000)" in _error("#" * (MAX_PROFILE_CHARS + 1))
    big = tmp_path / "big.toml"
    with big.open("wb") as f:
        f.truncate(20_000_000_000)  # sparse: 20 GB that are never read
    with pytest.raises(ProfileError, match=r"big.toml cannot be read: it is 20,000,000,000 bytes \(at most 1,000,000\)"):
        load_profile(big)


def test_short_repr_is_short_for_anything():
    assert short_repr(list(range(2_000_000))) == "[0, 1, 2, 3, ...] (2,000,000 items)"
    assert short_repr(10**5000) == "an integer of 16,610 bits"
    assert short_repr("x" * 1000).endswith("(1,000 characters)") and len(short_repr("x" * 1000)) < 70
    assert short_repr(float("nan")) == "nan" and short_repr("pepper") == "'pepper'"


def test_folder_fifo_and_device_are_not_profiles(tmp_path):
    with pytest.raises(ProfileError, match=r"^Profile \S+ is a folder, not a profile file; give a shipped profile's name"):
        load_profile(tmp_path)
    fifo = tmp_path / "p.toml"
    os.mkfifo(fifo)
    with pytest.raises(ProfileError, match=r"p.toml is a named pipe \(FIFO\), not a profile file"):
        load_profile(fifo)  # refused by stat: opening it would block
    with pytest.raises(ProfileError, match=r"^Profile /dev/null is a character device, not a profile file"):
        load_profile("/dev/null")
    with pytest.raises(ProfileError, match=r"^Profile file \S+missing.toml does not exist\.$"):
        load_profile(tmp_path / "missing.toml")


def test_a_name_never_reaches_outside_the_shipped_folder(tmp_path, monkeypatch):
    """``--profile ../x`` used to open ``profiles/../x.toml``: a name is a file name in the
    shipped folder, and anything with a slash is a path (here: one that does not exist)."""
    outside = tmp_path / "evil.toml"
    outside.write_text(PEPPER)
    rel = os.path.relpath(outside.with_suffix(""), SHIPPED_DIR)
    assert (SHIPPED_DIR / f"{rel}.toml").resolve() == outside.resolve()
    elsewhere = tmp_path / "cwd"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    with pytest.raises(ProfileError, match=r"^Profile file \.\./\S+ does not exist\.$"):
        load_profile(rel)
    for name in ("..", "pep per", "pepper\x00"):
        with pytest.raises(ProfileError, match=r"No profile named|is a folder"):
            load_profile(name)
    assert load_profile("pepper").name == "pepper"
    (elsewhere / "pepper").mkdir()  # a folder of a shipped profile's name does not hide it
    assert load_profile("pepper").name == "pepper"
    with pytest.raises(ProfileError, match=r"^Profile file \S+ is no valid path \(it holds a NUL character\)\.$"):
        load_profile("a\x00.toml")


@pytest.fixture(scope="module")
def sample():
    prof = load_profile("pepper")
    return open_recording(SAMPLE, prof), prof


@pytest.mark.parametrize("rate", [1e9, 100_000.0, float("nan"), float("inf"), 1e-300])
def test_fuse_refuses_a_rate_out_of_bounds(sample, rate):
    rec, prof = sample
    with pytest.raises(FusionError, match=r"^rate_hz must be a grid rate from 0.001 to 1000 Hz") as e:
        fuse(rec, prof, rate_hz=rate)
    assert e.value.param == "rate_hz"


def test_grid_rows_are_bounded_before_allocating():
    """A day of recording at 1 kHz is 86 million rows: refused before np.arange allocates them."""
    with pytest.raises(FusionError, match=r"makes a grid of 86,400,000 rows \(at most 10,000,000\)"):
        grid_times(0, 86_400 * 10**9, 1000.0)
    assert len(grid_times(0, 10**9, 1000.0)) == 1000
    with pytest.raises(FusionError, match="rate_hz must be"):
        anchor_t0([0], float("nan"))


def _cli(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "PROPRIO_LOGS_DEBUG"} | {"COLUMNS": "200"}
    return subprocess.run([str(CLI), *args], capture_output=True, text=True, timeout=timeout, env=env)


def _one_error_line(res: subprocess.CompletedProcess[str]) -> str:
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), res.stderr
    assert "This is a bug" not in res.stderr and "MemoryError" not in res.stderr
    return lines[0]


needs_cli = pytest.mark.skipif(not CLI.exists() or sys.platform == "win32", reason="needs the console script")


@needs_cli
def test_cli_profile_rate_out_of_bounds_is_one_line(tmp_path):
    prof = tmp_path / "fast.toml"
    prof.write_text(_with("rate_hz", "1e9"))
    line = _one_error_line(_cli("fuse", str(SAMPLE), "--profile", str(prof), "-o", str(tmp_path / "f.parquet")))
    assert "'rate_hz' must be a grid rate from 0.001 to 1000 Hz" in line and "got 1000000000.0." in line
    assert not (tmp_path / "f.parquet").exists()


@needs_cli
def test_cli_rate_flag_is_bounded(tmp_path):
    res = _cli("fuse", str(SAMPLE), "--rate", "100000", "-o", str(tmp_path / "f.parquet"))
    assert res.returncode == 2 and "--rate" in res.stderr and "1000" in res.stderr
    assert "This is a bug" not in res.stderr and "MemoryError" not in res.stderr
    assert not (tmp_path / "f.parquet").exists()


@needs_cli
def test_cli_profile_folder_fifo_and_deep_toml(tmp_path):
    out = str(tmp_path / "f.parquet")
    line = _one_error_line(_cli("fuse", str(SAMPLE), "--profile", str(tmp_path), "-o", out))
    assert f"Profile {tmp_path} is a folder, not a profile file" in line
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    line = _one_error_line(_cli("fuse", str(SAMPLE), "--profile", str(fifo), "-o", out, timeout=60))
    assert "is a named pipe (FIFO), not a profile file" in line
    deep = tmp_path / "deep.toml"
    deep.write_text("x = " + "[" * 100_000 + "]" * 100_000)
    line = _one_error_line(_cli("fuse", str(SAMPLE), "--profile", str(deep), "-o", out))
    assert "nests brackets 100,000 deep (at most 32)" in line


def test_limits_scan_is_linear_on_unterminated_strings():
    """A multi-line string never closed, full of escaped quotes, is one token to the end (a
    backtracking pattern would rescan the rest from each of them)."""
    text = 'a = """' + '\\"""' * 200_000
    assert text_problem(text, "toml") is None
