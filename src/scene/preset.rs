//! Presets (`--preset fast|balanced|accurate|FILE`): named sets of numerical choices, each a
//! partial scene table applied as `--set` overrides before the command line's own (which
//! win). The shipped ones are chosen from measured studies (README, *Presets*) and built
//! into the binary; a file path gives one of your own.

use super::SceneError;

/// The shipped presets: name and text (`config/presets/NAME.toml`).
pub const SHIPPED: [(&str, &str); 3] = [
    ("fast", include_str!("../../config/presets/fast.toml")),
    (
        "balanced",
        include_str!("../../config/presets/balanced.toml"),
    ),
    (
        "accurate",
        include_str!("../../config/presets/accurate.toml"),
    ),
];

/// The `KEY=VALUE` overrides of the preset `name` (a shipped name, else a file path).
pub fn overrides(name: &str) -> Result<Vec<String>, SceneError> {
    let fail = |reason: String| SceneError::Preset {
        name: name.to_string(),
        reason,
    };
    let text = match SHIPPED.iter().find(|(n, _)| *n == name) {
        Some((_, text)) => text.to_string(),
        None => std::fs::read_to_string(name).map_err(|e| {
            let names: Vec<&str> = SHIPPED.iter().map(|(n, _)| *n).collect();
            fail(format!(
                "not a shipped preset ({}) nor a readable file: {e}",
                names.join(", ")
            ))
        })?,
    };
    let table: toml::Table = text.parse().map_err(|e| fail(format!("{e}")))?;
    let mut out = Vec::new();
    flatten("", &table, &mut out);
    Ok(out)
}

/// `a.b = v` for every leaf of `table` under `prefix` (arrays stay whole values).
fn flatten(prefix: &str, table: &toml::Table, out: &mut Vec<String>) {
    for (key, value) in table {
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        match value {
            toml::Value::Table(t) => flatten(&path, t, out),
            other => out.push(format!("{path}={other}")),
        }
    }
}

/// `preset` (if any) then `overrides`: what a command applies to its scene.
pub fn with_overrides(preset: Option<&str>, set: &[String]) -> Result<Vec<String>, SceneError> {
    let mut all = match preset {
        Some(name) => overrides(name)?,
        None => Vec::new(),
    };
    all.extend(set.iter().cloned());
    Ok(all)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_shipped_preset_applies_to_a_shipped_scene() {
        for (name, _) in SHIPPED {
            let set = overrides(name).unwrap();
            let scene = crate::Scene::load(
                std::path::Path::new(concat!(
                    env!("CARGO_MANIFEST_DIR"),
                    "/config/scenes/hysing1.toml"
                )),
                &set,
            );
            assert!(scene.is_ok(), "{name}: {:?}", scene.err());
        }
    }

    #[test]
    fn a_preset_is_flattened_to_overrides_and_the_command_line_comes_after() {
        let mut out = Vec::new();
        flatten(
            "",
            &"[numerics]\nh_over_dx = 1.6\nkernel = \"gaussian\"\n"
                .parse()
                .unwrap(),
            &mut out,
        );
        assert_eq!(
            out,
            ["numerics.h_over_dx=1.6", "numerics.kernel=\"gaussian\""]
        );
        let all = with_overrides(Some("fast"), &["numerics.dx=0.02".into()]).unwrap();
        assert_eq!(all.last().unwrap(), "numerics.dx=0.02");
    }

    #[test]
    fn refinement_divides_dx_once_and_is_refused_beside_openings() {
        let scene_file = |name: &str| {
            std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join(format!("config/scenes/{name}.toml"))
        };
        let scene =
            crate::Scene::load(&scene_file("hysing1"), &["numerics.refinement=1.25".into()])
                .unwrap();
        assert_eq!(scene.numerics.dx, 0.01 / 1.25);
        assert_eq!(scene.numerics.refinement, 1.0);
        // The scene as run, read again (a checkpoint's or a recording's), is not refined twice.
        let text = toml::to_string(&scene).unwrap();
        assert!(!text.contains("refinement"), "{text}");
        let again = crate::Scene::parse(&text, "again", &[]).unwrap();
        assert_eq!(again.numerics.dx, scene.numerics.dx);
        let e = crate::Scene::load(&scene_file("channel"), &["numerics.refinement=1.25".into()])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("numerics.refinement") && e.contains("openings"),
            "{e}"
        );
        let e = crate::Scene::load(&scene_file("hysing1"), &["numerics.refinement=0".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("[0.25, 4]"), "{e}");
    }

    #[test]
    fn an_unknown_preset_names_the_shipped_ones() {
        let e = overrides("fastest").unwrap_err().to_string();
        assert!(e.contains("fast, balanced, accurate"), "{e}");
    }
}
