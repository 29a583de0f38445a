"""Recording defaults the command line offers before anything heavy is imported (the Rerun
SDK takes a second to import): the log rate, the live viewer's address, and which episodes
of an evaluation keep their recording."""

from __future__ import annotations

DEFAULT_RATE_HZ = 30.0
DEFAULT_VIEWER_PORT = 9876
DEFAULT_VIEWER_URL = f"rerun+http://127.0.0.1:{DEFAULT_VIEWER_PORT}/proxy"
"""Rerun's default gRPC address (what `rr.GrpcSink()` connects to in rerun-sdk 0.41)."""
RECORD_MODES = ("none", "failures", "all")
"""`picksim eval --record`: keep no episode's .rrd, only those of episodes that failed, or all."""
