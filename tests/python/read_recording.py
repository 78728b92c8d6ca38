"""Reads a run's recording (run.mcap) with the MCAP project's own Python reader and
Foxglove's protobuf decoder, and prints what it finds as one JSON document: every channel
(schema, encodings, message count), the first /coverage grid's layout, every robot's pose
per tick from /robots, e_dx per tick from /team, the metadata and attachments.

Usage: python read_recording.py RUN.mcap
"""

import json
import sys

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory


def main(path):
    channels = {}
    grid = None
    poses = []
    e_dx = []
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        for schema, channel, message in reader.iter_messages():
            entry = channels.setdefault(
                channel.topic,
                {
                    "schema": schema.name if schema else None,
                    "schema_encoding": schema.encoding if schema else None,
                    "message_encoding": channel.message_encoding,
                    "count": 0,
                },
            )
            entry["count"] += 1
            if channel.topic == "/team":
                team = json.loads(message.data)
                e_dx.append([team["tick"], team["time"], team["e_dx"], message.log_time])
        f.seek(0)
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages(
            topics=["/coverage", "/robots"]
        ):
            if channel.topic == "/coverage" and grid is None:
                grid = {
                    "column_count": decoded.column_count,
                    "row_stride": decoded.row_stride,
                    "cell_stride": decoded.cell_stride,
                    "rows": len(decoded.data) // decoded.row_stride,
                    "cell_size": [decoded.cell_size.x, decoded.cell_size.y],
                    "fields": [field.name for field in decoded.fields],
                    "frame_id": decoded.frame_id,
                }
            if channel.topic == "/robots":
                robots = {}
                for entity in decoded.entities:
                    # The robot's body is its entity's last cylinder (the first is its range).
                    body = entity.cylinders[-1].pose.position
                    robots[entity.id] = [body.x, body.y]
                poses.append([message.log_time, robots])
        metadata = {}
        for record in reader.iter_metadata():
            metadata[record.name] = dict(record.metadata)
        attachments = [a.name for a in reader.iter_attachments()]
    json.dump(
        {
            "channels": channels,
            "grid": grid,
            "poses": poses,
            "e_dx": e_dx,
            "metadata": metadata,
            "attachments": attachments,
            "statistics_messages": summary.statistics.message_count if summary and summary.statistics else None,
        },
        sys.stdout,
    )


if __name__ == "__main__":
    main(sys.argv[1])
