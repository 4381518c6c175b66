//! REP-2011 type hashes (`RIHS01_…`): SHA-256 of the type description as JSON, the way
//! rosidl computes it, so that rmw_zenoh peers accept our topics' key expressions.

use super::{ArrayKind, DefinitionError, FieldSpec, dependencies, fields_of, full_name};
use sha2::{Digest, Sha256};

/// `type_id` of a field's element type (type_description_interfaces/FieldType).
fn element_type_id(base: &str) -> Result<u8, DefinitionError> {
    if base.contains('/') {
        return Ok(1);
    }
    if let Some((kind, _)) = base.split_once("<=") {
        return match kind {
            "string" => Ok(21),
            "wstring" => Ok(22),
            _ => Err(DefinitionError::UnknownFieldType(base.into())),
        };
    }
    Ok(match base {
        "int8" => 2,
        "uint8" | "char" => 3,
        "int16" => 4,
        "uint16" => 5,
        "int32" => 6,
        "uint32" => 7,
        "int64" => 8,
        "uint64" => 9,
        "float32" | "float" => 10,
        "float64" | "double" => 11,
        "bool" => 15,
        "byte" => 16,
        "string" => 17,
        "wstring" => 18,
        other => return Err(DefinitionError::UnknownFieldType(other.into())),
    })
}

/// The JSON of one field, in rosidl's key order.
fn field_json(f: &FieldSpec) -> Result<String, DefinitionError> {
    let element = element_type_id(&f.base)?;
    let (offset, capacity) = match f.array {
        None => (0, 0),
        Some(ArrayKind::Fixed(n)) => (48, n),
        Some(ArrayKind::Bounded(n)) => (96, n),
        Some(ArrayKind::Unbounded) => (144, 0),
    };
    let string_capacity = f.base.split_once("<=").map_or(Ok(0), |(_, n)| {
        n.parse::<usize>()
            .map_err(|_| DefinitionError::UnknownFieldType(f.base.clone()))
    })?;
    let nested = if f.is_nested() {
        full_name(&f.base)
    } else {
        String::new()
    };
    Ok(format!(
        "{{\"name\": \"{}\", \"type\": {{\"type_id\": {}, \"capacity\": {capacity}, \
         \"string_capacity\": {string_capacity}, \"nested_type_name\": \"{nested}\"}}}}",
        f.name,
        element + offset,
    ))
}

/// The JSON of one individual type description.
fn description_json(name: &str) -> Result<String, DefinitionError> {
    let fields = fields_of(name)?;
    let fields = if fields.is_empty() {
        // rosidl gives an empty message one placeholder member.
        vec![FieldSpec {
            name: "structure_needs_at_least_one_member".into(),
            base: "uint8".into(),
            array: None,
        }]
    } else {
        fields
    };
    let fields: Vec<String> = fields.iter().map(field_json).collect::<Result<_, _>>()?;
    Ok(format!(
        "{{\"type_name\": \"{}\", \"fields\": [{}]}}",
        full_name(name),
        fields.join(", ")
    ))
}

/// The hashed JSON text of `name`'s type description (exposed for tests).
pub fn hashed_json(name: &str) -> Result<String, DefinitionError> {
    let referenced: Vec<String> = dependencies(name)?
        .iter()
        .map(|d| description_json(d))
        .collect::<Result<_, _>>()?;
    Ok(format!(
        "{{\"type_description\": {}, \"referenced_type_descriptions\": [{}]}}",
        description_json(name)?,
        referenced.join(", ")
    ))
}

/// `RIHS01_<hex>` of a known message type.
pub fn type_hash(name: &str) -> Result<String, DefinitionError> {
    let digest = Sha256::digest(hashed_json(name)?.as_bytes());
    let hex: String = digest.iter().map(|b| format!("{b:02x}")).collect();
    Ok(format!("RIHS01_{hex}"))
}
