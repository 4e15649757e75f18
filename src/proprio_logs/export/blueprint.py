"""The Rerun layout of a recording: lanes on top, heatmap, probabilities, then the raw sensors.

A pure function of what was logged, so the first view answers "what did the robot do, and where
did it disagree with its control". Every time axis is fixed to the whole recording (without it
Rerun opens plots on a window of about ±30 s around the cursor).
"""

from __future__ import annotations

from collections.abc import Sequence

import rerun as rr
import rerun.blueprint as rrb

from proprio_logs.export.rerun import (
    ACTIVITY,
    EVENTS,
    HEATMAP,
    HEATMAP_ROWS,
    PREDICTION,
    TIME,
    sensor_entities,
    time_end,
    time_origin,
)
from proprio_logs.types import Deviation, FusedFrame, Predictions, Recording


def whole_range(duration_ns: int) -> rrb.TimeAxis:
    """A time axis showing ``[0, duration]`` of the ``time`` timeline (with a 1 % margin)."""
    pad = max(duration_ns // 100, 1)
    return rrb.TimeAxis(
        view_range=rr.TimeRange(
            start=rr.TimeRangeBoundary.absolute(nanos=-pad),
            end=rr.TimeRangeBoundary.absolute(nanos=int(duration_ns) + pad),
        )
    )


def _sensor_title(path: str) -> str:
    return path.removeprefix("/sensors/").replace("/", " · ")


def blueprint(
    recording: Recording | None,
    frame: FusedFrame | None,
    predictions: Predictions | None = None,
    deviations: Sequence[Deviation] = (),
) -> rrb.Blueprint:
    """The default layout for what `proprio_logs.export.rerun.log_all` logs for these inputs.

    Rows: activity lanes (commanded, predicted, deviations), the fused heatmap with its row
    names, class probabilities with the confidence line, and a tab per sensor part beside the
    deviation events. Views whose data is absent (no model, no annotations) are left out.
    """
    t0 = time_origin(recording, frame)
    axis = whole_range(time_end(recording, frame, t0))
    has_lanes = (
        predictions is not None or bool(deviations) or (recording is not None and len(recording.annotations) > 0)
    )
    rows: list[rrb.Container | rrb.View] = []
    shares: list[float] = []
    if has_lanes:
        rows.append(
            rrb.StateTimelineView(origin=ACTIVITY, name="Activity: commanded, predicted, deviations", time_view=axis)
        )
        shares.append(2)
    if frame is not None and len(frame):
        rows.append(
            rrb.Horizontal(
                rrb.TensorView(
                    origin=HEATMAP,
                    contents="$origin",
                    name="Sensor heatmap: fused attributes × time",
                    slice_selection=rrb.TensorSliceSelection(width=1, height=0),
                    scalar_mapping=rrb.TensorScalarMapping(colormap="Viridis"),
                    view_fit="Fill",
                ),
                rrb.TextDocumentView(origin=HEATMAP_ROWS, name="Heatmap rows"),
                column_shares=[5, 1],
            )
        )
        shares.append(3)
    if predictions is not None:
        rows.append(rrb.TimeSeriesView(origin=PREDICTION, name="Class probabilities and confidence", axis_x=axis))
        shares.append(2)
    sensor_views = [
        rrb.TimeSeriesView(origin=path, name=_sensor_title(path), axis_x=axis)
        for stream in (recording.streams.values() if recording is not None else ())
        if len(stream)
        for path, _ in sensor_entities(stream)
    ]
    bottom: list[rrb.Container | rrb.View] = []
    if sensor_views:
        bottom.append(rrb.Tabs(*sensor_views, name="Raw sensors"))
    if deviations:
        bottom.append(
            rrb.TextLogView(
                origin=EVENTS,
                name="Deviations",
                columns=rrb.TextLogColumns(text_log_columns=["Body"]),  # entity and level say nothing here
            )
        )
    if bottom:
        rows.append(rrb.Horizontal(*bottom, column_shares=[5, 2][: len(bottom)]))
        shares.append(3)
    return rrb.Blueprint(
        rrb.Vertical(*rows, row_shares=shares),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(timeline=TIME, play_state="paused", state="collapsed"),
        collapse_panels=False,
    )
