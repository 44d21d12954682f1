//! The f64 reference rasterizer: the oracle the GPU is compared with.
//!
//! It draws the same triangles by the same rules as Vulkan on lavapipe — pixel centres at
//! half-integers, vertices snapped to 1/256 pixel (lavapipe's `subPixelPrecisionBits` = 8),
//! the top-left fill rule with exact edge functions, reverse-Z `GREATER` depth, Vulkan's
//! standard multisample positions — and shades with the f64 mirror of `lighting.glsl`.
//! Nothing here is fast; everything here is plain.

#![forbid(unsafe_code)]

mod raster;

pub use raster::{sample_positions, SUBPIXEL_BITS};

use crate::image::Image;
use crate::scene::{Interpolation, Shading};
use crate::shading::{lighting, Prepared, PreparedObject};
use glam::{DVec3, DVec4};
use raster::{ClipVertex, Target, Varyings};

/// Renders `prepared` into linear f32 RGBA; alpha is coverage.
pub fn render(prepared: &Prepared) -> Image {
    let mut target = Target::new(
        prepared.width,
        prepared.height,
        prepared.msaa,
        prepared.background,
    );
    for object in &prepared.objects {
        draw_object(prepared, object, &mut target);
    }
    let pixels = target.resolve();
    Image::from_f32(prepared.width, prepared.height, pixels, prepared.encoding)
}

fn draw_object(p: &Prepared, o: &PreparedObject, target: &mut Target) {
    let mesh = &o.mesh;
    let clip =
        |pos: DVec3| -> DVec4 { p.camera.view_proj * o.model.transform_point3(pos).extend(1.0) };
    let world_normal = |n: DVec3| (o.normal_matrix * n).normalize_or_zero();
    // Each part is drawn in order with its own material, as the GPU draws one per part.
    match o.shading {
        Shading::Flat => {
            let clips: Vec<DVec4> = mesh.positions.iter().map(|&x| clip(x)).collect();
            for part in &o.parts {
                let polygons = part.polygons.start as usize..part.polygons.end as usize;
                let colors: Vec<DVec3> = mesh.polygons[polygons.clone()]
                    .iter()
                    .map(|poly| {
                        let c = o.model.transform_point3(mesh.centroid(poly));
                        let n = world_normal(poly.normal);
                        let v = p.camera.view_dir(c);
                        lighting::store(lighting::shade(
                            c,
                            n,
                            v,
                            &part.material,
                            p.ambient,
                            &p.lights,
                        ))
                    })
                    .collect();
                for t in part.triangles.start as usize..part.triangles.end as usize {
                    let color = colors[mesh.triangle_polygon[t] as usize - polygons.start];
                    let verts = mesh.triangles[t].map(|i| ClipVertex {
                        clip: clips[i as usize],
                        varyings: Varyings::default(),
                    });
                    raster::draw_triangle(target, verts, o.interpolation, &|_| color);
                }
            }
        }
        Shading::Gouraud => {
            for part in &o.parts {
                // A vertex shared by two parts is lit once with each material, as the GPU's
                // vertex shader runs once per draw.
                let mut lit: Vec<Option<ClipVertex>> = vec![None; mesh.positions.len()];
                let mut vertex = |i: u32| -> ClipVertex {
                    *lit[i as usize].get_or_insert_with(|| {
                        let pos = mesh.positions[i as usize];
                        let w = o.model.transform_point3(pos);
                        let n = world_normal(mesh.normals[i as usize]);
                        let c = lighting::store(lighting::shade(
                            w,
                            n,
                            p.camera.view_dir(w),
                            &part.material,
                            p.ambient,
                            &p.lights,
                        ));
                        ClipVertex {
                            clip: clip(pos),
                            varyings: Varyings::from3(c, DVec3::ZERO),
                        }
                    })
                };
                for t in part.triangles.start as usize..part.triangles.end as usize {
                    let v = mesh.triangles[t].map(&mut vertex);
                    // Clamped again as gouraud.frag does: interpolation may overshoot by
                    // rounding.
                    raster::draw_triangle(target, v, o.interpolation, &|var: &Varyings| {
                        var.first().clamp(DVec3::ZERO, DVec3::ONE)
                    });
                }
            }
        }
        Shading::Phong => {
            let verts: Vec<ClipVertex> = mesh
                .positions
                .iter()
                .zip(&mesh.normals)
                .map(|(&pos, &nrm)| ClipVertex {
                    clip: clip(pos),
                    varyings: Varyings::from3(o.model.transform_point3(pos), world_normal(nrm)),
                })
                .collect();
            for part in &o.parts {
                let shade = |var: &Varyings| {
                    let pos = var.first();
                    let n = var.second().normalize_or_zero();
                    lighting::store(lighting::shade(
                        pos,
                        n,
                        p.camera.view_dir(pos),
                        &part.material,
                        p.ambient,
                        &p.lights,
                    ))
                };
                for t in part.triangles.start as usize..part.triangles.end as usize {
                    let v = mesh.triangles[t].map(|i| verts[i as usize]);
                    raster::draw_triangle(target, v, o.interpolation, &shade);
                }
            }
        }
    }
}

/// Whether the interpolation is linear in window coordinates.
pub(crate) fn is_screen(i: Interpolation) -> bool {
    i == Interpolation::Screen
}
