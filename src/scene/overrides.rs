//! `--set KEY=VALUE`: a dotted path into the scene table (numbers index arrays, e.g.
//! `body.1.circle.radius=0.3`), the value parsed as TOML, else taken as a string.

use super::SceneError;
use toml::{Table, Value};

/// Applies one `KEY=VALUE` assignment to the raw scene table.
pub fn apply(table: &mut Table, assignment: &str) -> Result<(), SceneError> {
    let fail = |reason: String| SceneError::Override {
        assignment: assignment.to_string(),
        reason,
    };
    let (key, raw) = assignment
        .split_once('=')
        .ok_or_else(|| fail("expected KEY=VALUE".into()))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(fail(format!("malformed key `{key}`")));
    }
    let value = parse_value(raw.trim());
    let segments: Vec<&str> = key.split('.').collect();
    let (last, parents) = segments.split_last().expect("non-empty key");
    let mut node = Value::Table(std::mem::take(table));
    let result = (|| {
        let mut cursor = &mut node;
        for (depth, seg) in parents.iter().enumerate() {
            let here = segments[..=depth].join(".");
            cursor = match cursor {
                Value::Table(t) => t
                    .entry(seg.to_string())
                    .or_insert_with(|| Value::Table(Table::new())),
                Value::Array(a) => {
                    let idx: usize = seg
                        .parse()
                        .map_err(|_| fail(format!("`{here}`: `{seg}` is not an array index")))?;
                    let len = a.len();
                    a.get_mut(idx).ok_or_else(|| {
                        fail(format!(
                            "`{here}`: index {idx} out of range (array has {len})"
                        ))
                    })?
                }
                _ => {
                    return Err(fail(format!(
                        "`{}` is a value, not a table",
                        segments[..depth].join(".")
                    )));
                }
            };
        }
        match cursor {
            Value::Table(t) => {
                t.insert(last.to_string(), value);
                Ok(())
            }
            Value::Array(a) => {
                let idx: usize = last
                    .parse()
                    .map_err(|_| fail(format!("`{last}` is not an array index")))?;
                let len = a.len();
                *a.get_mut(idx)
                    .ok_or_else(|| fail(format!("index {idx} out of range (array has {len})")))? =
                    value;
                Ok(())
            }
            _ => Err(fail(format!(
                "`{}` is a value, not a table",
                parents.join(".")
            ))),
        }
    })();
    if let Value::Table(t) = node {
        *table = t;
    }
    result
}

/// `0.5`, `true`, `[1, 2]`, `"text"` parse as TOML; anything else is a bare string.
fn parse_value(raw: &str) -> Value {
    toml::from_str::<Table>(&format!("v = {raw}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| Value::String(raw.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_nested_and_indexed_values() {
        let mut t: Table =
            toml::from_str("[numerics]\ndx = 1.0\n[[body]]\nphase = \"a\"\n").unwrap();
        apply(&mut t, "numerics.dx=0.5").unwrap();
        apply(&mut t, "numerics.kernel=wendland_c2").unwrap();
        apply(&mut t, "body.0.phase=\"b\"").unwrap();
        apply(&mut t, "gravity.acceleration=[0, -9.8]").unwrap();
        assert_eq!(t["numerics"]["dx"].as_float(), Some(0.5));
        assert_eq!(t["numerics"]["kernel"].as_str(), Some("wendland_c2"));
        assert_eq!(t["body"][0]["phase"].as_str(), Some("b"));
        assert_eq!(t["gravity"]["acceleration"][1].as_float(), Some(-9.8));
        let err = apply(&mut t, "numerics.dx.x=1").unwrap_err().to_string();
        assert!(err.contains("numerics.dx"), "{err}");
        assert!(
            apply(&mut t, "body.3.phase=a")
                .unwrap_err()
                .to_string()
                .contains("out of range")
        );
        assert!(apply(&mut t, "nokey").is_err());
    }
}
