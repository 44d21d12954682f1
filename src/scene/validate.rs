//! Range checks on a parsed scene. Every message names the key and the value.

use super::Layer;
use super::{Camera, Light, Object, Output, Projection, Scene};
use crate::{Error, Result};

/// The largest image side (matches Vulkan's common `maxImageDimension2D`).
pub const MAX_SIZE: u32 = 16384;
/// The most quadrature points one distributed light may have.
pub const MAX_SAMPLES: u32 = 65536;
/// The largest intensity or attenuation coefficient: the largest finite f32, since the GPU
/// evaluates the equation in f32 and a larger value would reach it as infinity.
pub const MAX_F32: f64 = f32::MAX as f64;
/// The largest coordinate, translation or scale magnitude. Beyond it f64 positions are
/// coarser than 1/8 unit, and camera-relative f32 distances could overflow when squared.
pub const MAX_COORD: f64 = 1e15;
/// The smallest `camera.near` and `near / far`: reverse-Z depth is about near / z, which must
/// stay a normal f32 (>= 1.2e-38) with room to spare.
pub const MIN_NEAR: f64 = 1e-30;

pub fn scene(s: &Scene) -> Result<()> {
    let fail =
        |key: String, msg: String| Err(Error::scene(s.file.clone(), format!("{key}: {msg}")));
    if let Err((k, m)) = output(&s.output) {
        return fail(k, m);
    }
    if let Err((k, m)) = camera(&s.camera) {
        return fail(k, m);
    }
    if let Some(Err((k, m))) = s.animation.as_ref().map(|a| a.check(&s.camera)) {
        return fail(k, m);
    }
    if let Err(m) = nonneg3(&s.ambient.intensity) {
        return fail("ambient.intensity".into(), m);
    }
    for (i, l) in s.lights.iter().enumerate() {
        if let Err((k, m)) = light(l) {
            return fail(format!("light[{i}].{k}"), m);
        }
    }
    let shadowed: Vec<usize> = (0..s.lights.len())
        .filter(|&i| s.lights[i].shadows())
        .collect();
    if let Some(&i) = shadowed.get(super::MAX_SHADOWED_LIGHTS) {
        return fail(
            format!("light[{i}].shadows"),
            format!(
                "{} lights have shadows = true; at most {} may (docs/shadows.md)",
                shadowed.len(),
                super::MAX_SHADOWED_LIGHTS
            ),
        );
    }
    if let Some(t) = &s.shadows {
        if let super::ShadowResolution::Texels(n) = t.resolution {
            if !(1..=super::MAX_SHADOW_RESOLUTION).contains(&n) {
                return fail(
                    "shadows.resolution".into(),
                    format!("{n} is outside 1 ..= {}", super::MAX_SHADOW_RESOLUTION),
                );
            }
        }
    }
    for (i, o) in s.objects.iter().enumerate() {
        if let Err((k, m)) = object(o) {
            return fail(format!("object[{i}].{k}"), m);
        }
    }
    if let Some(name) = s
        .meshes
        .keys()
        .find(|n| super::shapes::NAMES.contains(&n.as_str()))
    {
        return fail(
            "meshes".into(),
            format!("{name:?} is a built-in shape's name: hold the mesh under another"),
        );
    }
    if let Some(t) = &s.test {
        if let Err((k, m)) = test_layers(t, &s.output.layers) {
            return fail(k, m);
        }
    }
    Ok(())
}

type Check = std::result::Result<(), (String, String)>;

fn at(key: &str, r: std::result::Result<(), String>) -> Check {
    r.map_err(|m| (key.to_string(), m))
}

fn finite3(v: &[f64; 3]) -> std::result::Result<(), String> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(format!("{v:?} is not finite"))
    }
}

/// A position or offset: finite and within `MAX_COORD` of the origin per component.
fn coord3(v: &[f64; 3]) -> std::result::Result<(), String> {
    finite3(v)?;
    if v.iter().all(|x| x.abs() <= MAX_COORD) {
        Ok(())
    } else {
        Err(format!("{v:?} has a component beyond ±{MAX_COORD:e}"))
    }
}

/// An intensity or attenuation: finite, >= 0 and representable as a finite f32.
fn nonneg3(v: &[f64; 3]) -> std::result::Result<(), String> {
    finite3(v)?;
    if !v.iter().all(|&x| x >= 0.0) {
        return Err(format!("{v:?} has a negative component"));
    }
    if v.iter().any(|&x| x > MAX_F32) {
        return Err(format!(
            "{v:?} exceeds the largest f32 ({MAX_F32:e}) the GPU can hold"
        ));
    }
    Ok(())
}

fn unit3(v: &[f64; 3]) -> std::result::Result<(), String> {
    finite3(v)?;
    if v.iter().all(|&x| (0.0..=1.0).contains(&x)) {
        Ok(())
    } else {
        Err(format!("{v:?}: each component must be in 0 ..= 1"))
    }
}

fn nonzero3(v: &[f64; 3]) -> std::result::Result<(), String> {
    coord3(v)?;
    if v.iter().any(|&x| x != 0.0) {
        Ok(())
    } else {
        Err(format!("{v:?} must not be the zero vector"))
    }
}

fn attenuation(v: &[f64; 3]) -> std::result::Result<(), String> {
    nonneg3(v)?;
    if v.iter().all(|&x| x == 0.0) {
        return Err("[0, 0, 0]: K_c, K_l and K_q must not all be 0".into());
    }
    Ok(())
}

fn output(o: &Output) -> Check {
    for (k, v) in [("output.width", o.width), ("output.height", o.height)] {
        if !(1..=MAX_SIZE).contains(&v) {
            return Err((k.into(), format!("{v} is outside 1 ..= {MAX_SIZE}")));
        }
    }
    at("output.background", unit3(&o.background))?;
    if ![1, 2, 4, 8].contains(&o.msaa) {
        return Err((
            "output.msaa".into(),
            format!("{} is not one of 1, 2, 4, 8", o.msaa),
        ));
    }
    if let Some(d) = o.background_depth {
        if d.is_nan() {
            return Err((
                "output.background_depth".into(),
                "NaN is not a depth".into(),
            ));
        }
    }
    Ok(())
}

/// The camera checks alone, for animation keys.
pub(super) fn camera_only(c: &Camera) -> Check {
    camera(c)
}

fn camera(c: &Camera) -> Check {
    at("camera.position", coord3(&c.position))?;
    at("camera.look_at", coord3(&c.look_at))?;
    at("camera.up", nonzero3(&c.up))?;
    let dir = glam::DVec3::from(c.look_at) - glam::DVec3::from(c.position);
    if dir.length_squared() == 0.0 || !dir.is_finite() {
        return Err((
            "camera.look_at".into(),
            format!("{:?} equals camera.position", c.look_at),
        ));
    }
    let up = glam::DVec3::from(c.up);
    if dir.normalize().cross(up.normalize()).length() < 1e-9 {
        return Err((
            "camera.up".into(),
            format!("{:?} is parallel to the view direction", c.up),
        ));
    }
    if !(c.near.is_finite() && c.near > 0.0) {
        return Err(("camera.near".into(), format!("{} must be > 0", c.near)));
    }
    if !(c.far.is_finite() && c.far > c.near) {
        return Err((
            "camera.far".into(),
            format!("{} must be greater than near ({})", c.far, c.near),
        ));
    }
    // Reverse-Z stores depth ~ near / z in f32: below ~1e-38 it is subnormal or 0 and the
    // depth test (and, at near < FLT_MIN, the projection itself) loses everything.
    if c.near < MIN_NEAR || c.near / c.far < MIN_NEAR {
        return Err((
            "camera.near".into(),
            format!(
                "{}: near and near / far ({:e}) must be at least {MIN_NEAR:e}, or f32 depth underflows",
                c.near,
                c.near / c.far
            ),
        ));
    }
    match c.projection {
        Projection::Perspective if c.intrinsics.is_some() => {
            let [fx, fy, cx, cy] = c.intrinsics.unwrap_or_default();
            if !(fx.is_finite() && fy.is_finite() && fx > 0.0 && fy > 0.0) {
                return Err((
                    "camera.intrinsics".into(),
                    format!("fx = {fx} and fy = {fy} must both be finite and > 0"),
                ));
            }
            if !(cx.is_finite() && cy.is_finite()) {
                return Err((
                    "camera.intrinsics".into(),
                    format!("cx = {cx} and cy = {cy} must both be finite"),
                ));
            }
        }
        Projection::Orthographic if c.intrinsics.is_some() => {
            return Err((
                "camera.intrinsics".into(),
                "pinhole intrinsics need projection = \"perspective\"".into(),
            ));
        }
        Projection::Perspective => {
            if !(c.fov_y_degrees > 0.0 && c.fov_y_degrees < 180.0) {
                return Err((
                    "camera.fov_y_degrees".into(),
                    format!("{} is outside (0, 180)", c.fov_y_degrees),
                ));
            }
        }
        Projection::Orthographic => {
            if !(c.view_height.is_finite() && c.view_height > 0.0) {
                return Err((
                    "camera.view_height".into(),
                    format!("{} must be > 0", c.view_height),
                ));
            }
        }
    }
    Ok(())
}

fn samples(n: u32) -> Check {
    if (1..=MAX_SAMPLES).contains(&n) {
        Ok(())
    } else {
        Err((
            "samples".into(),
            format!("{n} is outside 1 ..= {MAX_SAMPLES}"),
        ))
    }
}

fn light(l: &Light) -> Check {
    match l {
        Light::Point {
            position,
            intensity,
            attenuation: a,
            ..
        } => {
            at("position", coord3(position))?;
            at("intensity", nonneg3(intensity))?;
            at("attenuation", attenuation(a))
        }
        Light::Directional {
            direction,
            intensity,
            ..
        } => {
            at("direction", nonzero3(direction))?;
            at("intensity", nonneg3(intensity))
        }
        Light::Rect {
            center,
            edge_u,
            edge_v,
            intensity,
            attenuation: a,
            samples: n,
            ..
        } => {
            at("center", coord3(center))?;
            at("edge_u", nonzero3(edge_u))?;
            at("edge_v", nonzero3(edge_v))?;
            let normal = glam::DVec3::from(*edge_u).cross(glam::DVec3::from(*edge_v));
            if !(normal.length() > 0.0 && normal.is_finite()) {
                return Err((
                    "edge_v".into(),
                    format!("{edge_v:?} is parallel to edge_u {edge_u:?}"),
                ));
            }
            at("intensity", nonneg3(intensity))?;
            at("attenuation", attenuation(a))?;
            samples(*n)
        }
        Light::Tube {
            from,
            to,
            intensity,
            attenuation: a,
            samples: n,
            ..
        } => {
            at("from", coord3(from))?;
            at("to", coord3(to))?;
            if from == to {
                return Err((
                    "to".into(),
                    format!("{to:?} equals from: a tube needs length"),
                ));
            }
            at("intensity", nonneg3(intensity))?;
            at("attenuation", attenuation(a))?;
            samples(*n)
        }
        Light::Spot {
            position,
            direction,
            inner_cone_degrees: inner,
            outer_cone_degrees: outer,
            intensity,
            attenuation: a,
            ..
        } => {
            at("position", coord3(position))?;
            at("direction", nonzero3(direction))?;
            if !(outer.is_finite() && *outer > 0.0 && *outer < 90.0) {
                return Err((
                    "outer_cone_degrees".into(),
                    format!(
                        "{outer} is outside (0, 90): a spot's cone is narrower than a hemisphere"
                    ),
                ));
            }
            if !(inner.is_finite() && *inner >= 0.0) {
                return Err((
                    "inner_cone_degrees".into(),
                    format!("{inner} must be a finite number >= 0"),
                ));
            }
            if inner > outer {
                return Err((
                    "inner_cone_degrees".into(),
                    format!("{inner} is greater than outer_cone_degrees ({outer})"),
                ));
            }
            at("intensity", nonneg3(intensity))?;
            at("attenuation", attenuation(a))
        }
    }
}

fn object(o: &Object) -> Check {
    if o.mesh.trim().is_empty() {
        return Err((
            "mesh".into(),
            "must name a built-in shape or an .obj file".into(),
        ));
    }
    if !(3..=4096).contains(&o.subdivisions) {
        return Err((
            "subdivisions".into(),
            format!("{} is outside 3 ..= 4096", o.subdivisions),
        ));
    }
    at("translate", coord3(&o.translate))?;
    at("rotate_degrees", finite3(&o.rotate_degrees))?;
    at("scale", coord3(&o.scale))?;
    if o.scale.contains(&0.0) {
        return Err((
            "scale".into(),
            format!("{:?} has a zero component", o.scale),
        ));
    }
    at("material.ka", unit3(&o.material.ka))?;
    at("material.kd", unit3(&o.material.kd))?;
    at("material.ks", unit3(&o.material.ks))?;
    let n = o.material.shininess;
    if !(n.is_finite() && n >= 0.0) {
        return Err((
            "material.shininess".into(),
            format!("{n} must be a finite number >= 0"),
        ));
    }
    let a = o.material.texture_anisotropy;
    if !(1.0..=16.0).contains(&a) {
        return Err((
            "material.texture_anisotropy".into(),
            format!("{a} is outside 1 ..= 16"),
        ));
    }
    Ok(())
}

/// `[test.layers.LAYER]`: each table is for a layer `output.layers` asks for, sets a limit
/// (an empty table would check nothing and pass whatever was rendered), puts no value limit
/// on an id layer, and every value limit is a number >= 0 (a NaN limit would fail nothing).
fn test_layers(t: &super::Thresholds, asked: &[Layer]) -> Check {
    for (&layer, limits) in &t.layers {
        let key = format!("test.layers.{}", layer.name());
        if layer == Layer::Color {
            return Err((
                key,
                "colour is checked by the [test] table's own keys (max_abs, ...)".into(),
            ));
        }
        if !asked.contains(&layer) {
            return Err((
                key,
                format!(
                    "output.layers does not ask for {0}; add \"{0}\" to it or remove the table",
                    layer.name()
                ),
            ));
        }
        if !limits.any() {
            return Err((
                key,
                "sets no limit (max_abs, max_rmse, max_rel or max_mismatch); leave the table out for the defaults".into(),
            ));
        }
        for (name, value) in [
            ("max_abs", limits.max_abs),
            ("max_rmse", limits.max_rmse),
            ("max_rel", limits.max_rel),
        ] {
            let Some(v) = value else { continue };
            if layer.is_id() {
                return Err((
                    format!("{key}.{name}"),
                    format!(
                        "the {} layer holds ids, which are equal or not; use max_mismatch",
                        layer.name()
                    ),
                ));
            }
            if v.is_nan() || v < 0.0 {
                return Err((
                    format!("{key}.{name}"),
                    format!("{v} must be a number >= 0"),
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::scene::Scene;

    fn err(text: &str) -> String {
        Scene::from_toml(text, None).unwrap_err().to_string()
    }

    #[test]
    fn out_of_range_values_name_their_key() {
        assert!(err("[output]\nwidth = 0").contains("output.width: 0"));
        assert!(err("[output]\nmsaa = 3").contains("output.msaa: 3"));
        assert!(err("[camera]\nnear = 0.0").contains("camera.near"));
        assert!(err("[camera]\nnear = 5.0\nfar = 1.0").contains("camera.far"));
        assert!(err("[camera]\nup = [0.0, 0.0, -1.0]").contains("camera.up"));
        assert!(
            err("[[light]]\ntype = \"point\"\nattenuation = [0.0, 0.0, 0.0]")
                .contains("light[0].attenuation")
        );
        assert!(
            err("[[object]]\nmesh = \"sphere\"\n[object.material]\nkd = [1.5, 0.0, 0.0]")
                .contains("object[0].material.kd")
        );
        assert!(
            err("[[object]]\nmesh = \"sphere\"\n[object.material]\nshininess = -1.0")
                .contains("object[0].material.shininess")
        );
        assert!(err("[[object]]\nmesh = \"sphere\"\nsubdivisions = 2")
            .contains("object[0].subdivisions"));
        assert!(err("[ambient]\nintensity = [nan, 0.0, 0.0]").contains("ambient.intensity"));
    }

    #[test]
    fn layer_test_tables_parse_and_bad_limits_name_their_key() {
        use super::Layer;
        let asked = "[output]\nlayers = [\"depth\", \"object_id\"]\n";
        let s = Scene::from_toml(
            &format!("{asked}[test.layers.depth]\nmax_rel = 1e-4\n[test.layers.object_id]\nmax_mismatch = 20"),
            None,
        )
        .unwrap();
        let t = s.test.unwrap();
        assert_eq!(t.layers[&Layer::Depth].max_rel, Some(1e-4));
        assert_eq!(t.layers[&Layer::Depth].max_mismatch, None);
        assert_eq!(t.layers[&Layer::ObjectId].max_mismatch, Some(20));
        assert_eq!(t.max_abs, None, "colour keys stay unset");
        let bad = |table: &str| err(&format!("{asked}{table}"));
        let e = bad("[test.layers.depth]\nmax_rel = -1e-4");
        assert!(e.contains("test.layers.depth.max_rel: -0.0001"), "{e}");
        let e = bad("[test.layers.depth]\nmax_abs = nan");
        assert!(e.contains("test.layers.depth.max_abs: NaN"), "{e}");
        let e = bad("[test.layers.depth]\nmax_mismatch = -3");
        assert!(
            e.contains("max_mismatch: -3 is not a pixel count") && e.contains(":4:"),
            "{e}"
        );
        let e = bad("[test.layers.normal]\nmax_abs = 1e-3");
        assert!(
            e.contains("test.layers.normal: output.layers does not ask for normal"),
            "{e}"
        );
        let e = bad("[test.layers.object_id]\nmax_rel = 0.1");
        assert!(
            e.contains("test.layers.object_id.max_rel") && e.contains("ids"),
            "{e}"
        );
        let e = bad("[test.layers.depth]\n");
        assert!(e.contains("test.layers.depth: sets no limit"), "{e}");
        let e = bad("[test.layers.color]\nmax_abs = 0.1");
        assert!(e.contains("test.layers.color"), "{e}");
        let e = bad("[test.layers.depth]\nmax_rell = 0.1");
        assert!(e.contains("max_rell") && e.contains(":4:"), "{e}");
        let e = bad("[test.layers.dpeth]\nmax_rel = 0.1");
        assert!(e.contains("dpeth"), "{e}");
        // A scene without layer tables serializes (and so hashes) as before they existed.
        let plain = Scene::from_toml("[test]\nmax_abs = 0.1", None).unwrap();
        assert!(!serde_json::to_string(&plain).unwrap().contains("layers"));
    }

    #[test]
    fn values_the_gpu_cannot_hold_are_refused() {
        let e = err("[[light]]\ntype = \"point\"\nintensity = [3.5e38, 1.0, 1.0]");
        assert!(e.contains("light[0].intensity") && e.contains("f32"), "{e}");
        let e = err("[[light]]\ntype = \"point\"\nattenuation = [1.0, 1e300, 0.0]");
        assert!(e.contains("light[0].attenuation"), "{e}");
        let e = err("[camera]\nposition = [0.0, 0.0, 2e15]");
        assert!(e.contains("camera.position") && e.contains("1e15"), "{e}");
        let e = err("[[object]]\nmesh = \"sphere\"\nscale = [1e16, 1.0, 1.0]");
        assert!(e.contains("object[0].scale"), "{e}");
        // The largest f32 itself and 1e15 are accepted.
        let ok = "[[light]]\ntype = \"point\"\nposition = [1e15, 0.0, 0.0]\nintensity = [3.4028234e38, 0.0, 0.0]\nattenuation = [3.4028234e38, 0.0, 0.0]";
        assert!(Scene::from_toml(ok, None).is_ok());
        assert!(err("[camera]\nnear = 1e-40\nfar = 1.0").contains("camera.near"));
        assert!(err("[camera]\nnear = 1e-3\nfar = 1e28").contains("near / far"));
        assert!(Scene::from_toml("[camera]\nnear = 1e-30\nfar = 1.0", None).is_ok());
    }
}
