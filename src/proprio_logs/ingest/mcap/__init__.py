"""MCAP recordings: one file, or the files of a split bag, indexed, unindexed or cut short.

`source` reads them as a `Source` (with `chunks` for the indexed, chunk-at-a-time path);
`ros1_decoder` decodes ROS 1 messages without generated code.
"""
