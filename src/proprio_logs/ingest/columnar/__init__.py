"""Columnar decoding: one collector's rows from a batch of one channel's undecoded messages.

Fields are copied by byte layout where messages share one (`layout`), else decoded by the
format's library decoder (`reader`); the arrays never depend on which path ran.
"""

from proprio_logs.ingest.columnar.reader import FAST_ENCODINGS, ChannelReader, MessageDecoder, Plan

__all__ = ["FAST_ENCODINGS", "ChannelReader", "MessageDecoder", "Plan"]
