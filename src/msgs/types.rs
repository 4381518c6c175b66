//! Rust mirrors of the ROS 2 messages the node speaks, field for field: the standard ones it
//! publishes (`definitions/`) and `bubbly_msgs` (`msgs/msg/` at the repository root).
//! `tests/msgs.rs` parses the `.msg` files and checks every type here against them.

use super::cdr::{CdrError, CdrReader, CdrWriter};
use super::field::{Bytes, RosField};
use super::{MessageDef, RosMessage};

/// Defines a message struct and its [`RosField`] / [`RosMessage`] impls from one field list.
macro_rules! ros_message {
    ($(#[$meta:meta])* $name:ident = $ros:literal, $def:expr,
     { $($(#[$fmeta:meta])* $field:ident : $ty:ty),* $(,)? }) => {
        $(#[$meta])*
        #[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
        pub struct $name { $($(#[$fmeta])* pub $field: $ty,)* }

        impl RosField for $name {
            fn ros_type() -> String {
                $ros.replace("/msg/", "/")
            }
            fn write_cdr(&self, _w: &mut CdrWriter) {
                $(self.$field.write_cdr(_w);)*
            }
            fn read_cdr(_r: &mut CdrReader) -> Result<Self, CdrError> {
                Ok($name { $($field: RosField::read_cdr(_r)?,)* })
            }
        }

        impl RosMessage for $name {
            const TYPE_NAME: &'static str = $ros;
            const DEFINITION: MessageDef = $def;
            fn fields() -> Vec<(&'static str, String)> {
                vec![$((stringify!($field).trim_start_matches("r#"), <$ty as RosField>::ros_type()),)*]
            }
        }
    };
}

macro_rules! standard {
    ($path:literal) => {
        MessageDef {
            name: $path,
            text: include_str!(concat!("definitions/", $path, ".msg")),
        }
    };
}

macro_rules! bubbly {
    ($name:literal) => {
        MessageDef {
            name: concat!("bubbly_msgs/msg/", $name),
            text: include_str!(concat!("../../msgs/msg/", $name, ".msg")),
        }
    };
}

ros_message!(
    /// `builtin_interfaces/msg/Time`.
    Time = "builtin_interfaces/msg/Time", standard!("builtin_interfaces/msg/Time"),
    { sec: i32, nanosec: u32 }
);

ros_message!(
    /// `builtin_interfaces/msg/Duration`.
    Duration = "builtin_interfaces/msg/Duration", standard!("builtin_interfaces/msg/Duration"),
    { sec: i32, nanosec: u32 }
);

impl Time {
    /// The time `seconds` after the epoch, rounded to the nanosecond.
    pub fn from_seconds(seconds: f64) -> Time {
        let nanos = Self::nanos_of(seconds);
        Time {
            sec: (nanos / 1_000_000_000) as i32,
            nanosec: (nanos % 1_000_000_000) as u32,
        }
    }

    /// Seconds since the epoch.
    pub fn seconds(&self) -> f64 {
        self.sec as f64 + self.nanosec as f64 * 1e-9
    }

    /// Nanoseconds since the epoch (what MCAP log times hold).
    pub fn nanos(&self) -> u64 {
        self.sec as u64 * 1_000_000_000 + self.nanosec as u64
    }

    /// `seconds` as whole nanoseconds (negative times clamp to zero).
    pub fn nanos_of(seconds: f64) -> u64 {
        (seconds.max(0.0) * 1e9).round() as u64
    }

    /// True for the zero stamp ("unstamped").
    pub fn is_zero(&self) -> bool {
        self.sec == 0 && self.nanosec == 0
    }
}

ros_message!(
    /// `std_msgs/msg/Header`.
    Header = "std_msgs/msg/Header", standard!("std_msgs/msg/Header"),
    { stamp: Time, frame_id: String }
);

ros_message!(
    /// `std_msgs/msg/ColorRGBA`.
    ColorRgba = "std_msgs/msg/ColorRGBA", standard!("std_msgs/msg/ColorRGBA"),
    { r: f32, g: f32, b: f32, a: f32 }
);

ros_message!(
    /// `rosgraph_msgs/msg/Clock`.
    Clock = "rosgraph_msgs/msg/Clock", standard!("rosgraph_msgs/msg/Clock"),
    { clock: Time }
);

ros_message!(
    /// `geometry_msgs/msg/Point`.
    Point = "geometry_msgs/msg/Point", standard!("geometry_msgs/msg/Point"),
    { x: f64, y: f64, z: f64 }
);

ros_message!(
    /// `geometry_msgs/msg/Vector3`.
    Vector3 = "geometry_msgs/msg/Vector3", standard!("geometry_msgs/msg/Vector3"),
    { x: f64, y: f64, z: f64 }
);

ros_message!(
    /// `geometry_msgs/msg/Quaternion` (identity is `w = 1`).
    Quaternion = "geometry_msgs/msg/Quaternion", standard!("geometry_msgs/msg/Quaternion"),
    { x: f64, y: f64, z: f64, w: f64 }
);

ros_message!(
    /// `geometry_msgs/msg/Pose`.
    Pose = "geometry_msgs/msg/Pose", standard!("geometry_msgs/msg/Pose"),
    { position: Point, orientation: Quaternion }
);

ros_message!(
    /// `sensor_msgs/msg/PointField`.
    PointField = "sensor_msgs/msg/PointField", standard!("sensor_msgs/msg/PointField"),
    { name: String, offset: u32, datatype: u8, count: u32 }
);

impl PointField {
    /// `datatype` of a 4-byte float.
    pub const FLOAT32: u8 = 7;
    /// `datatype` of a 4-byte unsigned integer.
    pub const UINT32: u8 = 6;
    /// `datatype` of a 1-byte unsigned integer.
    pub const UINT8: u8 = 2;
}

ros_message!(
    /// `sensor_msgs/msg/PointCloud2`.
    PointCloud2 = "sensor_msgs/msg/PointCloud2", standard!("sensor_msgs/msg/PointCloud2"),
    {
        header: Header, height: u32, width: u32, fields: Vec<PointField>, is_bigendian: bool,
        point_step: u32, row_step: u32, data: Bytes, is_dense: bool,
    }
);

ros_message!(
    /// `sensor_msgs/msg/CompressedImage`.
    CompressedImage = "sensor_msgs/msg/CompressedImage",
    standard!("sensor_msgs/msg/CompressedImage"),
    { header: Header, format: String, data: Bytes }
);

ros_message!(
    /// `visualization_msgs/msg/UVCoordinate`.
    UvCoordinate = "visualization_msgs/msg/UVCoordinate",
    standard!("visualization_msgs/msg/UVCoordinate"),
    { u: f32, v: f32 }
);

ros_message!(
    /// `visualization_msgs/msg/MeshFile`.
    MeshFile = "visualization_msgs/msg/MeshFile", standard!("visualization_msgs/msg/MeshFile"),
    { filename: String, data: Bytes }
);

ros_message!(
    /// `visualization_msgs/msg/Marker` (Jazzy layout, with texture and mesh fields).
    Marker = "visualization_msgs/msg/Marker", standard!("visualization_msgs/msg/Marker"),
    {
        header: Header, ns: String, id: i32, r#type: i32, action: i32, pose: Pose,
        scale: Vector3, color: ColorRgba, lifetime: Duration, frame_locked: bool,
        points: Vec<Point>, colors: Vec<ColorRgba>, texture_resource: String,
        texture: CompressedImage, uv_coordinates: Vec<UvCoordinate>, text: String,
        mesh_resource: String, mesh_file: MeshFile, mesh_use_embedded_materials: bool,
    }
);

impl Marker {
    /// `type` of a connected line through `points`.
    pub const LINE_STRIP: i32 = 4;
    /// `action` that adds or replaces the marker.
    pub const ADD: i32 = 0;
    /// `action` that removes every marker.
    pub const DELETEALL: i32 = 3;
}

ros_message!(
    /// `visualization_msgs/msg/MarkerArray`.
    MarkerArray = "visualization_msgs/msg/MarkerArray",
    standard!("visualization_msgs/msg/MarkerArray"),
    { markers: Vec<Marker> }
);

ros_message!(
    /// `bubbly_msgs/msg/Contour`: one closed polygon around a bubble or droplet.
    Contour = "bubbly_msgs/msg/Contour", bubbly!("Contour"),
    {
        id: u32, phase: String, points: Vec<Point>, area: f64, centroid: Point,
        velocity: Vector3, equivalent_diameter: f64, circularity: f64,
    }
);

ros_message!(
    /// `bubbly_msgs/msg/Contours`: every body's contour at one time.
    Contours = "bubbly_msgs/msg/Contours", bubbly!("Contours"),
    { header: Header, contours: Vec<Contour> }
);

ros_message!(
    /// `bubbly_msgs/msg/BodyEvent`: a coalescence or breakup, with the ids involved.
    BodyEvent = "bubbly_msgs/msg/BodyEvent", bubbly!("BodyEvent"),
    { header: Header, kind: String, phase: String, before: Vec<u32>, after: Vec<u32> }
);

ros_message!(
    /// `bubbly_msgs/msg/HeaterZone`: one heater zone's set point, temperature and heat flow.
    HeaterZone = "bubbly_msgs/msg/HeaterZone", bubbly!("HeaterZone"),
    {
        name: String, set_point: f64, temperature: f64, heat_flow: f64, wall_temperature: f64,
        fluid_temperature: f64,
    }
);

ros_message!(
    /// `bubbly_msgs/msg/InletFlow`: one inlet's set points and the mass that came in.
    InletFlow = "bubbly_msgs/msg/InletFlow", bubbly!("InletFlow"),
    {
        name: String, velocity: f64, oil_fraction: f64, water_fraction: f64, gas_fraction: f64,
        droplet_diameter: f64, phases: Vec<String>, mass: Vec<f64>, mass_flow: Vec<f64>,
        delivered_window: f64, delivered_oil_fraction: f64, delivered_water_fraction: f64,
        delivered_gas_fraction: f64,
    }
);

ros_message!(
    /// `bubbly_msgs/msg/OutletFlow`: one outlet's setting and the mass that left.
    OutletFlow = "bubbly_msgs/msg/OutletFlow", bubbly!("OutletFlow"),
    {
        name: String, control: String, opening: f64, flow_rate: f64, pressure: f64,
        phases: Vec<String>, mass: Vec<f64>, mass_flow: Vec<f64>, fed_mass: Vec<f64>,
    }
);

ros_message!(
    /// `bubbly_msgs/msg/SeparatorMetrics`: scalar metrics, one numeric field each, and one
    /// named sub-message per heater zone, inlet and outlet.
    SeparatorMetrics = "bubbly_msgs/msg/SeparatorMetrics", bubbly!("SeparatorMetrics"),
    {
        header: Header, body_count: u32, largest_body_diameter: f64, mean_rise_velocity: f64,
        max_rise_velocity: f64, dispersed_centroid_height: f64, min_circularity: f64,
        heavy_phase_level: f64, kinetic_energy: f64, max_speed: f64, max_density_error: f64,
        total_mass: f64, thermal_energy: f64, solid_mass: f64, solid_fraction: f64,
        melted_mass: f64, water_level: f64, liquid_level: f64, oil_layer_thickness: f64,
        oil_in_water: f64, water_in_oil: f64, gas_holdup: f64, separation_efficiency: f64,
        oil_outlet_water_cut: f64, water_outlet_oil_cut: f64, oil_droplet_count: u32,
        oil_droplet_d32: f64, water_droplet_count: u32, water_droplet_d32: f64,
        gas_bubble_count: u32, gas_bubble_d32: f64, residence_time: f64,
        phases: Vec<String>, mass_flow_in: Vec<f64>, mass_flow_out: Vec<f64>,
        heaters: Vec<HeaterZone>, inlets: Vec<InletFlow>, outlets: Vec<OutletFlow>,
    }
);

ros_message!(
    /// `bubbly_msgs/msg/SolverStatus`: solver progress and the last command's outcome.
    SolverStatus = "bubbly_msgs/msg/SolverStatus", bubbly!("SolverStatus"),
    {
        header: Header, step: u64, acoustic_substeps: u64, sim_time: f64, dt: f64,
        dt_limit: String,
        real_time_factor: f64, health: u8,
        health_detail: String, last_command_topic: String, last_command_accepted: bool,
        last_command_detail: String,
    }
);

impl SolverStatus {
    /// `health` while the run goes on.
    pub const HEALTH_RUNNING: u8 = 0;
    /// `health` once the run reached its end time.
    pub const HEALTH_FINISHED: u8 = 1;
    /// `health` after the solver stopped on a bad state.
    pub const HEALTH_FAILED: u8 = 2;
}

ros_message!(
    /// `bubbly_msgs/msg/HeaterCommand`.
    HeaterCommand = "bubbly_msgs/msg/HeaterCommand", bubbly!("HeaterCommand"),
    { header: Header, zone: String, temperature: f64, ramp_rate: f64 }
);

ros_message!(
    /// `bubbly_msgs/msg/InflowCommand`.
    InflowCommand = "bubbly_msgs/msg/InflowCommand", bubbly!("InflowCommand"),
    {
        header: Header, inlet: String, velocity: f64, oil_fraction: f64, water_fraction: f64,
        gas_fraction: f64, droplet_diameter: f64,
    }
);

ros_message!(
    /// `bubbly_msgs/msg/OutletCommand`: sets an outlet's opening, flow rate or pressure.
    OutletCommand = "bubbly_msgs/msg/OutletCommand", bubbly!("OutletCommand"),
    { header: Header, outlet: String, mode: u8, value: f64 }
);

impl OutletCommand {
    /// `mode`: `value` is a valve's opening in [0, 1].
    pub const OPENING: u8 = 0;
    /// `mode`: `value` is a valve's flow rate in m²/s.
    pub const FLOW_RATE: u8 = 1;
    /// `mode`: `value` is a pressure outlet's pressure in Pa.
    pub const PRESSURE: u8 = 2;
}

ros_message!(
    /// `bubbly_msgs/msg/StepRequest`: lockstep grant to advance to `until`.
    StepRequest = "bubbly_msgs/msg/StepRequest", bubbly!("StepRequest"),
    { header: Header, until: f64 }
);

ros_message!(
    /// `std_msgs/msg/String` (used to check the type hashes against published ones).
    RosString = "std_msgs/msg/String", standard!("std_msgs/msg/String"),
    { data: String }
);
