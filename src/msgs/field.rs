//! How each Rust field type maps to a ROS 2 interface type and to CDR.

use super::cdr::{CdrError, CdrReader, CdrWriter};

/// A value that can be a field of a ROS 2 message.
pub trait RosField: Sized {
    /// Its type as written in a `.msg` file (`float64`, `string`, `geometry_msgs/Point[]`).
    fn ros_type() -> String;
    /// Appends the value's CDR encoding.
    fn write_cdr(&self, w: &mut CdrWriter);
    /// Decodes a value.
    fn read_cdr(r: &mut CdrReader) -> Result<Self, CdrError>;
}

macro_rules! primitive_field {
    ($($rust:ty => $ros:literal),* $(,)?) => {$(
        impl RosField for $rust {
            fn ros_type() -> String {
                $ros.to_string()
            }
            fn write_cdr(&self, w: &mut CdrWriter) {
                w.primitive(self.to_le_bytes());
            }
            fn read_cdr(r: &mut CdrReader) -> Result<Self, CdrError> {
                Ok(<$rust>::from_le_bytes(r.primitive($ros)?))
            }
        }
    )*};
}

primitive_field!(
    u8 => "uint8", i8 => "int8", u16 => "uint16", i16 => "int16",
    u32 => "uint32", i32 => "int32", u64 => "uint64", i64 => "int64",
    f32 => "float32", f64 => "float64",
);

impl RosField for bool {
    fn ros_type() -> String {
        "bool".into()
    }
    fn write_cdr(&self, w: &mut CdrWriter) {
        w.primitive([*self as u8]);
    }
    fn read_cdr(r: &mut CdrReader) -> Result<Self, CdrError> {
        Ok(r.primitive::<1>("bool")?[0] != 0)
    }
}

impl RosField for String {
    fn ros_type() -> String {
        "string".into()
    }
    fn write_cdr(&self, w: &mut CdrWriter) {
        w.string(self);
    }
    fn read_cdr(r: &mut CdrReader) -> Result<Self, CdrError> {
        r.string()
    }
}

/// An unbounded sequence of elements (`T[]`).
impl<T: RosField> RosField for Vec<T> {
    fn ros_type() -> String {
        format!("{}[]", T::ros_type())
    }
    fn write_cdr(&self, w: &mut CdrWriter) {
        w.length(self.len());
        for x in self {
            x.write_cdr(w);
        }
    }
    fn read_cdr(r: &mut CdrReader) -> Result<Self, CdrError> {
        let n = r.length(1)?;
        (0..n).map(|_| T::read_cdr(r)).collect()
    }
}

/// A fixed-size array (`T[N]`).
impl<T: RosField + Copy + Default, const N: usize> RosField for [T; N] {
    fn ros_type() -> String {
        format!("{}[{N}]", T::ros_type())
    }
    fn write_cdr(&self, w: &mut CdrWriter) {
        for x in self {
            x.write_cdr(w);
        }
    }
    fn read_cdr(r: &mut CdrReader) -> Result<Self, CdrError> {
        let mut out = [T::default(); N];
        for x in &mut out {
            *x = T::read_cdr(r)?;
        }
        Ok(out)
    }
}

/// A `uint8[]` written as one block (point-cloud data is megabytes).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Bytes(pub Vec<u8>);

impl RosField for Bytes {
    fn ros_type() -> String {
        "uint8[]".into()
    }
    fn write_cdr(&self, w: &mut CdrWriter) {
        w.length(self.0.len());
        w.octets(&self.0);
    }
    fn read_cdr(r: &mut CdrReader) -> Result<Self, CdrError> {
        let n = r.length(1)?;
        Ok(Bytes(r.octets(n, "uint8[]")?.to_vec()))
    }
}
