//! Reading a [`PointCloud2`]'s fields by name, as its `fields` describe them (offset,
//! datatype, byte order), whoever wrote the cloud.

use super::types::{PointCloud2, PointField};
use thiserror::Error;

/// Why a field of a cloud could not be read.
#[derive(Debug, Error, PartialEq)]
pub enum CloudError {
    /// No field of that name.
    #[error("the cloud has no `{name}` field (its fields: {})", available.join(", "))]
    Missing {
        /// The field asked for.
        name: String,
        /// The cloud's field names, in order.
        available: Vec<String>,
    },
    /// A datatype code outside PointField's 1 to 8.
    #[error("field `{name}` has datatype {datatype}, not one of PointField's codes 1 to 8")]
    Datatype {
        /// The field.
        name: String,
        /// Its code.
        datatype: u8,
    },
    /// The data is shorter than the sizes claim.
    #[error("field `{name}` of point {point} lies past the end of the data ({len} bytes)")]
    Short {
        /// The field.
        name: String,
        /// The first point that does not fit.
        point: usize,
        /// The data's length.
        len: usize,
    },
}

/// The datatype codes `types.rs` does not name (the node writes only float32 and uint32).
impl PointField {
    /// `datatype` of a 1-byte signed integer.
    pub const INT8: u8 = 1;
    /// `datatype` of a 2-byte signed integer.
    pub const INT16: u8 = 3;
    /// `datatype` of a 2-byte unsigned integer.
    pub const UINT16: u8 = 4;
    /// `datatype` of a 4-byte signed integer.
    pub const INT32: u8 = 5;
    /// `datatype` of an 8-byte float.
    pub const FLOAT64: u8 = 8;
}

/// The size in bytes of one element of PointField datatype `code`.
fn datatype_size(code: u8) -> Option<usize> {
    match code {
        PointField::INT8 | PointField::UINT8 => Some(1),
        PointField::INT16 | PointField::UINT16 => Some(2),
        PointField::INT32 | PointField::UINT32 | PointField::FLOAT32 => Some(4),
        PointField::FLOAT64 => Some(8),
        _ => None,
    }
}

/// One element of datatype `code` (whose size `bytes` has) as f64.
fn decode(code: u8, bytes: &[u8], big_endian: bool) -> f64 {
    // Reverse a big-endian value once, then read everything as little-endian.
    let mut b = [0u8; 8];
    b[..bytes.len()].copy_from_slice(bytes);
    if big_endian {
        b[..bytes.len()].reverse();
    }
    let [b0, b1, b2, b3, ..] = b;
    match code {
        PointField::INT8 => b0 as i8 as f64,
        PointField::UINT8 => b0 as f64,
        PointField::INT16 => i16::from_le_bytes([b0, b1]) as f64,
        PointField::UINT16 => u16::from_le_bytes([b0, b1]) as f64,
        PointField::INT32 => i32::from_le_bytes([b0, b1, b2, b3]) as f64,
        PointField::UINT32 => u32::from_le_bytes([b0, b1, b2, b3]) as f64,
        PointField::FLOAT32 => f32::from_le_bytes([b0, b1, b2, b3]) as f64,
        _ => f64::from_le_bytes(b),
    }
}

impl PointCloud2 {
    /// The number of points (`width · height`).
    pub fn point_count(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// The field names, in the cloud's order.
    pub fn field_names(&self) -> Vec<String> {
        self.fields.iter().map(|f| f.name.clone()).collect()
    }

    /// True if the cloud has a field `name`.
    pub fn has_field(&self, name: &str) -> bool {
        self.fields.iter().any(|f| f.name == name)
    }

    /// Every point's value of field `name` (its first element where `count` > 1), as f64.
    pub fn field_values(&self, name: &str) -> Result<Vec<f64>, CloudError> {
        let field =
            self.fields
                .iter()
                .find(|f| f.name == name)
                .ok_or_else(|| CloudError::Missing {
                    name: name.to_string(),
                    available: self.field_names(),
                })?;
        let size = datatype_size(field.datatype).ok_or_else(|| CloudError::Datatype {
            name: name.to_string(),
            datatype: field.datatype,
        })?;
        let data = &self.data.0;
        let (width, step, row) = (
            self.width as usize,
            self.point_step as usize,
            self.row_step as usize,
        );
        (0..self.point_count())
            .map(|k| {
                let at = (k / width) * row + (k % width) * step + field.offset as usize;
                data.get(at..at + size)
                    .map(|bytes| decode(field.datatype, bytes, self.is_bigendian))
                    .ok_or_else(|| CloudError::Short {
                        name: name.to_string(),
                        point: k,
                        len: data.len(),
                    })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs::field::Bytes;

    /// Two points of a big-endian float64 `t` at offset 1 behind a uint8 `k`, 9-byte steps.
    fn cloud() -> PointCloud2 {
        let field = |name: &str, offset, datatype| PointField {
            name: name.into(),
            offset,
            datatype,
            count: 1,
        };
        let mut data = Vec::new();
        for (k, t) in [(3u8, 1.5f64), (200, -2.25)] {
            data.push(k);
            data.extend_from_slice(&t.to_be_bytes());
        }
        PointCloud2 {
            width: 2,
            height: 1,
            fields: vec![
                field("k", 0, PointField::UINT8),
                field("t", 1, PointField::FLOAT64),
            ],
            is_bigendian: true,
            point_step: 9,
            row_step: 18,
            data: Bytes(data),
            ..Default::default()
        }
    }

    #[test]
    fn fields_are_read_by_name_offset_datatype_and_byte_order() {
        let c = cloud();
        assert_eq!(c.field_values("t"), Ok(vec![1.5, -2.25]));
        assert_eq!(c.field_values("k"), Ok(vec![3.0, 200.0]));
        let missing = c.field_values("temperature").unwrap_err();
        assert_eq!(
            missing.to_string(),
            "the cloud has no `temperature` field (its fields: k, t)"
        );
    }

    #[test]
    fn a_short_buffer_is_an_error_not_a_panic() {
        let mut c = cloud();
        c.data.0.truncate(12);
        assert!(matches!(
            c.field_values("t"),
            Err(CloudError::Short { point: 1, .. })
        ));
    }
}
