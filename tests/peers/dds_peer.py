"""A third-party ROS 2 peer of the bubbly node over plain DDS (Eclipse Cyclone DDS Python),
with no ROS 2 installation: the message types are declared here, field for field, under the
DDS type names ROS 2 uses (`pkg::msg::dds_::Type_`).

It subscribes to `rt/bubbly/metrics` (bubbly_msgs/SeparatorMetrics) and publishes
`rt/bubbly/heater` (bubbly_msgs/HeaterCommand, zero stamp = apply at the next step) every
0.2 s, until it has sent at least 5 commands while the node's subscription was matched and
received at least 3 metrics messages, or until --seconds have passed.

Both endpoints use the XCDR1 (plain CDR, encapsulation CDR_LE `00 01`) data representation,
as ROS 2 does; RustDDS on the node's side speaks nothing else.

Unless CYCLONEDDS_URI is already set, Cyclone is restricted to the loopback interface `lo`
(with multicast, which the loopback-only network namespace the tests run in allows).

Usage:
  dds_peer.py --domain 0 --seconds 8 --zone bottom_wall --temperature 330.0 --out RESULT.json

RESULT.json: {"metrics_received": N, "heater_sent": M,
              "first_metrics": {every scalar field of the first metrics message},
              "last_stamp": header.stamp of the last metrics message in s}
Non-finite metric values (NaN where a metric has nothing to measure) are written as null so
that the file stays strict JSON. Exit status 0 once both goals are reached, 1 otherwise.
"""
import argparse
import json
import math
import os
import sys
import time
from dataclasses import dataclass, fields

LOOPBACK_CONFIG = (
    '<CycloneDDS><Domain id="any"><General><Interfaces>'
    '<NetworkInterface name="lo" multicast="true"/>'
    "</Interfaces></General></Domain></CycloneDDS>"
)
# Must be set before the first participant creates the domain.
os.environ.setdefault("CYCLONEDDS_URI", LOOPBACK_CONFIG)

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.idl.types import float64, int32, sequence, uint32  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
class HeaterZone(IdlStruct, typename="bubbly_msgs::msg::dds_::HeaterZone_"):
    name: str
    set_point: float64
    temperature: float64
    heat_flow: float64
    wall_temperature: float64
    fluid_temperature: float64


@dataclass
class InletFlow(IdlStruct, typename="bubbly_msgs::msg::dds_::InletFlow_"):
    name: str
    velocity: float64
    oil_fraction: float64
    water_fraction: float64
    gas_fraction: float64
    droplet_diameter: float64
    phases: sequence[str]
    mass: sequence[float64]
    mass_flow: sequence[float64]
    delivered_window: float64
    delivered_oil_fraction: float64
    delivered_water_fraction: float64
    delivered_gas_fraction: float64


@dataclass
class OutletFlow(IdlStruct, typename="bubbly_msgs::msg::dds_::OutletFlow_"):
    name: str
    control: str
    opening: float64
    flow_rate: float64
    pressure: float64
    phases: sequence[str]
    mass: sequence[float64]
    mass_flow: sequence[float64]
    fed_mass: sequence[float64]


@dataclass
class SeparatorMetrics(IdlStruct, typename="bubbly_msgs::msg::dds_::SeparatorMetrics_"):
    header: Header
    body_count: uint32
    largest_body_diameter: float64
    mean_rise_velocity: float64
    max_rise_velocity: float64
    dispersed_centroid_height: float64
    min_circularity: float64
    heavy_phase_level: float64
    kinetic_energy: float64
    max_speed: float64
    max_density_error: float64
    total_mass: float64
    thermal_energy: float64
    solid_mass: float64
    solid_fraction: float64
    melted_mass: float64
    water_level: float64
    liquid_level: float64
    oil_layer_thickness: float64
    oil_in_water: float64
    water_in_oil: float64
    gas_holdup: float64
    separation_efficiency: float64
    oil_outlet_water_cut: float64
    water_outlet_oil_cut: float64
    oil_droplet_count: uint32
    oil_droplet_d32: float64
    water_droplet_count: uint32
    water_droplet_d32: float64
    gas_bubble_count: uint32
    gas_bubble_d32: float64
    residence_time: float64
    phases: sequence[str]
    mass_flow_in: sequence[float64]
    mass_flow_out: sequence[float64]
    heaters: sequence[HeaterZone]
    inlets: sequence[InletFlow]
    outlets: sequence[OutletFlow]


@dataclass
class HeaterCommand(IdlStruct, typename="bubbly_msgs::msg::dds_::HeaterCommand_"):
    header: Header
    zone: str
    temperature: float64
    ramp_rate: float64


PERIOD_S = 0.2
MIN_SENT = 5
MIN_RECEIVED = 3


def qos():
    """ROS 2's reliable, volatile, keep-last-10 profile, in plain CDR (XCDR1) only."""
    return Qos(
        Policy.Reliability.Reliable(duration(seconds=1)),
        Policy.Durability.Volatile,
        Policy.History.KeepLast(10),
        Policy.DataRepresentation(use_cdrv0_representation=True),
    )


def stamp_seconds(header):
    return header.stamp.sec + header.stamp.nanosec * 1e-9


def finite_or_none(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def plain(value):
    """A field as JSON: sub-messages (the heater zones) as objects, NaN as null."""
    if isinstance(value, list):
        return [{f.name: plain(getattr(v, f.name)) for f in fields(v)} for v in value]
    return finite_or_none(value)


def scalars(metrics):
    out = {"stamp": stamp_seconds(metrics.header), "frame_id": metrics.header.frame_id}
    for f in fields(metrics):
        if f.name != "header":
            out[f.name] = plain(getattr(metrics, f.name))
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--domain", type=int, default=0)
    parser.add_argument("--seconds", type=float, default=8.0)
    parser.add_argument("--zone", default="bottom_wall")
    parser.add_argument("--temperature", type=float, default=330.0)
    parser.add_argument("--namespace", default="/bubbly")
    parser.add_argument("--out", required=True)
    args = parser.parse_args()

    ns = args.namespace.strip("/")
    participant = DomainParticipant(args.domain)
    metrics_topic = Topic(participant, f"rt/{ns}/metrics", SeparatorMetrics, qos=qos())
    heater_topic = Topic(participant, f"rt/{ns}/heater", HeaterCommand, qos=qos())
    reader = DataReader(participant, metrics_topic, qos=qos())
    writer = DataWriter(participant, heater_topic, qos=qos())
    if writer._use_version_2 is not False:  # what DataWriter.write serialises with
        sys.exit(f"heater writer would not use XCDR1 (use_version_2={writer._use_version_2})")

    command = HeaterCommand(
        header=Header(stamp=Time(sec=0, nanosec=0), frame_id=""),
        zone=args.zone,
        temperature=args.temperature,
        ramp_rate=0.0,
    )
    encapsulation = command.serialize(use_version_2=False)[:2]
    assert encapsulation == b"\x00\x01", encapsulation  # CDR_LE

    sent = sent_matched = received = 0
    first = last = None
    start = time.monotonic()
    next_send = start
    while True:
        now = time.monotonic()
        if now - start >= args.seconds:
            break
        if now >= next_send:
            matched = len(writer.get_matched_subscriptions()) > 0
            writer.write(command)
            sent += 1
            sent_matched += matched
            next_send += PERIOD_S
        for sample in reader.take(N=100):
            if not hasattr(sample, "header"):  # an InvalidSample (instance state change)
                continue
            received += 1
            if first is None:
                first = sample
            last = sample
        if sent_matched >= MIN_SENT and received >= MIN_RECEIVED:
            break
        time.sleep(max(0.0, min(0.02, next_send - time.monotonic())))

    # Give the reliable writer a moment to have the last commands acknowledged.
    try:
        writer.wait_for_acks(duration(seconds=1))
    except Exception:  # noqa: BLE001 - best effort only
        pass

    result = {
        "metrics_received": received,
        "heater_sent": sent,
        "first_metrics": scalars(first) if first is not None else None,
        "last_stamp": stamp_seconds(last.header) if last is not None else None,
    }
    with open(args.out, "w") as f:
        json.dump(result, f, indent=1, allow_nan=False)
    print(
        f"dds_peer: sent {sent} heater commands ({sent_matched} while matched), "
        f"received {received} metrics in {time.monotonic() - start:.2f} s",
        file=sys.stderr,
    )
    return 0 if sent_matched >= MIN_SENT and received >= MIN_RECEIVED else 1


if __name__ == "__main__":
    sys.exit(main())
