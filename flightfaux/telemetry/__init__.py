"""Sinks: everything that reads a run (files, MAVLink, Rerun, figures) and never changes it."""

import os

# Rerun reads its log filter once, when it is first imported (every import of it is in this
# package).  When a viewer goes away the sink says so in one line; Rerun's own client would add
# several more, so its client-side chatter is off unless the user chose a filter.
os.environ.setdefault("RUST_LOG", "warn,re_grpc_client=off,re_sdk=off")
