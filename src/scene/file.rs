//! Reading scene files: TOML text to a validated [`Scene`].

use super::Scene;
use crate::{Error, Result};
use std::path::Path;

/// Reads, parses and validates the scene at `path`.
pub fn load(path: &Path) -> Result<Scene> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        Error::scene(
            Some(path.to_path_buf()),
            format!(
                "not UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
        )
    })?;
    parse(&text, Some(path))
}

/// Parses and validates scene text. `file` is used in errors and to resolve OBJ paths.
pub fn parse(text: &str, file: Option<&Path>) -> Result<Scene> {
    let mut scene: Scene = toml::from_str(text).map_err(|e| {
        let (line, column) = match e.span() {
            Some(span) => {
                let (l, c) = line_column(text, span.start);
                (Some(l), Some(c))
            }
            None => (None, None),
        };
        Error::Scene {
            file: file.map(Path::to_path_buf),
            line,
            column,
            message: one_line(e.message()),
        }
    })?;
    scene.file = file.map(Path::to_path_buf);
    scene.base_dir = file
        .and_then(Path::parent)
        .map(Path::to_path_buf)
        .unwrap_or_default();
    scene.validate()?;
    Ok(scene)
}

/// Deserializes and validates a scene from a TOML table held in memory.
pub fn from_value(value: toml::Value, base_dir: &Path) -> Result<Scene> {
    if !value.is_table() {
        return Err(Error::scene(
            None,
            format!("a scene is a table of keys (got {})", value.type_str()),
        ));
    }
    let mut scene: Scene = value
        .try_into()
        .map_err(|e: toml::de::Error| Error::scene(None, one_line(e.message())))?;
    scene.base_dir = base_dir.to_path_buf();
    scene.validate()?;
    Ok(scene)
}

/// 1-based line and column (in characters) of a byte offset.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() + 1;
    (line, column)
}

fn one_line(message: &str) -> String {
    message.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        parse(text, Some(Path::new("s.toml")))
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn unknown_key_is_named_with_its_line() {
        let e = err("[output]\nwidth = 10\nwidht = 3\n");
        assert!(e.starts_with("s.toml:3:"), "{e}");
        assert!(e.contains("widht"), "{e}");
    }

    #[test]
    fn unknown_light_type_is_named() {
        let e = err("[[light]]\ntype = \"area\"\n");
        assert!(e.contains("area"), "{e}");
        assert!(e.starts_with("s.toml:"), "{e}");
    }

    #[test]
    fn syntax_error_has_line_and_column() {
        let e = err("[camera]\nnear = = 3\n");
        assert!(e.starts_with("s.toml:2:"), "{e}");
    }

    #[test]
    fn missing_mesh_is_reported() {
        let e = err("[[object]]\nshading = \"flat\"\n");
        assert!(e.contains("mesh"), "{e}");
    }

    #[test]
    fn empty_text_is_the_default_scene_format() {
        let s = parse("", None).unwrap();
        assert_eq!(s.output.width, 640);
        assert_eq!(s.output.height, 480);
        assert!(s.lights.is_empty() && s.objects.is_empty());
    }

    #[test]
    fn a_table_in_memory_is_read_as_its_text_would_be() {
        let text = "[output]\nwidth = 12\nheight = 8\n[[object]]\nmesh = \"cube\"\n";
        let value: toml::Value = toml::from_str(text).unwrap();
        let scene = from_value(value, Path::new("meshes")).unwrap();
        let mut from_text = parse(text, None).unwrap();
        from_text.base_dir = "meshes".into();
        assert_eq!(scene, from_text);
        let bad: toml::Value = toml::from_str("[output]\nwidht = 3\n").unwrap();
        let e = from_value(bad, Path::new("")).unwrap_err().to_string();
        assert!(e.contains("widht"), "{e}");
        let e = from_value(toml::Value::Integer(3), Path::new(""))
            .unwrap_err()
            .to_string();
        assert!(e.contains("(got integer)"), "{e}");
    }

    #[test]
    fn line_column_counts_from_one() {
        assert_eq!(line_column("ab\ncd", 0), (1, 1));
        assert_eq!(line_column("ab\ncd", 4), (2, 2));
    }
}
