"""Damage recordings the way a file system or a dying robot does, attack them the way a hostile
sender would, and check every answer.

Each mutant of a seed file (truncation, byte flips, two ranges swapped, a length-like field set
huge, a slice duplicated) is read with ``inspect`` and ``open_recording``. The campaign kinds
(issue 26) go further: ``schema`` rewrites an MCAP seed's message definitions with hostile text
(code in names and constants, quotes, backslashes, newlines, dunder names) whose code would touch
a canary file; ``profile`` sets a profile's values to hostile ones (NaN, infinities, huge or
negative numbers, long lists, deep nesting, odd windows); ``model`` does the same to a shipped
model's metadata. An outcome is
- ``ok``: read; for a truncation, its raw messages must be a subset of the seed's;
- ``error``: a `ProprioLogsError` that says what is wrong (the CLI's one line and exit 2), never
  "this is a bug" nor an empty reason, nor longer than `MAX_ERROR_CHARS`;
- ``bug``: anything else (a traceback in the CLI), an ok truncation that invented messages, a
  canary touched or a file written outside the work folder (the temporary folder is private to
  the run), or a read slower than `SLOW_S` (a hang, or near one).

Usage (a longer, nightly-style run than the CI test's):
    .venv/bin/python tools/fuzz.py --minutes 10 [--seed 0] [--json out.json] [FILE_OR_BAG ...]
Without files it fuzzes the sample logs, a small generated recording in every format, and the
real bags under ../shared/realbags where they exist.
"""

from __future__ import annotations

import argparse
import json
import random
import re
import shutil
import tempfile
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path

SLOW_S = 20.0
"""A mutant whose reading takes longer than this counts as a bug: damage must not mean a hang."""

DAMAGE = ("truncate", "flip", "swap", "huge_length", "duplicate")
"""Byte damage of any seed file."""
CAMPAIGN = ("schema", "profile", "model")
"""Hostile content: MCAP schemas (MCAP seeds only), profile values and model metadata (no seed file)."""
KINDS = DAMAGE + CAMPAIGN
MAX_ERROR_CHARS = 2000
"""An error quoting a hostile value whole (a 2-million-number list) is a bug: values are cut short."""


def mutate(data: bytes, kind: str, rng: random.Random) -> bytes:
    """One damaged copy of ``data``."""
    n = len(data)
    if n < 2:
        return data[:0]
    b = bytearray(data)
    if kind == "truncate":
        return bytes(b[: rng.randrange(1, n)])
    if kind == "flip":
        for _ in range(rng.randint(1, 8)):
            b[rng.randrange(n)] = rng.randrange(256)
        return bytes(b)
    if kind == "swap":
        w = rng.randint(1, max(1, n // 8))
        i, j = rng.randrange(n - w + 1), rng.randrange(n - w + 1)
        b[i : i + w], b[j : j + w] = data[j : j + w], data[i : i + w]
        return bytes(b)
    if kind == "huge_length":
        i = rng.randrange(max(1, n - 8))
        b[i : i + 8] = rng.choice([(1 << 60).to_bytes(8, "little"), b"\xff" * 8, (1 << 31).to_bytes(8, "little")])
        return bytes(b[:n])
    if kind == "duplicate":
        i = rng.randrange(n)
        j = min(n, i + rng.randint(1, max(1, n // 4)))
        return bytes(b[:j] + b[i:j] + b[j:])
    raise ValueError(kind)


def _payload(canary: Path) -> str:
    return f"__import__('pathlib').Path({str(canary)!r}).touch(0o644)"  # no '()': the empty-reason check


def hostile_schema(text: str, encoding: str, canary: Path, rng: random.Random) -> tuple[str, str]:
    """(schema text, schema name suffix) of one hostile rewrite of an MCAP schema."""
    run = _payload(canary)
    lines = text.split("\n")
    pieces = [
        f"string {run};X=1",
        f"string EVIL={run}",
        f'string EVIL="{run}"',
        f"int32 EVIL={run}",
        "string A=ends in a backslash\\",
        f'float64 x"); {run}; ("',
        "float64 __class__",
        "float64 class",
        f'evil/X"); {run}; (" x',
        "=" * 80 + "\nMSG: 9lives/Header\nuint32 seq",
        "=" * 80 + f'\nMSG: evil/X"); {run}; ("\nfloat64 x',
        f'string s "{run}"',
        "float64[" + "9" * 30 + "] x",
        "sensor_msgs/JointState" * 50 + " deep",
    ]
    if encoding == "jsonschema":
        return json.dumps({"$ref": f"file://{canary}", "default": run, "type": "object"}), ""
    for _ in range(rng.randint(1, 3)):
        lines.insert(rng.randrange(len(lines) + 1), rng.choice(pieces))
    suffix = rng.choice(["", f"'); {run}; ('", "\nstring X", ".evil"]) if rng.random() < 0.3 else ""
    return "\n".join(lines), suffix


def write_hostile_mcap(seed: Path, dest: Path, canary: Path, rng: random.Random) -> None:
    """``seed`` copied record by record with mcap's Writer, one schema replaced by `hostile_schema`'s."""
    from mcap.reader import make_reader
    from mcap.writer import Writer

    with seed.open("rb") as f, dest.open("wb") as out:
        reader = make_reader(f)
        w = Writer(out)
        w.start(profile=reader.get_header().profile, library="proprio-logs fuzz")
        ids: dict[int, int] = {}
        victim: int | None = None
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            if channel.id not in ids:
                name, enc, data = (schema.name, schema.encoding, schema.data) if schema else ("", "", b"")
                if victim is None and enc in ("ros1msg", "ros2msg", "jsonschema"):
                    victim = channel.id
                    text, suffix = hostile_schema(data.decode(errors="replace"), enc, canary, rng)
                    name, data = name + suffix, text.encode()
                sid = w.register_schema(name=name, encoding=enc, data=data) if schema else 0
                ids[channel.id] = w.register_channel(channel.topic, channel.message_encoding, sid)
            w.add_message(ids[channel.id], message.log_time, message.data, message.publish_time, message.sequence)
        w.finish()


HOSTILE_VALUES: tuple[object, ...] = (
    float("nan"),
    float("inf"),
    -float("inf"),
    1e308,
    -1.0,
    0,
    1e-300,
    10**30,
    30,
    2**63,
    "no",
    True,
    [],
)


def _hostile(value: object, rng: random.Random) -> object:
    """One hostile replacement of ``value`` (of the same shape where that makes it sharper)."""
    if isinstance(value, list) and value and rng.random() < 0.3:
        return value * rng.choice([0, 3, 2000]) if rng.random() < 0.5 else [rng.choice(HOSTILE_VALUES)] * len(value)
    if rng.random() < 0.1:
        deep: object = 1
        for _ in range(rng.choice([40, 1000])):
            deep = {"a": deep}
        return deep
    return rng.choice(HOSTILE_VALUES)


def _walk_replace(doc: object, rng: random.Random) -> object:
    """``doc`` with one randomly chosen leaf (or list) replaced by `_hostile`."""
    paths: list[tuple] = []

    def visit(x: object, path: tuple) -> None:
        paths.append(path)
        if isinstance(x, dict):
            for k, v in x.items():
                visit(v, (*path, k))
        elif isinstance(x, list) and len(x) < 50:
            for i, v in enumerate(x):
                visit(v, (*path, i))

    visit(doc, ())
    path = rng.choice(paths[1:]) if len(paths) > 1 else ()
    if not path:
        return _hostile(doc, rng)
    parent = doc
    for key in path[:-1]:
        parent = parent[key]  # type: ignore[index]
    parent[path[-1]] = _hostile(parent[path[-1]], rng)  # type: ignore[index]
    return doc


def hostile_profile(rng: random.Random) -> str:
    """The shipped pepper profile as TOML with one value made hostile (or its text nested deep)."""
    import tomllib

    from proprio_logs.profiles import load_profile
    from proprio_logs.profiles.render import toml_value

    text = load_profile("pepper").text
    if rng.random() < 0.1:
        return "a" + ".a" * rng.choice([40, 20_000]) + " = 1\n" + text
    doc = _walk_replace(tomllib.loads(text), rng)
    assert isinstance(doc, dict)
    try:
        return "\n".join(f"{k} = {toml_value(v)}" for k, v in doc.items()) + "\n"
    except (TypeError, ValueError, RecursionError):
        return text + "\nrate_hz = nan\n"


def write_hostile_model(dest: Path, rng: random.Random) -> None:
    """A shipped model with one value of its metadata made hostile."""
    import onnx

    root = Path(__file__).resolve().parents[1]
    proto = onnx.load(str(root / "models" / rng.choice(["pepper.onnx", "pepper-causal.onnx", "nao-lstm-ref.onnx"])))
    entry = next(e for e in proto.metadata_props if e.key == "proprio_logs")
    try:
        entry.value = json.dumps(_walk_replace(json.loads(entry.value), rng))
    except (TypeError, ValueError, RecursionError):
        entry.value = "[" * 100_000
    dest.write_bytes(proto.SerializeToString())


def _messages(path: Path) -> Counter:
    from proprio_logs.ingest import messages

    return Counter((m.topic, m.log_time_ns, m.data) for m in messages(path))


def _read(path: Path, kind: str) -> None:
    """What a command does with the mutant: a profile parsed, a model opened, else a recording read."""
    if kind == "profile":
        from proprio_logs.profiles.loader import load_profile

        load_profile(path)
    elif kind == "model":
        from proprio_logs.learn.inference import load_model

        load_model(path)
    else:
        from proprio_logs.ingest import inspect, open_recording

        inspect(path)
        open_recording(path, "pepper")


def check(path: Path, kind: str, original: Counter | None) -> tuple[str, str]:
    """(outcome, detail) of reading one mutant."""
    from proprio_logs.errors import ProprioLogsError

    try:
        _read(path, kind)
    except ProprioLogsError as err:
        from proprio_logs.cli._common import one_line

        text = one_line(err)  # what the CLI prints
        if not text or "bug" in text.lower() or re.search(r"\(\)(;|\.|,|$)", text):  # an empty reason
            return "bug", f"unclear error: {text!r}"
        if len(text) > MAX_ERROR_CHARS:
            return "bug", f"an error of {len(text):,} characters (a value quoted whole?)"
        return "error", type(err).__name__
    except Exception as err:  # noqa: BLE001 (what the fuzzer is for)
        return "bug", f"{type(err).__name__}: {err}"
    if kind == "truncate" and original is not None:
        try:
            got = _messages(path)
        except ProprioLogsError:
            return "error", "raw read refused"
        except Exception as err:  # noqa: BLE001
            return "bug", f"raw read: {type(err).__name__}: {err}"
        if got - original:
            return "bug", f"{sum((got - original).values())} messages the seed never had"
    return "ok", ""


def _target(seed: Path, workdir: Path) -> tuple[Path, Path, Callable[[bytes], None]]:
    """Where a mutant goes and the file inside it that is damaged (a rosbag2 folder's storage)."""
    if seed.is_dir():
        dest = workdir / seed.name
        shutil.rmtree(dest, ignore_errors=True)
        shutil.copytree(seed, dest)
        inner = sorted(p for p in dest.iterdir() if p.suffix in (".db3", ".mcap"))[0]
        return dest, seed / inner.name, inner.write_bytes
    dest = workdir / f"mutant{seed.suffix}"
    return dest, seed, dest.write_bytes


def _mutant(s: Path, kind: str, work: Path, canary: Path, rng: random.Random) -> Path:
    """Write one mutant of ``kind`` (of seed ``s`` where it has one) into ``work``; its path."""
    if kind == "profile":
        dest = work / "mutant.toml"
        dest.write_text(hostile_profile(rng), encoding="utf-8")
        return dest
    if kind == "model":
        dest = work / "mutant.onnx"
        write_hostile_model(dest, rng)
        return dest
    if kind == "schema":
        dest = work / "mutant.mcap"
        write_hostile_mcap(s, dest, canary, rng)
        return dest
    path, source, write = _target(s, work)
    write(mutate(source.read_bytes(), kind, rng))
    return path


def _listing(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


def run(
    seeds: list[Path],
    *,
    seconds: float | None = None,
    count: int | None = None,
    seed: int = 0,
    on_result: Callable[[Path, str, str, str], None] | None = None,
    kinds: tuple[str, ...] = KINDS,
) -> Counter:
    """Fuzz ``seeds`` round-robin with ``kinds`` until ``seconds`` pass or ``count`` mutants are
    read. Reads run with the temporary folder private to the run (``tempfile.tempdir``): anything
    they leave there, or a touched canary, is a bug."""
    rng = random.Random(seed)
    outcomes: Counter = Counter()
    originals = {s: _messages(s) for s in seeds}
    mcaps = [s for s in seeds if s.suffix == ".mcap"]
    deadline = None if seconds is None else time.monotonic() + seconds
    saved_tempdir = tempfile.tempdir
    with tempfile.TemporaryDirectory(prefix="proprio-fuzz-") as tmp:
        work, private = Path(tmp) / "work", Path(tmp) / "tmp"
        work.mkdir()
        private.mkdir()
        canary = Path(tmp) / "CANARY"
        k = 0
        try:
            tempfile.tempdir = str(private)
            while (count is None or k < count) and (deadline is None or time.monotonic() < deadline):
                kind = kinds[rng.randrange(len(kinds))]
                s = mcaps[k % len(mcaps)] if kind == "schema" and mcaps else seeds[k % len(seeds)]
                path = _mutant(s, kind, work, canary, rng)
                before = _listing(private)
                began = time.monotonic()
                outcome, detail = check(path, kind, originals.get(s) if kind in DAMAGE else None)
                if canary.exists():
                    outcome, detail = "bug", "the mutant's code ran (its canary was touched)"
                    canary.unlink()
                left = _listing(private) - before
                if left:
                    outcome, detail = "bug", f"left {sorted(left)[:3]} in the temporary folder"
                if outcome != "bug" and time.monotonic() - began > SLOW_S:
                    outcome, detail = "bug", f"took {time.monotonic() - began:.0f} s (a hang, or near one)"
                outcomes[(kind, outcome)] += 1
                if on_result is not None:
                    on_result(s, kind, outcome, detail)
                k += 1
        finally:
            tempfile.tempdir = saved_tempdir
    return outcomes


def default_seeds(workdir: Path) -> list[Path]:
    import numpy as np

    from proprio_logs.profiles import load_profile
    from proprio_logs.writers import RecordingWriter

    root = Path(__file__).resolve().parents[1]
    seeds = sorted((root / "sample_logs").glob("*.mcap"))
    prof = load_profile("pepper")
    names = list(prof.sensor("joint").names)
    rng = np.random.default_rng(0)
    for fmt, ext in (
        ("mcap-ros2", ".mcap"),
        ("mcap-ros1", ".mcap"),
        ("mcap-json", ".mcap"),
        ("mcap-protobuf", ".mcap"),
        ("bag", ".bag"),
        ("rosbag2", ""),
        ("rosbag2-mcap", ""),
    ):
        p = workdir / f"gen-{fmt}{ext}"
        kw = {"compression": "lz4"} if fmt == "mcap-ros1" else {}
        with RecordingWriter(p, format=fmt, **kw) as w:  # type: ignore[arg-type]
            for i in range(100):
                t = 1_700_000_000_000_000_000 + i * 20_000_000
                w.write(
                    "/joint_states",
                    "sensor_msgs/msg/JointState",
                    t,
                    {"name": names, "position": rng.normal(size=len(names))},
                )
                w.write(
                    "/joint_currents",
                    "sensor_msgs/msg/JointState",
                    t,
                    {
                        "name": list(prof.sensor("current").names),
                        "effort": rng.normal(size=len(prof.sensor("current").names)),
                    },
                )
                if i % 5 == 0:
                    w.write(
                        "/imu/base",
                        "sensor_msgs/msg/Imu",
                        t,
                        {
                            "angular_velocity": {"x": 0.1, "y": 0.0, "z": 0.2},
                            "linear_acceleration": {"x": 0.0, "y": 0.1, "z": 9.8},
                            "orientation": {"w": 1.0, "x": 0.0, "y": 0.0, "z": 0.0},
                        },
                    )
                    w.write("/activity/commanded", "std_msgs/msg/String", t, {"data": "forward"})
        seeds.append(p)
    shared = root.parent / "shared" / "realbags"
    for extra in (shared / "plotjuggler" / "fake_joint_state.bag", shared / "plotjuggler" / "rosbag2_test"):
        if extra.exists():
            seeds.append(extra)
    return seeds


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="*", type=Path)
    ap.add_argument("--minutes", type=float, default=1.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    bugs: list[str] = []

    def note(seed: Path, kind: str, outcome: str, detail: str) -> None:
        if outcome == "bug":
            bugs.append(f"{seed.name} {kind}: {detail}")
            print(f"BUG {seed.name} {kind}: {detail}", flush=True)

    with tempfile.TemporaryDirectory(prefix="proprio-seeds-") as tmp:
        seeds = args.files or default_seeds(Path(tmp))
        start = time.monotonic()
        outcomes = run(seeds, seconds=args.minutes * 60, seed=args.seed, on_result=note)
        took = time.monotonic() - start
    total = sum(outcomes.values())
    print(f"{total} mutants of {len(seeds)} seed files in {took:.0f} s")
    for kind in KINDS:
        row = {o: outcomes[(kind, o)] for o in ("ok", "error", "bug")}
        print(f"  {kind:12s} ok {row['ok']:5d}  error {row['error']:5d}  bug {row['bug']:5d}")
    if args.json:
        args.json.write_text(
            json.dumps(
                {
                    "mutants": total,
                    "seeds": [str(s) for s in seeds],
                    "seconds": took,
                    "outcomes": {f"{k}/{o}": n for (k, o), n in outcomes.items()},
                    "bugs": bugs,
                },
                indent=1,
            )
        )
    raise SystemExit(1 if bugs else 0)


if __name__ == "__main__":
    main()
