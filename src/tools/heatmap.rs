//! The error heatmap of `sheen compare --diff`: the image of per-pixel error with a legend.
//!
//! The picture is [`crate::compare::heatmap`] (largest channel error per pixel, black at 0
//! through red and yellow to white at the largest error) with a strip below it: the colour
//! bar and its end values, drawn with a built-in 3 x 5 pixel font of the characters numbers
//! need, so no font file or system library is involved.

#![forbid(unsafe_code)]

use crate::compare::heatmap;
use crate::image::Image;
use crate::scene::Encoding;
use crate::Result;

/// Glyph scale: each font pixel is `SCALE x SCALE` image pixels.
const SCALE: usize = 2;
/// Legend strip height: margin, bar, gap, text, margin.
const STRIP: usize = 4 + 10 + 4 + 5 * SCALE + 4;

/// The colour of `t` in [0, 1] on the heatmap's scale.
pub fn ramp(t: f32) -> [f32; 3] {
    [
        (t * 3.0).min(1.0),
        (t * 3.0 - 1.0).clamp(0.0, 1.0),
        (t * 3.0 - 2.0).clamp(0.0, 1.0),
    ]
}

/// 3 x 5 glyphs, one row per 3 bits (MSB left), top row first.
fn glyph(c: char) -> Option<[u8; 5]> {
    Some(match c {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 7, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 1, 1],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        '.' => [0, 0, 0, 0, 2],
        '-' => [0, 0, 7, 0, 0],
        '+' => [0, 2, 7, 2, 0],
        'e' => [0, 7, 7, 4, 7],
        _ => return None,
    })
}

/// Width in pixels of `text` in the built-in font.
fn text_width(text: &str) -> usize {
    text.chars().count() * 4 * SCALE
}

fn draw_text(px: &mut [f32], width: usize, x0: usize, y0: usize, text: &str) {
    for (k, ch) in text.chars().enumerate() {
        let Some(rows) = glyph(ch) else { continue };
        for (r, bits) in rows.iter().enumerate() {
            for c in 0..3 {
                if bits & (4 >> c) == 0 {
                    continue;
                }
                for dy in 0..SCALE {
                    for dx in 0..SCALE {
                        let x = x0 + (k * 4 + c) * SCALE + dx;
                        let y = y0 + r * SCALE + dy;
                        if x < width {
                            let i = (y * width + x) * 4;
                            px[i..i + 3].copy_from_slice(&[1.0, 1.0, 1.0]);
                        }
                    }
                }
            }
        }
    }
}

/// The heatmap of `a` against `b` with a legend strip: a colour bar from 0 to the largest
/// per-pixel error, labelled at both ends.
pub fn heatmap_with_legend(a: &Image, b: &Image) -> Result<Image> {
    let body = heatmap(a, b)?;
    let max = a
        .linear()
        .chunks_exact(4)
        .zip(b.linear().chunks_exact(4))
        .map(|(p, q)| (0..3).map(|c| (p[c] - q[c]).abs()).fold(0.0f32, f32::max))
        .fold(0.0f32, f32::max);
    let label = format!("{max:.2e}");
    let w = (body.width as usize).max(text_width("0") + text_width(&label) + 24);
    let h = body.height as usize + STRIP;
    let mut px = vec![0.0f32; w * h * 4];
    for p in px.chunks_exact_mut(4) {
        p[3] = 1.0;
    }
    let src = body.linear();
    let bw = body.width as usize;
    for y in 0..body.height as usize {
        let (s, d) = ((y * bw) * 4, (y * w) * 4);
        px[d..d + bw * 4].copy_from_slice(&src[s..s + bw * 4]);
    }
    let (x0, x1) = (4usize, w - 4);
    let bar_y = body.height as usize + 4;
    for x in x0..x1 {
        let colour = ramp((x - x0) as f32 / (x1 - x0 - 1).max(1) as f32);
        for y in bar_y..bar_y + 10 {
            let i = (y * w + x) * 4;
            px[i..i + 3].copy_from_slice(&colour);
        }
    }
    let text_y = bar_y + 14;
    draw_text(&mut px, w, x0, text_y, "0");
    draw_text(&mut px, w, x1 - text_width(&label), text_y, &label);
    Ok(Image::from_f32(w as u32, h as u32, px, Encoding::Linear))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn legend_strip_has_the_scale_and_the_labels() {
        let a = Image::from_f32(64, 8, [0.5f32, 0.5, 0.5, 1.0].repeat(512), Encoding::Linear);
        let mut px = a.linear();
        px[0] = 0.75;
        let b = Image::from_f32(64, 8, px, Encoding::Linear);
        let h = heatmap_with_legend(&a, &b).unwrap();
        assert_eq!(h.height as usize, 8 + STRIP);
        // The body is kept: the differing pixel is white (the largest error), others black.
        assert_eq!(h.pixel(0, 0), [1.0, 1.0, 1.0, 1.0]);
        assert_eq!(h.pixel(1, 0), [0.0, 0.0, 0.0, 1.0]);
        // The bar runs from black to white.
        let y = 8 + 4 + 5;
        assert_eq!(h.pixel(4, y)[..3], [0.0, 0.0, 0.0]);
        assert_eq!(h.pixel(h.width - 5, y)[..3], [1.0, 1.0, 1.0]);
        // Some label pixels are lit below the bar.
        let lit = (0..h.width)
            .filter(|&x| h.pixel(x, 8 + 4 + 14)[0] == 1.0)
            .count();
        assert!(lit > 4, "{lit}");
        assert!(glyph('x').is_none() && glyph('7').is_some());
    }
}
