"""The MCAP conformance inputs: every expected Message comes out of `messages()` unchanged."""

from __future__ import annotations

import json
from pathlib import Path

from proprio_logs.ingest import inspect, messages


def expected_messages(spec: Path) -> list[tuple[str, int, int, int, bytes]]:
    channels: dict[str, str] = {}
    out = []
    for rec in json.loads(spec.read_text())["records"]:
        f = dict(rec["fields"])
        if rec["type"] == "Channel":
            channels[f["id"]] = f["topic"]
        elif rec["type"] == "Message":
            out.append((channels[f["channel_id"]], int(f["log_time"]), int(f["publish_time"]),
                        int(f["sequence"]), bytes(int(b) for b in f["data"])))
    return sorted(out, key=lambda m: m[1])  # stable: ties keep file order


def test_all_conformance_files(shared: Path) -> None:
    files = sorted((shared / "conformance" / "mcap").glob("*/*.mcap"))
    assert len(files) == 416
    failures = []
    empty = 0
    for path in files:
        want = expected_messages(path.with_suffix(".json"))
        try:
            got = [(m.topic, m.log_time_ns, m.publish_time_ns, m.sequence, m.data) for m in messages(path)]
        except Exception as err:  # noqa: BLE001 (collect every failing file, then assert once)
            failures.append(f"{path.name}: {type(err).__name__}: {err}")
            continue
        if got != want:
            failures.append(f"{path.name}: got {got[:2]}..., expected {want[:2]}...")
        if not want:
            empty += 1
            meta = inspect(path)
            assert all(t.count == 0 for t in meta.topics.values()), path.name
    assert failures == []
    assert empty > 0  # NoData, OneAttachment, OneMetadata read as empty recordings
