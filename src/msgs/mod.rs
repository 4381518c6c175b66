//! ROS 2 messages: Rust mirrors of the `.msg` files, their CDR encoding, the `ros2msg` schema
//! texts (dependencies inlined, for MCAP and Foxglove), RIHS01 type hashes (for rmw_zenoh) and
//! the iceoryx2 frame layout. The wire layer only: it knows nothing of the solver or the node
//! (conversion from domain types lives with the node, in `cosim::convert`).

pub mod cdr;
pub mod cloud;
pub mod field;
pub mod frame;
pub mod hash;
pub mod types;

use cdr::{CdrError, CdrReader, CdrWriter};
use field::RosField;

/// A `.msg` definition: full type name (`pkg/msg/Type`) and the file's text.
#[derive(Clone, Copy, Debug)]
pub struct MessageDef {
    /// Full type name, e.g. `sensor_msgs/msg/PointCloud2`.
    pub name: &'static str,
    /// The `.msg` text.
    pub text: &'static str,
}

/// A message type with a CDR encoding and a `.msg` definition.
pub trait RosMessage: RosField {
    /// Full type name, e.g. `bubbly_msgs/msg/Contours`.
    const TYPE_NAME: &'static str;
    /// The `.msg` this type mirrors.
    const DEFINITION: MessageDef;
    /// `(name, .msg type)` of each field in order, from the Rust side.
    fn fields() -> Vec<(&'static str, String)>;

    /// The message as CDR bytes, encapsulation header included.
    fn to_cdr(&self) -> Vec<u8> {
        let mut w = CdrWriter::new();
        self.write_cdr(&mut w);
        w.into_bytes()
    }

    /// Decodes CDR bytes written by any ROS 2 implementation.
    fn from_cdr(bytes: &[u8]) -> Result<Self, CdrError> {
        Self::read_cdr(&mut CdrReader::new(bytes)?)
    }

    /// The DDS type name: `bubbly_msgs::msg::dds_::Contours_`.
    fn dds_type_name() -> String {
        let (package, kind, name) = split_type_name(Self::TYPE_NAME);
        format!("{package}::{kind}::dds_::{name}_")
    }

    /// The `ros2msg` schema: this definition, then each dependency after a separator line.
    fn schema_text() -> String {
        schema_text(Self::TYPE_NAME).expect("every message type's dependencies are known")
    }

    /// The REP-2011 type hash, `RIHS01_<sha256 hex>`.
    fn type_hash() -> String {
        hash::type_hash(Self::TYPE_NAME).expect("every message type's dependencies are known")
    }
}

/// Why a `.msg` definition could not be read or described.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DefinitionError {
    /// No definition of that name is known.
    #[error("unknown message type {0}")]
    UnknownType(String),
    /// A line of a `.msg` text is not `TYPE NAME` with a known array form.
    #[error("line {line}: {problem}")]
    Syntax {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        problem: String,
    },
    /// A field's element type has no REP-2011 type id.
    #[error("field type {0} has no type id")]
    UnknownFieldType(String),
    /// The same, inside the definition of a named type.
    #[error("{type_name}: {source}")]
    In {
        /// The definition.
        type_name: String,
        /// The problem.
        source: Box<DefinitionError>,
    },
}

/// `pkg/msg/Type` → (`pkg`, `msg`, `Type`).
fn split_type_name(name: &str) -> (&str, &str, &str) {
    let mut parts = name.splitn(3, '/');
    let package = parts.next().unwrap_or_default();
    let kind = parts.next().unwrap_or_default();
    let short = parts.next().unwrap_or_default();
    (package, kind, short)
}

/// Every definition the node knows, by full type name.
pub fn definition(name: &str) -> Option<MessageDef> {
    use types::*;
    let all = [
        Time::DEFINITION,
        Duration::DEFINITION,
        Header::DEFINITION,
        ColorRgba::DEFINITION,
        Clock::DEFINITION,
        Point::DEFINITION,
        Vector3::DEFINITION,
        Quaternion::DEFINITION,
        Pose::DEFINITION,
        PointField::DEFINITION,
        PointCloud2::DEFINITION,
        CompressedImage::DEFINITION,
        UvCoordinate::DEFINITION,
        MeshFile::DEFINITION,
        Marker::DEFINITION,
        MarkerArray::DEFINITION,
        BodyEvent::DEFINITION,
        Contour::DEFINITION,
        Contours::DEFINITION,
        SeparatorMetrics::DEFINITION,
        SolverStatus::DEFINITION,
        HeaterCommand::DEFINITION,
        HeaterZone::DEFINITION,
        InflowCommand::DEFINITION,
        InletFlow::DEFINITION,
        OutletCommand::DEFINITION,
        OutletFlow::DEFINITION,
        StepRequest::DEFINITION,
        RosString::DEFINITION,
    ];
    let name = full_name(name);
    all.into_iter().find(|d| d.name == name)
}

/// `pkg/Type` or `pkg/msg/Type` → `pkg/msg/Type`.
pub fn full_name(name: &str) -> String {
    match name.split('/').count() {
        2 => name.replacen('/', "/msg/", 1),
        _ => name.to_string(),
    }
}

/// One field of a parsed `.msg`.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldSpec {
    /// Field name.
    pub name: String,
    /// Element type: a primitive (`float64`, `string`, `string<=N`) or `pkg/Type`.
    pub base: String,
    /// `None` for a single value, else the array kind.
    pub array: Option<ArrayKind>,
}

/// Array and sequence forms of a field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ArrayKind {
    /// `T[N]`.
    Fixed(usize),
    /// `T[<=N]`.
    Bounded(usize),
    /// `T[]`.
    Unbounded,
}

impl FieldSpec {
    /// The type as written in a normalised `.msg` (`geometry_msgs/Point[]`).
    pub fn type_text(&self) -> String {
        match self.array {
            None => self.base.clone(),
            Some(ArrayKind::Fixed(n)) => format!("{}[{n}]", self.base),
            Some(ArrayKind::Bounded(n)) => format!("{}[<={n}]", self.base),
            Some(ArrayKind::Unbounded) => format!("{}[]", self.base),
        }
    }

    /// True if the element type is another message.
    pub fn is_nested(&self) -> bool {
        self.base.contains('/')
    }
}

const PRIMITIVES: [&str; 17] = [
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string", "wstring", "float", "double",
];

/// Parses the fields of a `.msg` text (constants and comments skipped); nested types are
/// resolved to `pkg/Type`, same-package names getting `package`.
pub fn parse_fields(text: &str, package: &str) -> Result<Vec<FieldSpec>, DefinitionError> {
    let mut fields = Vec::new();
    for (number, raw) in text.lines().enumerate() {
        let syntax = |problem: String| DefinitionError::Syntax {
            line: number + 1,
            problem,
        };
        let line = raw.split('#').next().unwrap_or_default().trim();
        if line.is_empty() {
            continue;
        }
        let mut tokens = line.split_whitespace();
        let (Some(ty), Some(name)) = (tokens.next(), tokens.next()) else {
            return Err(syntax(format!("`{raw}` is not `TYPE NAME`")));
        };
        if name.contains('=') || tokens.clone().next().is_some_and(|t| t.starts_with('=')) {
            continue; // a constant
        }
        let (base, array) = match ty.find('[') {
            None => (ty, None),
            Some(k) => {
                let inner = ty[k + 1..].trim_end_matches(']');
                let kind = if inner.is_empty() {
                    ArrayKind::Unbounded
                } else if let Some(n) = inner.strip_prefix("<=") {
                    ArrayKind::Bounded(
                        n.parse()
                            .map_err(|_| syntax(format!("bad bound in `{ty}`")))?,
                    )
                } else {
                    ArrayKind::Fixed(
                        inner
                            .parse()
                            .map_err(|_| syntax(format!("bad size in `{ty}`")))?,
                    )
                };
                (&ty[..k], Some(kind))
            }
        };
        let primitive = base.split("<=").next().unwrap_or(base);
        let base = if PRIMITIVES.contains(&primitive) || base.contains('/') {
            base.to_string()
        } else if base == "Header" {
            "std_msgs/Header".to_string()
        } else {
            format!("{package}/{base}")
        };
        fields.push(FieldSpec {
            name: name.to_string(),
            base,
            array,
        });
    }
    Ok(fields)
}

/// The fields of a known definition.
pub fn fields_of(name: &str) -> Result<Vec<FieldSpec>, DefinitionError> {
    let def = definition(name).ok_or_else(|| DefinitionError::UnknownType(name.into()))?;
    let (package, _, _) = split_type_name(def.name);
    parse_fields(def.text, package).map_err(|e| DefinitionError::In {
        type_name: def.name.into(),
        source: Box::new(e),
    })
}

/// Every message type `name` depends on, directly or not, sorted by name.
pub fn dependencies(name: &str) -> Result<Vec<String>, DefinitionError> {
    let mut found = std::collections::BTreeSet::new();
    let mut todo = vec![full_name(name)];
    while let Some(current) = todo.pop() {
        for f in fields_of(&current)? {
            if f.is_nested() {
                let dep = full_name(&f.base);
                if found.insert(dep.clone()) {
                    todo.push(dep);
                }
            }
        }
    }
    Ok(found.into_iter().collect())
}

/// The `ros2msg` schema text of `name`: its definition, then for each dependency a line of
/// 80 `=`, `MSG: pkg/Type` and that definition (the layout rosbag2 and Foxglove read).
pub fn schema_text(name: &str) -> Result<String, DefinitionError> {
    let def = definition(name).ok_or_else(|| DefinitionError::UnknownType(name.into()))?;
    let mut out = def.text.trim_end().to_string();
    out.push('\n');
    for dep in dependencies(name)? {
        let d = definition(&dep).ok_or_else(|| DefinitionError::UnknownType(dep.clone()))?;
        out.push_str(&"=".repeat(80));
        out.push('\n');
        out.push_str(&format!("MSG: {}\n", dep.replacen("/msg/", "/", 1)));
        out.push_str(d.text.trim_end());
        out.push('\n');
    }
    Ok(out)
}
