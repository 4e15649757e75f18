"""A profile as TOML text, for models to carry: the text it was read from, else a rendering.

`parse_profile` of the rendering gives a profile with the same `Profile.hash` (tested), so a
profile built in code (``dataclasses.replace``, ``parse_profile`` of a dict) travels too.
"""

from __future__ import annotations

import json
import tomllib
from typing import Any

from proprio_logs.errors import ProfileError
from proprio_logs.profiles.kinds import Sensor
from proprio_logs.profiles.model import Profile


def toml_value(v: Any) -> str:
    """A TOML spelling of a profile value (inline tables, arrays, booleans, numbers, strings)."""
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + " }"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return json.dumps(v)  # strings and ints: JSON spelling is valid TOML


def _sensor(s: Sensor) -> dict[str, Any]:
    """The keys every kind has, its kind's own (`Sensor.table`) between them, defaults left out."""
    d: dict[str, Any] = {"name": s.name, "kind": s.kind, "topic": s.topic} | s.table()
    if s.resample != "interp":
        d["resample"] = s.resample
    if s.summary is not None:
        d["summary"] = {"window_s": s.summary.window_s, "stats": s.summary.stats} | (
            {"bands_hz": s.summary.bands_hz} if s.summary.bands_hz else {}
        )
    return d


def render_profile(p: Profile) -> str:
    """TOML text of ``p`` (no comments)."""
    lines = [
        f"{k} = {toml_value(v)}"
        for k, v in (
            ("name", p.name),
            ("description", p.description),
            ("rate_hz", p.rate_hz),
            ("classes", p.classes),
            ("standing_class", p.standing_class or ""),
            ("time_source", p.time_source),
            ("max_gap_factor", p.max_gap_factor),
            ("trim_s", p.trim_s),
        )
    ]
    if p.annotation is not None:
        lines += [
            "",
            "[annotation]",
            f"topic = {toml_value(p.annotation.topic)}",
            f"field = {toml_value(p.annotation.field)}",
        ]
    if p.twist:
        lines += ["", "[twist]"] + [f"{toml_value(c)} = {toml_value(list(v))}" for c, v in p.twist]
    for s in p.sensors:
        lines += ["", "[[sensors]]"] + [f"{k} = {toml_value(v)}" for k, v in _sensor(s).items()]
    return "\n".join(lines) + "\n"


def profile_toml(p: Profile) -> str:
    """The TOML text that gives back ``p``: its own source text when that still does, else a rendering."""
    from proprio_logs.profiles.loader import parse_profile

    if p.text:
        try:
            if parse_profile(tomllib.loads(p.text), source=p.source).hash == p.hash:
                return p.text
        except (tomllib.TOMLDecodeError, ProfileError):
            pass
    return render_profile(p)
