//! The points of a study: every combination of the swept axes, applied to a scene.

use crate::scene::{Filter, Light, Scene, Shading, ShadowFilter, ShadowResolution, Shadows, Study};
use serde::{Deserialize, Serialize};

/// One configuration: the same for every object and every distributed light of the scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Config {
    /// The technique.
    pub shading: Shading,
    /// Subdivisions of every built-in shape.
    pub subdivisions: u32,
    /// Samples of every rect and tube light; `None` when the scene has none.
    pub samples: Option<u32>,
    /// MSAA samples per pixel.
    pub msaa: u32,
    /// How every map is filtered; `None` when no object has one (`kd_texture`, ...
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub filter: Option<Filter>,
    /// Texels per side of every shadow map; `None` when no light has shadows.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shadow_resolution: Option<u32>,
    /// How every shadow map is read; `None` when no light has shadows.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shadow_filter: Option<ShadowFilter>,
}

impl Config {
    /// A file-name-safe label, e.g. `phong-s32-n16-m4` (and `-ftrilinear` with a map,
    /// `-r1024pcf` with shadows).
    pub fn label(&self) -> String {
        let n = self.samples.map_or(String::new(), |n| format!("-n{n}"));
        let f = self
            .filter
            .map_or(String::new(), |f| format!("-f{}", f.name()));
        let r = match (self.shadow_resolution, self.shadow_filter) {
            (Some(r), Some(f)) => format!("-r{r}{}", f.name()),
            _ => String::new(),
        };
        format!(
            "{}-s{}{n}-m{}{f}{r}",
            self.shading.name(),
            self.subdivisions,
            self.msaa
        )
    }

    /// `scene` with this configuration applied.
    pub fn apply(&self, scene: &Scene) -> Scene {
        let mut s = scene.clone();
        s.output.msaa = self.msaa;
        for o in &mut s.objects {
            o.shading = self.shading;
            o.subdivisions = self.subdivisions;
        }
        if let Some(f) = self.filter {
            for o in &mut s.objects {
                o.material.texture_filter = f;
            }
        }
        if let Some(n) = self.samples {
            for l in &mut s.lights {
                if let Light::Rect { samples, .. } | Light::Tube { samples, .. } = l {
                    *samples = n;
                }
            }
        }
        if let (Some(r), Some(f)) = (self.shadow_resolution, self.shadow_filter) {
            s.shadows = Some(Shadows {
                resolution: ShadowResolution::Texels(r),
                filter: f,
            });
        }
        s
    }
}

/// Whether a light has shadows (so the shadow axes apply).
pub fn has_shadows(scene: &Scene) -> bool {
    scene.lights.iter().any(Light::shadows)
}

/// Whether the scene has a rect or tube light (so the sample axis applies).
pub fn has_distributed(scene: &Scene) -> bool {
    scene
        .lights
        .iter()
        .any(|l| matches!(l, Light::Rect { .. } | Light::Tube { .. }))
}

/// Whether an object has a map (so the filter axis applies).
pub fn has_texture(scene: &Scene) -> bool {
    scene.objects.iter().any(|o| o.material.has_maps())
}

/// Every point, technique-major, then subdivisions, samples, MSAA, filter, shadow
/// resolution and shadow filter.
pub fn points(scene: &Scene, study: &Study) -> Vec<Config> {
    let samples: Vec<Option<u32>> = if has_distributed(scene) {
        study.samples.iter().map(|&n| Some(n)).collect()
    } else {
        vec![None]
    };
    let filters: Vec<Option<Filter>> = if has_texture(scene) {
        study.texture_filter.iter().map(|&f| Some(f)).collect()
    } else {
        vec![None]
    };
    let shadows: Vec<(Option<u32>, Option<ShadowFilter>)> = if has_shadows(scene) {
        study
            .shadow_resolution
            .iter()
            .flat_map(|&r| study.shadow_filter.iter().map(move |&f| (Some(r), Some(f))))
            .collect()
    } else {
        vec![(None, None)]
    };
    let mut out = Vec::new();
    for &shading in &study.shading {
        for &subdivisions in &study.subdivisions {
            for &n in &samples {
                for &msaa in &study.msaa {
                    for &filter in &filters {
                        for &(shadow_resolution, shadow_filter) in &shadows {
                            out.push(Config {
                                shading,
                                subdivisions,
                                samples: n,
                                msaa,
                                filter,
                                shadow_resolution,
                                shadow_filter,
                            });
                        }
                    }
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_and_application() {
        let scene = Scene::default_scene();
        let study = Study {
            shading: vec![Shading::Flat, Shading::Phong],
            subdivisions: vec![8, 16],
            samples: vec![1, 4, 16],
            msaa: vec![1, 4],
            ..Study::default()
        };
        let p = points(&scene, &study);
        assert_eq!(p.len(), 2 * 2 * 3 * 2);
        let s = p[5].apply(&scene);
        assert_eq!(p[5].label(), "flat-s8-n16-m4");
        assert!(s
            .objects
            .iter()
            .all(|o| o.subdivisions == 8 && o.shading == Shading::Flat));
        assert_eq!(s.output.msaa, 4);
        assert!(s
            .lights
            .iter()
            .any(|l| matches!(l, Light::Rect { samples: 16, .. })));
        let mut plain = scene.clone();
        plain.lights.retain(|l| matches!(l, Light::Point { .. }));
        assert_eq!(points(&plain, &study).len(), 2 * 2 * 2);
        // With shadows, every resolution with every filter, applied as `[shadows]`.
        let mut shadowed = plain.clone();
        if let Light::Point { shadows, .. } = &mut shadowed.lights[0] {
            *shadows = true;
        }
        let study = Study {
            shadow_resolution: vec![256, 1024],
            ..study
        };
        let p = points(&shadowed, &study);
        assert_eq!(p.len(), 2 * 2 * 2 * 2 * 2);
        assert_eq!(p[3].label(), "flat-s8-m1-r1024pcf");
        assert_eq!(
            p[3].apply(&shadowed).shadows,
            Some(Shadows {
                resolution: ShadowResolution::Texels(1024),
                filter: ShadowFilter::Pcf
            })
        );
    }
}
