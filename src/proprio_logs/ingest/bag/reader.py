"""A ROS bag opened with rosbags' own reader, for a copy of it (`proprio_logs.export.bag_annotate`):
its connections keep type, definition, hash, caller id and QoS, its messages their bytes.
Decoding reads bags through `source`; both are ingest's, the one stage that opens recordings."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from proprio_logs.errors import RecordingError


def open_bag_reader(path: Path, *, ros1: bool) -> Any:
    """rosbags' opened ``Reader`` of the rosbag1 (``ros1``) or rosbag2 bag ``path``; the caller
    closes it. `RecordingError` where rosbags cannot open it."""
    from rosbags.rosbag1 import Reader as Reader1
    from rosbags.rosbag1 import ReaderError as Reader1Error
    from rosbags.rosbag2 import Reader as Reader2
    from rosbags.rosbag2 import ReaderError as Reader2Error

    reader = Reader1(path) if ros1 else Reader2(path)
    try:
        reader.open()
    except (Reader1Error, Reader2Error, OSError, ValueError, KeyError) as err:
        raise RecordingError(f"{path} is not a readable ROS bag ({err}); is the file complete?") from err
    return reader
