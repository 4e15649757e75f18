"""MCAP recordings: one file, or the files of a split bag, indexed, unindexed or cut short.

Registers the format ``mcap`` (a file that starts with the MCAP magic). `source` reads them as
a `Source` (with `chunks` for the indexed, chunk-at-a-time path); `ros1_decoder` decodes ROS 1
messages without generated code.
"""

from pathlib import Path

from proprio_logs.ingest.formats import FormatSpec, register_format
from proprio_logs.ingest.mcap.source import MAGIC, McapSource
from proprio_logs.ingest.source import Source


def _open(path: Path) -> Source:
    return McapSource([path])


register_format(FormatSpec("mcap", "an MCAP file (.mcap)", lambda _path, head: head.startswith(MAGIC), _open))
