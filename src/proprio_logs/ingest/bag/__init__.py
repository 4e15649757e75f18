"""ROS bags read through rosbags: rosbag1 ``.bag`` files and rosbag2 bags (folders, lone ``.db3``).

Registers the formats ``bag`` and ``rosbag2``. `source` reads them as a `Source` (imported when
a bag is opened: rosbags takes a while to import); `rosbag2` says which reader a folder needs.
Damaged inputs are repaired into temporary copies first (`bag1_recover` re-indexes a ``.bag``,
`sqlite_recover` copies a cut ``.db3``'s readable rows).
"""

from pathlib import Path

from proprio_logs.ingest.bag import rosbag2
from proprio_logs.ingest.bag.bag1_recover import MAGIC
from proprio_logs.ingest.formats import FormatSpec, register_format
from proprio_logs.ingest.source import Source


def _open_bag(path: Path) -> Source:
    from proprio_logs.ingest.bag.source import RosbagsSource

    return RosbagsSource(path, format="bag")


register_format(FormatSpec("bag", "a ROS 1 bag (.bag)", lambda _path, head: head.startswith(MAGIC), _open_bag))
register_format(FormatSpec("rosbag2", "a rosbag2 folder or a lone rosbag2 .db3", rosbag2.sniff, rosbag2.open_rosbag2))
