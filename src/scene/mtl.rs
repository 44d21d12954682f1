//! Wavefront MTL material libraries through tobj, read as the classic model sees them.
//!
//! An MTL material *is* the classic illumination model: `Ka`, `Kd`, `Ks`, `Ns` and `illum`
//! 0 (a constant colour), 1 (ambient and diffuse) or 2 (and specular). Everything else an
//! MTL file can say (`d`, `Tr`, `Ke`, `Ni`, texture maps, PBR extensions) is outside the
//! model: it is kept by name so `--explain` can list it as ignored, and does not change
//! the image.

use super::file_material::{FileMaterial, MapKind, TextureMap};
use super::lines::{Counted, Line};
use crate::{Error, Result};
use std::io::BufRead;
use std::path::Path;

/// The largest MTL file sheen reads: material libraries are a few kilobytes; the bound only
/// keeps a stray file from exhausting memory.
pub const MAX_MTL_BYTES: u64 = 16 << 20;

/// Reads the MTL library at `path`.
pub fn load(path: &Path) -> Result<Vec<FileMaterial>> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let len = file.metadata().map_err(|e| Error::io(path, e))?.len();
    if len > MAX_MTL_BYTES {
        return Err(Error::mesh(
            path,
            None,
            format!(
                "{len} bytes is larger than the {} MiB sheen reads for a material library",
                MAX_MTL_BYTES >> 20
            ),
        ));
    }
    parse(&mut std::io::BufReader::new(file), path)
}

/// Parses MTL text from `reader`; `path` names it in errors.
pub fn parse(reader: &mut impl BufRead, path: &Path) -> Result<Vec<FileMaterial>> {
    // Where each material starts, for errors in its values.
    let mut starts: Vec<(String, usize)> = Vec::new();
    // Lines tobj cannot take are mended or refused here first: a colour with one value
    // (the spec's shorthand for three equal ones) would panic in tobj, and one with two is
    // no colour at all.
    let mut lines = Counted::new(reader, |line: &mut Line<'_>| {
        // A byte-order mark would hide the first line's keyword from tobj, as in an OBJ.
        let text = match line.text.strip_prefix('\u{feff}') {
            Some(rest) if line.number == 1 => {
                *line.replace = Some(rest.to_string());
                rest
            }
            _ => line.text,
        };
        let mut words = text.split_whitespace();
        let key = words.next().unwrap_or("");
        if key == "newmtl" {
            starts.push((text.trim()[6..].trim().to_string(), line.number));
        }
        if !matches!(key, "Ka" | "Kd" | "Ks" | "Ke") {
            return Ok(());
        }
        let values: Vec<&str> = words.collect();
        match values.len() {
            1 => {
                let v = values[0];
                *line.replace = Some(format!("{key} {v} {v} {v}\n"));
                Ok(())
            }
            2 => Err(format!("{key} has two values; a colour has one or three")),
            _ => Ok(()),
        }
    });
    let loaded = tobj::load_mtl_buf(&mut lines);
    let refused = lines.refused();
    let stopped_at = lines.line();
    drop(lines);
    if let Some((line, message)) = refused {
        return Err(Error::mesh(path, Some(line), message));
    }
    let (materials, _) = loaded.map_err(|e| {
        Error::mesh(
            path,
            Some(stopped_at),
            format!("not a usable MTL file ({e}); `materials = \"scene\"` ignores it"),
        )
    })?;
    materials
        .into_iter()
        .map(|m| {
            let line = starts.iter().find(|(n, _)| *n == m.name).map(|s| s.1);
            convert(m, path, line)
        })
        .collect()
}

/// The classic part of a tobj material, checked; `line` is its `newmtl` line.
fn convert(m: tobj::Material, path: &Path, line: Option<usize>) -> Result<FileMaterial> {
    let mut out = FileMaterial {
        name: m.name.clone(),
        illum: m.illumination_model,
        ..FileMaterial::default()
    };
    let name = &m.name;
    let fail = |message: String| Error::mesh(path, line, format!("material {name:?}: {message}"));
    for (key, value, slot) in [
        ("Ka", m.ambient, &mut out.ka),
        ("Kd", m.diffuse, &mut out.kd),
        ("Ks", m.specular, &mut out.ks),
    ] {
        let Some(v) = value else { continue };
        if !v.iter().all(|x| x.is_finite()) {
            return Err(fail(format!("{key} {v:?} is not finite")));
        }
        let clamped = v.map(|x| x.clamp(0.0, 1.0));
        if clamped != v {
            out.notes.push(format!(
                "material {name:?}: {key} {v:?} clamped to {clamped:?} (reflectivities are 0 ..= 1)"
            ));
        }
        *slot = Some(clamped);
    }
    if let Some(n) = m.shininess {
        if !n.is_finite() {
            return Err(fail(format!("Ns {n} is not finite")));
        }
        if n < 0.0 {
            out.notes
                .push(format!("material {name:?}: Ns {n} raised to 0"));
        }
        out.shininess = Some(n.max(0.0));
    }
    if let Some(i) = m.illumination_model {
        if i > 2 {
            out.notes.push(format!(
                "material {name:?}: illum {i} drawn as illum 2 (reflection, refraction and \
                 transparency are outside the classic model)"
            ));
        }
    }
    let dir = path.parent().unwrap_or(Path::new(""));
    // `norm` is no statement tobj knows: it keeps it among the unknown ones.
    for (kind, key, rest) in [
        (MapKind::Ka, "map_Ka", m.ambient_texture.as_ref()),
        (MapKind::Kd, "map_Kd", m.diffuse_texture.as_ref()),
        (MapKind::Ks, "map_Ks", m.specular_texture.as_ref()),
        (MapKind::Ns, "map_Ns", m.shininess_texture.as_ref()),
        (MapKind::D, "map_d", m.dissolve_texture.as_ref()),
        (MapKind::Normal, "map_Bump", m.normal_texture.as_ref()),
        (MapKind::Normal, "norm", m.unknown_param.get("norm")),
    ] {
        let Some(rest) = rest else { continue };
        let (map, skipped) =
            parse_map(rest, dir).map_err(|message| fail(format!("{key} {rest:?}: {message}")))?;
        if !skipped.is_empty() {
            out.notes.push(format!(
                "material {name:?}: {key} options ignored: {}",
                skipped.join(" ")
            ));
        }
        out.maps[kind as usize] = Some(map);
    }
    let mut ignored: Vec<String> = Vec::new();
    for (key, present) in [
        ("Ke", m.emissive.is_some()),
        ("d", m.dissolve.is_some()),
        ("Ni", m.optical_density.is_some()),
    ] {
        if present {
            ignored.push(key.to_string());
        }
    }
    ignored.extend(m.unknown_param.keys().filter(|k| *k != "norm").cloned());
    ignored.sort();
    ignored.dedup();
    out.ignored = ignored;
    Ok(out)
}

/// Options of a texture map statement and how many values each takes (`None`: one to
/// three numbers, as `-o`, `-s` and `-t` take).
const MAP_OPTIONS: [(&str, Option<usize>); 13] = [
    ("-blendu", Some(1)),
    ("-blendv", Some(1)),
    ("-bm", Some(1)),
    ("-boost", Some(1)),
    ("-cc", Some(1)),
    ("-clamp", Some(1)),
    ("-imfchan", Some(1)),
    ("-mm", Some(2)),
    ("-o", None),
    ("-s", None),
    ("-t", None),
    ("-texres", Some(1)),
    ("-type", Some(1)),
];

/// The map of a `map_Kd` statement's `rest` (options, then the file name, which may hold
/// spaces), its file resolved against `dir`; and the options given that sheen does not
/// read, for the notes.
fn parse_map(rest: &str, dir: &Path) -> std::result::Result<(TextureMap, Vec<String>), String> {
    let words: Vec<&str> = rest.split_whitespace().collect();
    let mut map = TextureMap {
        path: Default::default(),
        scale: [1.0, 1.0],
        offset: [0.0, 0.0],
        clamp: false,
    };
    let mut skipped = Vec::new();
    let mut i = 0;
    while let Some(&(option, count)) = words
        .get(i)
        .and_then(|w| MAP_OPTIONS.iter().find(|o| o.0 == *w))
    {
        i += 1;
        let values: Vec<&str> = match count {
            Some(n) => {
                let v = words
                    .get(i..i + n)
                    .ok_or_else(|| format!("{option} needs {n} value(s)"))?;
                v.to_vec()
            }
            None => words[i..]
                .iter()
                .take(3)
                .take_while(|w| w.parse::<f64>().is_ok())
                .copied()
                .collect(),
        };
        if values.is_empty() {
            return Err(format!("{option} needs a number"));
        }
        i += values.len();
        let numbers = || -> std::result::Result<Vec<f64>, String> {
            values
                .iter()
                .map(|v| match v.parse::<f64>() {
                    Ok(x) if x.is_finite() => Ok(x),
                    _ => Err(format!("{option} {v:?} is not a finite number")),
                })
                .collect()
        };
        match option {
            "-s" => {
                let v = numbers()?;
                map.scale = [v[0], v.get(1).copied().unwrap_or(1.0)];
            }
            "-o" => {
                let v = numbers()?;
                map.offset = [v[0], v.get(1).copied().unwrap_or(0.0)];
            }
            "-clamp" => {
                map.clamp = match values[0] {
                    "on" => true,
                    "off" => false,
                    v => return Err(format!("-clamp {v:?}: expected on or off")),
                }
            }
            _ => skipped.push(format!("{option} {}", values.join(" "))),
        }
    }
    let file = words[i.min(words.len())..].join(" ");
    if file.is_empty() {
        return Err("names no image file".into());
    }
    map.path = dir.join(file);
    Ok((map, skipped))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Illum;

    fn parse_str(s: &str) -> Result<Vec<FileMaterial>> {
        parse(&mut s.as_bytes(), Path::new("m.mtl"))
    }

    #[test]
    fn a_byte_order_mark_hides_no_material() {
        let plain = parse_str("newmtl red\nKd 1 0 0\n").unwrap();
        assert_eq!(parse_str("\u{feff}newmtl red\nKd 1 0 0\n").unwrap(), plain);
        assert_eq!(plain[0].kd, Some([1.0, 0.0, 0.0]));
        // The line after the mark is checked like any other.
        let e = parse_str("\u{feff}Kd 0.5 0.5\nnewmtl a\n").unwrap_err();
        assert!(
            e.to_string().starts_with("m.mtl:1: Kd has two values"),
            "{e}"
        );
    }

    #[test]
    fn classic_keys_map_and_the_rest_is_listed() {
        let m = parse_str(
            "newmtl a\nKa 0.1 0.2 0.3\nKd 0.4 0.5 0.6\nKs 0.7 0.8 0.9\nNs 12\nillum 2\nd 0.5\n\
             Tr 0.5\nmap_Kd a.png\nKe 1 1 1\nPr 0.3\n\nnewmtl b\nKd 0.25\nillum 0\n",
        )
        .unwrap();
        assert_eq!(m.len(), 2);
        assert_eq!(m[0].ka, Some([0.1, 0.2, 0.3]));
        assert_eq!(m[0].kd, Some([0.4, 0.5, 0.6]));
        assert_eq!(m[0].ks, Some([0.7, 0.8, 0.9]));
        assert_eq!(m[0].shininess, Some(12.0));
        assert_eq!(m[0].illum_model(), Illum::Specular);
        assert_eq!(m[0].ignored, ["Ke", "Pr", "Tr", "d"]);
        let map = m[0].maps[MapKind::Kd as usize]
            .as_ref()
            .expect("map_Kd is read");
        assert_eq!(map.path, Path::new("a.png"));
        // One value is the spec's shorthand for three.
        assert_eq!(m[1].kd, Some([0.25; 3]));
        assert_eq!(m[1].ka, None);
        assert_eq!(m[1].illum_model(), Illum::Constant);
    }

    #[test]
    fn map_options_scale_offset_and_clamp_are_read_and_the_name_may_hold_spaces() {
        let m = parse_str(
            "newmtl a\nmap_Kd -s 2 3 1 -o 0.5 -clamp on -bm 0.2 my texture.png\n\
             newmtl b\nmap_Kd -s 4 b.jpg\nmap_Bump n.png\n",
        )
        .unwrap();
        let a = m[0].maps[MapKind::Kd as usize].as_ref().unwrap();
        assert_eq!((a.scale, a.offset, a.clamp), ([2.0, 3.0], [0.5, 0.0], true));
        assert_eq!(a.path, Path::new("my texture.png"));
        assert!(
            m[0].notes.iter().any(|n| n.contains("-bm 0.2")),
            "{:?}",
            m[0].notes
        );
        let b = m[1].maps[MapKind::Kd as usize].as_ref().unwrap();
        assert_eq!(
            (b.scale, b.offset, b.clamp),
            ([4.0, 1.0], [0.0, 0.0], false)
        );
        let n = m[1].maps[MapKind::Normal as usize]
            .as_ref()
            .expect("map_Bump is read");
        assert_eq!(n.path, Path::new("n.png"));
        assert!(m[1].ignored.is_empty(), "{:?}", m[1].ignored);
        let norm = parse_str("newmtl c\nnorm -s 2 2 n2.png\nmap_Ks s.png\nmap_d -clamp on d.png\n")
            .unwrap();
        let maps = &norm[0].maps;
        assert_eq!(
            maps[MapKind::Normal as usize].as_ref().unwrap().scale,
            [2.0, 2.0]
        );
        assert_eq!(
            maps[MapKind::Ks as usize].as_ref().unwrap().path,
            Path::new("s.png")
        );
        assert!(maps[MapKind::D as usize].as_ref().unwrap().clamp);
        assert!(norm[0].ignored.is_empty(), "{:?}", norm[0].ignored);
        for (bad, says) in [
            ("map_Kd -clamp maybe a.png", "-clamp \"maybe\""),
            ("map_Kd -s", "-s needs a number"),
            ("map_Kd -o 1 2", "names no image file"),
            ("map_Kd -mm 1", "-mm needs 2 value(s)"),
        ] {
            let e = parse_str(&format!("newmtl a\n{bad}\n"))
                .unwrap_err()
                .to_string();
            assert!(
                e.contains("material \"a\": map_Kd") && e.contains(says),
                "{bad}: {e}"
            );
        }
    }

    #[test]
    fn illum_modes() {
        let m = parse_str("newmtl a\nillum 1\nnewmtl b\nillum 7\nnewmtl c\n").unwrap();
        assert_eq!(m[0].illum_model(), Illum::Diffuse);
        assert_eq!(m[1].illum_model(), Illum::Specular);
        assert!(
            m[1].notes[0].contains("illum 7 drawn as illum 2"),
            "{:?}",
            m[1].notes
        );
        assert_eq!(m[2].illum_model(), Illum::Specular);
    }

    #[test]
    fn out_of_range_values_are_clamped_with_a_note() {
        let m = parse_str("newmtl light\nKa 20 20 20\nNs -3\n").unwrap();
        assert_eq!(m[0].ka, Some([1.0; 3]));
        assert_eq!(m[0].shininess, Some(0.0));
        assert_eq!(m[0].notes.len(), 2);
    }

    #[test]
    fn bad_libraries_name_file_and_line() {
        for (bad, line) in [
            ("newmtl a\nKd 0.5 0.5\n", 2),
            ("newmtl a\nKd nan 0 0\n", 1),
            ("newmtl a\n\nNs inf\n", 1),
            ("newmtl a\nKd x y z\n", 2),
            ("newmtl a\nillum two\n", 2),
            ("newmtl\n", 1),
        ] {
            let e = parse_str(bad).unwrap_err().to_string();
            assert!(e.starts_with(&format!("m.mtl:{line}: ")), "{bad:?} -> {e}");
        }
    }
}
