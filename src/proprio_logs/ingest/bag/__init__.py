"""ROS bags read through rosbags: rosbag1 ``.bag`` files and rosbag2 bags with sqlite3 storage.

`source` reads them as a `Source`; damaged inputs are repaired into temporary copies first
(`bag1_recover` re-indexes a ``.bag``, `sqlite_recover` copies a cut ``.db3``'s readable rows).
"""
