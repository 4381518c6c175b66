"""Decodes every message of a bubbly MCAP recording with two third-party readers
(mcap + mcap-ros2-support, and rosbags) and prints a JSON summary per channel.

Usage: decode_mcap.py FILE.mcap [--topics TOPICS.json --msg-dir msgs/msg]
With --topics (the output of `bubbly topics --json`), also checks each topic's RIHS01 type
hash against rosbags' own computation from the .msg files.
Exit status 1 if any message fails to decode, the readers disagree on counts, or a hash differs.
"""
import json
import math
import sys
from collections import Counter, defaultdict

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory


def with_mcap_ros2(path):
    counts, first = Counter(), {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        attachments = [a.name for a in reader.iter_attachments()]
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            counts[channel.topic] += 1
            if channel.topic not in first:
                first[channel.topic] = (schema.name, channel.metadata, decoded, message.log_time)
    return header.profile, attachments, metadata, counts, first


def with_rosbags(path):
    from rosbags.highlevel import AnyReader
    from pathlib import Path
    counts = Counter()
    with AnyReader([Path(path)]) as reader:
        for connection, timestamp, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            counts[connection.topic] += 1
    return counts


def describe(decoded):
    fields = {}
    for name in getattr(decoded, "__slots__", []) or vars(decoded):
        value = getattr(decoded, name)
        if isinstance(value, float) and not math.isfinite(value):
            fields[name] = None  # NaN (a metric with nothing to measure) is not JSON
        elif isinstance(value, (int, float, str, bool)):
            fields[name] = value
        elif isinstance(value, (bytes, bytearray, list)):
            fields[name] = f"<{len(value)} items>"
    return fields


def check_hashes(topics_path, msg_dir):
    from pathlib import Path
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for p in sorted(Path(msg_dir).glob("*.msg")):
        types.update(get_types_from_msg(p.read_text(), f"bubbly_msgs/msg/{p.stem}"))
    store.register(types)
    bad = []
    for t in json.loads(Path(topics_path).read_text()):
        theirs = store.hash_rihs01(t["type"])
        if theirs != t["type_hash"]:
            bad.append((t["type"], t["type_hash"], theirs))
    return bad


def main():
    path = sys.argv[1]
    if "--topics" in sys.argv:
        topics = sys.argv[sys.argv.index("--topics") + 1]
        msg_dir = sys.argv[sys.argv.index("--msg-dir") + 1]
        bad = check_hashes(topics, msg_dir)
        if bad:
            print(f"type hashes differ (type, bubbly, rosbags): {bad}", file=sys.stderr)
            sys.exit(1)
    profile, attachments, metadata, counts, first = with_mcap_ros2(path)
    rosbags_counts = with_rosbags(path)
    out = {
        "profile": profile,
        "attachments": attachments,
        "metadata": metadata,
        "channels": {
            topic: {
                "schema": first[topic][0],
                "metadata": first[topic][1],
                "count": counts[topic],
                "rosbags_count": rosbags_counts.get(topic, 0),
                "first": describe(first[topic][2]),
                "first_log_time": first[topic][3],
            }
            for topic in sorted(counts)
        },
    }
    print(json.dumps(out, indent=1, default=str))
    if dict(counts) != dict(rosbags_counts):
        print(f"readers disagree: {dict(counts)} vs {dict(rosbags_counts)}", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
