"""fleet: many recordings as one job, on local worker processes or a Ray cluster.

Inputs (`expand_inputs`: files, folders searched recursively, globs, list files) become
recordings with stable ids (`recording_ids`); each runs the single-file library function
(`label_checked`, `diff_control`, `load_frames` + predict) in a worker that loads its model once
(`cache`); results become a Hive-partitioned dataset, ``OUT/recording=<id>/part-0.parquet``, and
``OUT/summary.parquet`` (`dataset`), resumable (`resume`). Front door: `run_fleet`. Ray is
imported only when a job runs on it (extra ``fleet``).
"""

from proprio_logs.fleet.ids import recording_ids
from proprio_logs.fleet.inputs import expand_inputs, find_recordings, is_many
from proprio_logs.fleet.progress import FleetProgress
from proprio_logs.fleet.run import FleetReport, run_fleet
from proprio_logs.fleet.runner import FleetError
from proprio_logs.fleet.spec import Command, JobResult, JobSpec, Status

__all__ = [
    "Command",
    "FleetError",
    "FleetProgress",
    "FleetReport",
    "JobResult",
    "JobSpec",
    "Status",
    "expand_inputs",
    "find_recordings",
    "is_many",
    "recording_ids",
    "run_fleet",
]
