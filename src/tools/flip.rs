//! FLIP, the perceptual error of Andersson et al. (2020), through the `nv-flip` crate.
//!
//! LDR-FLIP compares two images as a viewer would see them on an sRGB display at a given
//! number of pixels per degree of visual angle (67 by default: a 0.7 m viewing distance from
//! a 24" 4K monitor). It is computed by NVIDIA's reference implementation (the C++ of the
//! paper's code, built by `nv-flip-sys`), so no reimplementation has to be trusted.
//!
//! Input: the 8-bit RGB each image would show, [`Image::rgba8`]. A linearly encoded sheen
//! image stores the clamped intensity as is (the classic rule), so those codes are what a
//! display shows; an sRGB image is encoded first. Alpha (coverage) is ignored: the background
//! colour is what a viewer sees there.

#![forbid(unsafe_code)]

use crate::image::Image;
use crate::{Error, Result};

/// The pixels per degree FLIP assumes by default (the paper's 67).
pub const DEFAULT_PIXELS_PER_DEGREE: f32 = nv_flip::DEFAULT_PIXELS_PER_DEGREE;

fn rgb8(img: &Image) -> nv_flip::FlipImageRgb8 {
    let rgb: Vec<u8> = img
        .rgba8()
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    nv_flip::FlipImageRgb8::with_data(img.width, img.height, &rgb)
}

/// The per-pixel FLIP error in [0, 1], row-major from the top left, at 67 pixels per degree.
pub fn flip_map(reference: &Image, test: &Image) -> Result<Vec<f32>> {
    flip_map_at(reference, test, DEFAULT_PIXELS_PER_DEGREE)
}

/// [`flip_map`] at `pixels_per_degree`.
pub fn flip_map_at(reference: &Image, test: &Image, pixels_per_degree: f32) -> Result<Vec<f32>> {
    if (reference.width, reference.height) != (test.width, test.height) {
        return Err(Error::Usage(format!(
            "images differ in size: {}x{} and {}x{}",
            reference.width, reference.height, test.width, test.height
        )));
    }
    if reference.is_empty() {
        return Ok(Vec::new());
    }
    if !(pixels_per_degree.is_finite() && pixels_per_degree > 0.0) {
        return Err(Error::Usage(format!(
            "pixels per degree {pixels_per_degree}: must be a positive number"
        )));
    }
    let map = nv_flip::flip(rgb8(reference), rgb8(test), pixels_per_degree);
    Ok(map.to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Encoding;

    fn flat(w: u32, h: u32, c: f32) -> Image {
        Image::from_f32(
            w,
            h,
            [c, c, c, 1.0].repeat((w * h) as usize),
            Encoding::Linear,
        )
    }

    #[test]
    fn identical_images_give_zero_and_opposites_give_the_maximum() {
        let a = flat(32, 24, 0.4);
        let m = flip_map(&a, &a).unwrap();
        assert_eq!(m.len(), 32 * 24);
        assert!(m.iter().all(|&e| e == 0.0), "{:?}", &m[..4]);
        // Black against white: the largest colour difference there is, no edges: FLIP's
        // colour pipeline saturates (error 1 up to the filters' rounding).
        let e = flip_map(&flat(32, 24, 0.0), &flat(32, 24, 1.0)).unwrap();
        let mean = e.iter().sum::<f32>() / e.len() as f32;
        assert!(mean > 0.95, "{mean}");
    }

    #[test]
    fn error_grows_with_the_difference_and_edges_are_seen() {
        let a = flat(32, 32, 0.5);
        let means: Vec<f32> = [0.51f32, 0.55, 0.7]
            .iter()
            .map(|&c| {
                let e = flip_map(&a, &flat(32, 32, c)).unwrap();
                e.iter().sum::<f32>() / e.len() as f32
            })
            .collect();
        assert!(means[0] < means[1] && means[1] < means[2], "{means:?}");
        // A one-pixel white dot on grey is an error concentrated at the dot.
        let mut px = a.linear();
        let centre = (16 * 32 + 16) * 4;
        px[centre..centre + 3].copy_from_slice(&[1.0, 1.0, 1.0]);
        let dot = Image::from_f32(32, 32, px, Encoding::Linear);
        let e = flip_map(&a, &dot).unwrap();
        let peak = (0..e.len()).max_by(|&i, &j| e[i].total_cmp(&e[j])).unwrap();
        assert_eq!(peak, 16 * 32 + 16);
        assert!(e[0] < 0.01 * e[peak], "{} {}", e[0], e[peak]);
        assert!(flip_map(&a, &flat(31, 32, 0.5)).is_err());
    }
}
