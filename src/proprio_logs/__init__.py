"""proprio-logs: what a robot's body actually did, from its own recorded sensors.

Data flows one way: ``ingest`` (file -> Recording) -> ``fusion`` (Recording -> FusedFrame)
-> ``learn`` (FusedFrame -> Predictions) -> ``analyze`` (Predictions -> Deviations) ->
``export`` (.rrd / .parquet / .mcap). ``sim`` writes physics-based recordings.
"""

from proprio_logs.errors import ProprioLogsError

__version__ = "0.1.0"
__all__ = ["ProprioLogsError", "__version__"]
