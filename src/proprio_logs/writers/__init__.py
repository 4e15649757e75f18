"""Write ROS-typed messages to every recording format proprio-logs reads.

One front door, `RecordingWriter`, over the real writers: MCAP (ROS 2 CDR, ROS 1, JSON,
protobuf) through ``mcap`` and its support packages, rosbag1 and rosbag2 (sqlite3 or mcap
storage) through rosbags. Messages are given as nested dicts with ROS 2 field names; the
rosbags typestores (ROS 2 Humble, ROS 1 Noetic) define the types and do the serialisation.
Used by the simulator, the tests' round trips and the annotated-MCAP export.

`types`: messages checked and filled against a typestore; `encoders`: schemas and bytes per
encoding (`MessageEncoder`); `writer`: `RecordingWriter`, whose output checks and atomic move
are `proprio_logs._io`'s.
"""

from proprio_logs.writers.encoders import MessageEncoder
from proprio_logs.writers.types import to_builtin
from proprio_logs.writers.writer import FORMATS, RecordingWriter

__all__ = ["FORMATS", "MessageEncoder", "RecordingWriter", "to_builtin"]
