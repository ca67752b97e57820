"""A run log as an MCAP file with JSON messages, so Foxglove replays it on its Map panel.

The topics, their schemas and messages are `foxglove_topics.py`'s (shared with the live stream
of `swarmctl run --foxglove`); this module only orders them in time and writes the file.
"""

from __future__ import annotations

import json
from pathlib import Path

from mcap.writer import CompressionType, Writer

from ..runlog.reader import Run
from .foxglove_topics import GEOJSON_SCHEMA, LOCATION_FIX_SCHEMA, Message, TopicMapper, schema_for, stamp_ns

__all__ = ["write_mcap", "run_messages", "LOCATION_FIX_SCHEMA", "GEOJSON_SCHEMA"]


def run_messages(run: Run) -> list[Message]:
    """(topic, t_s, message) for the whole run, not yet in time order."""
    mapper = TopicMapper(fixes_from_rounds=not run.samples)
    out = mapper.feed(run.header)
    for rec in [*run.rounds, *run.samples, *run.events, *run.commands]:
        out += mapper.feed(rec)
    if run.summary is not None:
        out += mapper.feed(run.summary)
    return out


def write_mcap(run: Run, path: str | Path) -> dict[str, int]:
    """Write the run to `path`; returns how many messages went to each topic."""
    messages = sorted(run_messages(run), key=lambda m: m[1])  # stable: the log's order within a time
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    counts: dict[str, int] = {}
    with p.open("wb") as f:
        writer = Writer(f, compression=CompressionType.ZSTD)
        writer.start(profile="", library="swarmctl")
        schemas: dict[str, int] = {}
        channels: dict[str, int] = {}
        for topic, t_s, msg in messages:
            if topic not in channels:
                name, schema = schema_for(topic)
                if name not in schemas:
                    schemas[name] = writer.register_schema(name, "jsonschema", json.dumps(schema).encode())
                channels[topic] = writer.register_channel(topic, "json", schemas[name])
            ns = stamp_ns(t_s)
            writer.add_message(channels[topic], log_time=ns, data=json.dumps(msg).encode(), publish_time=ns,
                               sequence=counts.get(topic, 0))
            counts[topic] = counts.get(topic, 0) + 1
        writer.finish()  # type: ignore[no-untyped-call]
    return counts
