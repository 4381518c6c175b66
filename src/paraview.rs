//! `bubbly export --vtk`: a recording's particle clouds and contours as a ParaView time
//! series, for users who post-process PySPH, DualSPHysics or SPHinXsys runs in ParaView.
//!
//! Each cloud becomes one PolyData file of vertices, `particles_NNNNN.vtp`: every field the
//! cloud carries is a point array of its own type (`vx`, `vy`, `vz` joined into the vector
//! `velocity`). Each contours message becomes `contours_NNNNN.vtp`: one closed line a body,
//! with its id, phase (the cloud's numbering), area, equivalent diameter, circularity,
//! centroid and velocity as cell arrays. `particles.pvd` and `contours.pvd` list the files
//! with their simulation times, so ParaView opens each as one time series. The files are
//! VTK XML written by `vtkio`, binary inline (base64), uncompressed.

use crate::msgs::RosMessage;
use crate::msgs::cdr::CdrError;
use crate::msgs::cloud::CloudError;
use crate::msgs::types::{Contours, PointCloud2, PointField};
use crate::record::read::{
    Messages, ReadError, SCENE_ATTACHMENT, attachments_of, scene_phase_names,
};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use thiserror::Error;
use vtkio::model::{
    Attribute, Attributes, ByteOrder, DataSet, IOBuffer, PolyDataPiece, Version, VertexNumbers, Vtk,
};

/// Why a recording could not be exported.
#[derive(Debug, Error)]
pub enum VtkError {
    /// Reading the recording.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// A message that does not decode.
    #[error("{topic} at t = {time} s does not decode: {cause}")]
    Decode {
        /// Its topic.
        topic: String,
        /// Its log time in s.
        time: f64,
        /// Cause.
        cause: CdrError,
    },
    /// A cloud field that cannot be read.
    #[error("the cloud at t = {time} s: {cause}")]
    Field {
        /// The cloud's stamp in s.
        time: f64,
        /// Cause.
        cause: CloudError,
    },
    /// No particle cloud in the recording.
    #[error("{0} holds no particle cloud (sensor_msgs/msg/PointCloud2)")]
    NoCloud(PathBuf),
    /// Creating the directory or writing a file.
    #[error("cannot write {path}: {cause}")]
    Write {
        /// The file or directory.
        path: PathBuf,
        /// Cause.
        cause: String,
    },
}

/// What an export wrote.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct VtkReport {
    /// The directory written to.
    pub dir: PathBuf,
    /// The cloud topic exported (the recording's first).
    pub topic: String,
    /// Cloud files written (`particles_NNNNN.vtp`).
    pub clouds: usize,
    /// Contour files written (`contours_NNNNN.vtp`).
    pub contours: usize,
    /// The point arrays of the last cloud.
    pub fields: Vec<String>,
    /// Simulation times of the first and the last cloud in s.
    pub span: (f64, f64),
}

/// One time series being written: its files and their times, for the `.pvd`.
struct Series {
    stem: &'static str,
    entries: Vec<(f64, String)>,
}

impl Series {
    fn new(stem: &'static str) -> Series {
        Series {
            stem,
            entries: Vec::new(),
        }
    }

    /// Writes `vtk` as the series' next file, stamped `time`.
    fn push(&mut self, dir: &Path, time: f64, vtk: Vtk) -> Result<(), VtkError> {
        // The directory comes with the first file: a file that is no recording leaves none.
        std::fs::create_dir_all(dir).map_err(|e| VtkError::Write {
            path: dir.to_path_buf(),
            cause: e.to_string(),
        })?;
        let name = format!("{}_{:05}.vtp", self.stem, self.entries.len());
        let path = dir.join(&name);
        vtk.export(&path).map_err(|e| VtkError::Write {
            path: path.clone(),
            cause: e.to_string(),
        })?;
        self.entries.push((time, name));
        Ok(())
    }

    /// Writes `<stem>.pvd` (none for an empty series).
    fn finish(&self, dir: &Path) -> Result<(), VtkError> {
        if self.entries.is_empty() {
            return Ok(());
        }
        let mut xml = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" \
             byte_order=\"LittleEndian\">\n  <Collection>\n",
        );
        for (time, file) in &self.entries {
            let _ = writeln!(
                xml,
                "    <DataSet timestep=\"{time}\" group=\"\" part=\"0\" file=\"{file}\"/>"
            );
        }
        xml.push_str("  </Collection>\n</VTKFile>\n");
        let path = dir.join(format!("{}.pvd", self.stem));
        std::fs::write(&path, xml).map_err(|e| VtkError::Write {
            path,
            cause: e.to_string(),
        })
    }
}

/// Writes every cloud of the recording's first cloud topic, and the contours of the same
/// node, into `dir` (created with the first file) as a ParaView time series.
pub fn export_vtk(recording: &Path, dir: &Path) -> Result<VtkReport, VtkError> {
    let scene = attachments_of(recording, &[SCENE_ATTACHMENT])
        .pop()
        .flatten();
    let phases = scene_phases(scene.as_deref());
    let mut report = VtkReport {
        dir: dir.to_path_buf(),
        ..VtkReport::default()
    };
    let (mut clouds, mut contours) = (Series::new("particles"), Series::new("contours"));
    let mut contours_topic = None;
    for message in Messages::open(recording)? {
        let message = message?;
        let decode_err = |cause| VtkError::Decode {
            topic: message.topic.clone(),
            time: message.log_time as f64 / 1e9,
            cause,
        };
        match message.schema.as_deref() {
            Some(PointCloud2::TYPE_NAME) => {
                if report.topic.is_empty() {
                    // The node's contours are `<namespace>/contours` beside its particles.
                    let namespace = message.topic.rsplit_once('/').map_or("", |(ns, _)| ns);
                    contours_topic = Some(format!("{namespace}/contours"));
                    report.topic = message.topic.clone();
                } else if message.topic != report.topic {
                    continue;
                }
                let cloud = PointCloud2::from_cdr(&message.data).map_err(decode_err)?;
                let time = cloud.header.stamp.seconds();
                let (vtk, fields) =
                    cloud_vtk(&cloud).map_err(|cause| VtkError::Field { time, cause })?;
                clouds.push(dir, time, vtk)?;
                report.fields = fields;
                report.span.1 = time;
                if report.clouds == 0 {
                    report.span.0 = time;
                }
                report.clouds += 1;
            }
            Some(Contours::TYPE_NAME) if contours_topic.as_deref() == Some(&message.topic) => {
                let bodies = Contours::from_cdr(&message.data).map_err(decode_err)?;
                let time = bodies.header.stamp.seconds();
                contours.push(dir, time, contours_vtk(&bodies, &phases))?;
                report.contours += 1;
            }
            _ => {}
        }
    }
    if report.clouds == 0 {
        return Err(VtkError::NoCloud(recording.to_path_buf()));
    }
    clouds.finish(dir)?;
    contours.finish(dir)?;
    Ok(report)
}

/// The phase names of a scene's text in the solver's numbering (none without a scene).
fn scene_phases(text: Option<&str>) -> Vec<String> {
    text.and_then(|t| t.parse::<toml::Table>().ok())
        .map_or_else(Vec::new, |table| scene_phase_names(&table))
}

/// A PolyData file of the given points, cells and arrays.
fn poly_data(points: Vec<f32>, cells: CellsOf, data: Attributes) -> Vtk {
    let numbers = |connectivity: Vec<u64>, offsets: Vec<u64>| {
        Some(VertexNumbers::XML {
            connectivity,
            offsets,
        })
    };
    let (verts, lines) = match cells {
        CellsOf::Verts(n) => (numbers((0..n).collect(), (1..=n).collect()), None),
        CellsOf::Lines(c, o) => (None, numbers(c, o)),
    };
    Vtk {
        version: Version::new_xml(1, 0),
        title: String::new(),
        byte_order: ByteOrder::LittleEndian,
        file_path: None,
        data: DataSet::inline(PolyDataPiece {
            points: IOBuffer::F32(points),
            verts,
            lines,
            polys: None,
            strips: None,
            data,
        }),
    }
}

/// The cells of a PolyData file.
enum CellsOf {
    /// One vertex a point, for `n` points.
    Verts(u64),
    /// Lines: connectivity and end offsets.
    Lines(Vec<u64>, Vec<u64>),
}

/// The cloud as vertices with one point array a field, and the arrays' names.
fn cloud_vtk(cloud: &PointCloud2) -> Result<(Vtk, Vec<String>), CloudError> {
    let n = cloud.point_count();
    let column = |name: &str| -> Result<Vec<f64>, CloudError> {
        if cloud.has_field(name) {
            cloud.field_values(name)
        } else {
            Ok(vec![0.0; n])
        }
    };
    let (x, y, z) = (
        cloud.field_values("x")?,
        cloud.field_values("y")?,
        column("z")?,
    );
    let points = (0..n)
        .flat_map(|i| [x[i] as f32, y[i] as f32, z[i] as f32])
        .collect();
    let mut arrays = Vec::new();
    let mut names = Vec::new();
    if cloud.has_field("vx") && cloud.has_field("vy") {
        let (vx, vy, vz) = (column("vx")?, column("vy")?, column("vz")?);
        let v: Vec<f32> = (0..n)
            .flat_map(|i| [vx[i] as f32, vy[i] as f32, vz[i] as f32])
            .collect();
        arrays.push(Attribute::vectors("velocity").with_data(v));
        names.push("velocity".to_string());
    }
    let joined = ["x", "y", "z", "vx", "vy", "vz"];
    for field in cloud
        .fields
        .iter()
        .filter(|f| !joined.contains(&f.name.as_str()))
    {
        let values = cloud.field_values(&field.name)?;
        arrays.push(Attribute::scalars(&field.name, 1).with_data(typed(field.datatype, values)));
        names.push(field.name.clone());
    }
    let data = Attributes {
        point: arrays,
        cell: Vec::new(),
    };
    Ok((poly_data(points, CellsOf::Verts(n as u64), data), names))
}

/// `values` back in the cloud field's own type (each value came from that type, so the
/// round trip through f64 is exact).
fn typed(datatype: u8, values: Vec<f64>) -> IOBuffer {
    match datatype {
        PointField::INT8 => values.into_iter().map(|v| v as i8).collect(),
        PointField::UINT8 => values.into_iter().map(|v| v as u8).collect(),
        PointField::INT16 => values.into_iter().map(|v| v as i16).collect(),
        PointField::UINT16 => values.into_iter().map(|v| v as u16).collect(),
        PointField::INT32 => values.into_iter().map(|v| v as i32).collect(),
        PointField::UINT32 => values.into_iter().map(|v| v as u32).collect(),
        PointField::FLOAT32 => values.into_iter().map(|v| v as f32).collect(),
        _ => IOBuffer::F64(values),
    }
}

/// Every contour as one closed line, with its measures as cell arrays. `phase` numbers the
/// phase as the cloud does, from the scene's names (left out when the recording holds no
/// scene, or names a phase the scene lacks).
fn contours_vtk(bodies: &Contours, phases: &[String]) -> Vtk {
    let mut points = Vec::new();
    let (mut connectivity, mut offsets) = (Vec::new(), Vec::new());
    for contour in &bodies.contours {
        let first = (points.len() / 3) as u64;
        for p in &contour.points {
            points.extend([p.x as f32, p.y as f32, p.z as f32]);
        }
        let count = contour.points.len() as u64;
        connectivity.extend(first..first + count);
        if count > 0 {
            connectivity.push(first);
        }
        offsets.push(connectivity.len() as u64);
    }
    let each = |f: fn(&crate::msgs::types::Contour) -> f64| -> Vec<f64> {
        bodies.contours.iter().map(f).collect()
    };
    let vector = |f: fn(&crate::msgs::types::Contour) -> [f64; 3]| -> Vec<f64> {
        bodies.contours.iter().flat_map(f).collect()
    };
    let ids: Vec<u32> = bodies.contours.iter().map(|c| c.id).collect();
    let mut cell = vec![Attribute::scalars("id", 1).with_data(ids)];
    let phase: Option<Vec<u32>> = bodies
        .contours
        .iter()
        .map(|c| phases.iter().position(|p| *p == c.phase).map(|k| k as u32))
        .collect();
    if let Some(phase) = phase {
        cell.push(Attribute::scalars("phase", 1).with_data(phase));
    }
    cell.extend([
        Attribute::scalars("area", 1).with_data(each(|c| c.area)),
        Attribute::scalars("equivalent_diameter", 1).with_data(each(|c| c.equivalent_diameter)),
        Attribute::scalars("circularity", 1).with_data(each(|c| c.circularity)),
        Attribute::vectors("centroid")
            .with_data(vector(|c| [c.centroid.x, c.centroid.y, c.centroid.z])),
        Attribute::vectors("velocity")
            .with_data(vector(|c| [c.velocity.x, c.velocity.y, c.velocity.z])),
    ]);
    let data = Attributes {
        point: Vec::new(),
        cell,
    };
    poly_data(points, CellsOf::Lines(connectivity, offsets), data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scene_phases_are_numbered_alphabetically() {
        let text = "[phase.water]\ndensity = 1000.0\n[phase.gas]\ndensity = 1.0\n";
        assert_eq!(scene_phases(Some(text)), ["gas", "water"]);
        assert!(scene_phases(None).is_empty());
    }
}
