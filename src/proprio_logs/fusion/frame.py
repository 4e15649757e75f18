"""The batch front door: `fuse(recording, profile) -> FusedFrame` (the method's steps 1-2)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import polars as pl

from proprio_logs.errors import FusionError
from proprio_logs.fusion.grid import Gap, anchor_t0, bin_width_ns, gap_warnings, grid_times, resample
from proprio_logs.fusion.labels import labels_on_grid, near_transition
from proprio_logs.fusion.lag import estimate_lag
from proprio_logs.fusion.preprocess import Preprocessor
from proprio_logs.fusion.summaries import sensor_summaries
from proprio_logs.profiles.model import Profile
from proprio_logs.types import FusedFrame, Recording, Stream


def _stream(recording: Recording, profile: Profile, name: str) -> Stream:
    s = recording.streams.get(name)
    if s is None:
        raise FusionError(
            f"Recording {recording.meta.path} has no stream for sensor {name!r} of profile "
            f"{profile.name!r} (it has {sorted(recording.streams)}); open it with the profile you fuse with."
        )
    if len(s) < 2:
        said = recording.meta.warnings  # first the file's own (a corrupt chunk, a cut): the likely reason
        why = (
            f"Reading it warned: {said[0]}" + (f" (and {len(said) - 1} more warning(s))" if len(said) > 1 else "")
            if said
            else "Check that the topic was recorded."
        )
        raise FusionError(
            f"Sensor {name!r} (topic {s.topic}) of {recording.meta.path} has {len(s)} reading(s); "
            f"fusion needs at least 2 to interpolate. {why}"
        )
    return s


def nominal_periods(
    recording: Recording, profile: Profile, periods_ns: Mapping[str, float] | None = None
) -> dict[str, float]:
    """Each sensor's nominal reading period (ns): ``periods_ns[name]`` where given, else the
    median of its stream's reading intervals. It sets the gap limit and the filter's rate;
    give `StreamingFuser` the same dict to get the same numbers."""
    out: dict[str, float] = {}
    for s in profile.sensors:
        if periods_ns is not None and s.name in periods_ns:
            out[s.name] = float(periods_ns[s.name])
        else:
            out[s.name] = float(np.median(np.diff(_stream(recording, profile, s.name).t_ns)))
    return out


def fuse(
    recording: Recording,
    profile: Profile,
    *,
    rate_hz: float | None = None,
    max_gap_factor: float | None = None,
    trim_s: float | None = None,
    periods_ns: Mapping[str, float] | None = None,
) -> FusedFrame:
    """Preprocess every sensor stream, resample onto one grid, label each step.

    Args:
        recording: streams keyed by the profile's sensor names (raw values, `Stream.fields`
            = ``sensor.raw_fields``), and annotations.
        profile: sensors, attribute order, ranges, filters.
        rate_hz: grid rate (default ``profile.rate_hz``).
        max_gap_factor: a bracket longer than this times the sensor's nominal period is a gap
            (default ``profile.max_gap_factor``).
        trim_s: steps within this of a label change are ``near_transition`` (default ``profile.trim_s``).
        periods_ns: nominal period per sensor (ns); default the streams' median periods.

    Raises:
        FusionError: a sensor stream is missing or has < 2 readings, or the streams do not overlap.
    """
    rate = float(rate_hz or profile.rate_hz)
    factor = float(max_gap_factor or profile.max_gap_factor)
    trim = profile.trim_s if trim_s is None else float(trim_s)
    if rate <= 0 or factor <= 0 or trim < 0:
        raise FusionError(
            f"fuse: rate_hz and max_gap_factor must be positive and trim_s >= 0; got {rate}, {factor}, {trim}."
        )
    streams = {s.name: _stream(recording, profile, s.name) for s in profile.sensors}
    periods = nominal_periods(recording, profile, periods_ns)
    t0 = anchor_t0((s.t_ns[0] for s in streams.values()), rate)
    end = min(int(s.t_ns[-1]) for s in streams.values())
    grid = grid_times(t0, end, rate)
    if len(grid) == 0:
        spans = ", ".join(f"{n} {s.t_ns[0] / 1e9:.3f}-{s.t_ns[-1] / 1e9:.3f} s" for n, s in streams.items())
        raise FusionError(
            f"The sensor streams of {recording.meta.path} do not overlap on any {rate:g} Hz grid point "
            f"(spans: {spans}); fusion needs a time span every sensor covers."
        )
    columns: list[np.ndarray] = []
    clip_warnings: list[str] = []
    gaps: list[Gap] = []
    for s in profile.sensors:
        st = streams[s.name]
        max_gap = factor * periods[s.name]
        pre = Preprocessor(s, st.fields, period_ns=periods[s.name], max_gap_ns=max_gap)
        values = pre.batch(st.t_ns, st.values)
        clip_warnings += pre.warnings(len(st))
        on_grid, g = resample(s.name, st.t_ns, values, grid, max_gap, mode=s.resample, width_ns=bin_width_ns(rate))
        columns.append(on_grid)
        if s.summary is not None:
            columns.append(sensor_summaries(s.summary, st.t_ns, values, grid, periods[s.name], on_grid))
        gaps += g
    x = np.concatenate(columns, axis=1)
    return build_frame(
        grid,
        x,
        profile,
        recording=recording,
        rate_hz=rate,
        trim_s=trim,
        warnings=clip_warnings + gap_warnings(gaps, t0),
    )


def build_frame(
    t_ns: np.ndarray,
    x: np.ndarray,
    profile: Profile,
    *,
    recording: Recording,
    rate_hz: float,
    trim_s: float,
    warnings: list[str],
) -> FusedFrame:
    """A `FusedFrame` from grid times int64[n] and attributes float64[n, d] (profile order),
    labelled from the recording's annotations (also used for streamed rows)."""
    ann = recording.annotations
    valid = np.isfinite(x).all(axis=1)
    if not valid.all():
        missing, k = [], 0
        for s in profile.sensors:
            d = len(s.attributes)
            m = int((~np.isfinite(x[:, k : k + d]).all(axis=1)).sum())
            k += d
            if m:
                missing.append(f"{s.name} {m}")
        warnings = [
            *warnings,
            f"{int((~valid).sum())} of {len(valid)} grid rows are invalid "
            f"(rows missing a value, by sensor: {', '.join(missing)}).",
        ]
    data: dict[str, object] = {"t_ns": np.asarray(t_ns, dtype=np.int64)}
    for k, a in enumerate(profile.attributes):
        data[a] = x[:, k]
    data["valid"] = valid
    data["commanded"] = labels_on_grid(ann, t_ns).tolist()
    data["near_transition"] = near_transition(ann, t_ns, trim_s)
    df = pl.DataFrame(data, schema_overrides={"t_ns": pl.Int64, "commanded": pl.Utf8, "valid": pl.Boolean})
    lag = estimate_lag(np.asarray(t_ns, dtype=np.int64), x, ann) if len(ann) else None
    return FusedFrame(
        df=df,
        attributes=profile.attributes,
        rate_hz=rate_hz,
        profile_name=profile.name,
        profile_hash=profile.hash,
        source=str(recording.meta.path),
        warnings=tuple(warnings),
        lag_s=lag,
    )
