"""A third-party Zenoh peer (eclipse-zenoh for Python) in rmw_zenoh's conventions: receives
bubbly's particle clouds and sends inflow commands (one of them invalid) encoded by rosbags.

Usage: zenoh_peer.py --connect tcp/127.0.0.1:7447 --particles-key KEY --inflow-key KEY
                     --msg-dir msgs/msg --seconds 8 --out RESULT.json
"""
import argparse
import hashlib
import json
import struct
import time
from pathlib import Path

import zenoh
from rosbags.typesys import Stores, get_types_from_msg, get_typestore


def typestore_with_bubbly(msg_dir):
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for path in sorted(Path(msg_dir).glob("*.msg")):
        types.update(get_types_from_msg(path.read_text(), f"bubbly_msgs/msg/{path.stem}"))
    store.register(types)
    return store


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--connect", required=True)
    ap.add_argument("--particles-key", required=True)
    ap.add_argument("--inflow-key", required=True)
    ap.add_argument("--msg-dir", required=True)
    ap.add_argument("--seconds", type=float, default=8.0)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()

    store = typestore_with_bubbly(args.msg_dir)
    Inflow = store.types["bubbly_msgs/msg/InflowCommand"]
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]

    def inflow(gas):
        msg = Inflow(
            header=Header(stamp=Time(sec=0, nanosec=0), frame_id=""),
            inlet="feed",
            velocity=0.011,
            oil_fraction=0.0,
            water_fraction=1.0 - gas,
            gas_fraction=gas,
            droplet_diameter=0.004,
        )
        return bytes(store.serialize_cdr(msg, "bubbly_msgs/msg/InflowCommand"))

    conf = zenoh.Config()
    conf.insert_json5("mode", json.dumps("peer"))
    conf.insert_json5("scouting/multicast/enabled", "false")
    conf.insert_json5("listen/endpoints", json.dumps([]))
    conf.insert_json5("connect/endpoints", json.dumps([args.connect]))
    session = zenoh.open(conf)
    sub = session.declare_subscriber(args.particles_key)
    pub = session.declare_publisher(args.inflow_key)
    gid = bytes(range(16))

    clouds, sent, rejected_sent, garbage_sent, seq = [], 0, 0, 0, 0
    deadline = time.monotonic() + args.seconds
    next_send = None
    # Commands go out only once a cloud has arrived (the link is up both ways then), one every
    # 0.2 s: valid ones, and a single invalid one after the first valid one.
    while time.monotonic() < deadline and (len(clouds) < 3 or sent < 4):
        sample = sub.try_recv()
        if sample is not None:
            payload = sample.payload.to_bytes()
            attachment = sample.attachment.to_bytes() if sample.attachment is not None else b""
            cloud = store.deserialize_cdr(payload, "sensor_msgs/msg/PointCloud2")
            att_seq = struct.unpack_from("<q", attachment)[0] if len(attachment) == 33 else None
            clouds.append({
                "stamp_ns": cloud.header.stamp.sec * 1_000_000_000 + cloud.header.stamp.nanosec,
                "width": cloud.width,
                "point_step": cloud.point_step,
                "fields": [f.name for f in cloud.fields],
                "sha256": hashlib.sha256(payload).hexdigest(),
                "attachment_len": len(attachment),
                "attachment_seq": att_seq,
                "attachment_gid_len": attachment[16] if len(attachment) == 33 else None,
            })
            if next_send is None:
                next_send = time.monotonic()
            continue
        now = time.monotonic()
        if next_send is not None and now >= next_send:
            seq += 1
            bad = sent == 1 and rejected_sent == 0
            att = struct.pack("<qqB", seq, time.time_ns(), 16) + gid
            if sent == 2 and garbage_sent == 0:
                # Not an InflowCommand at all: CDR header, then too few bytes.
                pub.put(b"\x00\x01\x00\x00\x07", attachment=att)
                garbage_sent += 1
            else:
                pub.put(inflow(1.5 if bad else 0.0), attachment=att)
                if bad:
                    rejected_sent += 1
                else:
                    sent += 1
            next_send = now + 0.2
        else:
            time.sleep(0.002)
    session.close()
    Path(args.out).write_text(json.dumps({
        "clouds": clouds, "inflow_sent": sent, "invalid_sent": rejected_sent,
        "garbage_sent": garbage_sent,
    }, indent=1))


if __name__ == "__main__":
    main()
