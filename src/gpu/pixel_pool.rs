//! Pixel buffers handed back after use, for the next frames' readback.
//!
//! A frame's pixels leave the renderer in a `Vec` the caller owns. Allocating a fresh one per
//! frame costs more than the copy into it: a 1 MiB allocation is new pages, and faulting them
//! in took about 0.3 ms per 512x512 frame here against 0.05 ms for the copy itself. Callers
//! that are done with an image (an encoder thread, a benchmark loop) give it back, and the
//! next readback writes into memory that is already mapped.

#![forbid(unsafe_code)]

use crate::image::{Image, Pixels};
use std::sync::{Arc, Mutex};

/// More buffers than frames in flight plus one being encoded are never needed.
const KEEP: usize = 4;

/// `height` rows of `row_bytes` bytes each, `pitch` bytes apart in `bytes`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Rows<'a> {
    pub bytes: &'a [u8],
    pub pitch: usize,
    pub row_bytes: usize,
    pub height: usize,
}

impl Rows<'_> {
    /// Calls `f` on each row, top to bottom; one call where the rows are contiguous. Rows
    /// that would run past `bytes` are not visited (the renderer checks the size first).
    fn each(&self, mut f: impl FnMut(&[u8])) {
        if self.pitch == self.row_bytes {
            let len = (self.row_bytes * self.height).min(self.bytes.len());
            f(&self.bytes[..len]);
            return;
        }
        for r in 0..self.height {
            let start = r * self.pitch;
            match self.bytes.get(start..start + self.row_bytes) {
                Some(row) => f(row),
                None => return,
            }
        }
    }
}

/// A shared pool of pixel buffers; clones share the pool (hand one to an encoder thread).
#[derive(Clone, Debug, Default)]
pub struct PixelPool(Arc<Mutex<Vec<Pixels>>>);

impl PixelPool {
    /// Gives `image`'s pixel buffer back for reuse.
    pub fn recycle(&self, image: Image) {
        if let Ok(mut spare) = self.0.lock() {
            if spare.len() < KEEP {
                spare.push(image.pixels);
            }
        }
    }

    /// `rows` as 8-bit pixels, in a recycled buffer where there is one.
    pub(crate) fn rgba8(&self, rows: Rows<'_>) -> Pixels {
        let mut v = self.take(|p| match p {
            Pixels::Rgba8(v) => Some(v),
            Pixels::Rgba32F(_) => None,
        });
        v.clear();
        rows.each(|row| v.extend_from_slice(row));
        Pixels::Rgba8(v)
    }

    /// `rows` (native-endian `f32`s) as float pixels, in a recycled buffer where there is one.
    pub(crate) fn rgba32f(&self, rows: Rows<'_>) -> Pixels {
        let mut v = self.take(|p| match p {
            Pixels::Rgba32F(v) => Some(v),
            Pixels::Rgba8(_) => None,
        });
        v.clear();
        rows.each(|row| match bytemuck::try_cast_slice::<u8, f32>(row) {
            Ok(floats) => v.extend_from_slice(floats),
            Err(_) => v.extend(
                row.chunks_exact(4)
                    .map(|c| f32::from_ne_bytes([c[0], c[1], c[2], c[3]])),
            ),
        });
        Pixels::Rgba32F(v)
    }

    /// A spare buffer of the kind `pick` accepts, or a new empty one.
    fn take<T>(&self, pick: impl Fn(&mut Pixels) -> Option<&mut Vec<T>>) -> Vec<T> {
        let Ok(mut spare) = self.0.lock() else {
            return Vec::new();
        };
        spare
            .iter_mut()
            .position(|p| pick(p).is_some())
            .and_then(|i| pick(&mut spare.swap_remove(i)).map(std::mem::take))
            .unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Encoding;

    fn tight(bytes: &[u8]) -> Rows<'_> {
        Rows {
            bytes,
            pitch: bytes.len(),
            row_bytes: bytes.len(),
            height: 1,
        }
    }

    fn image(pixels: Pixels) -> Image {
        Image {
            width: 1,
            height: 1,
            pixels,
            encoding: Encoding::Linear,
        }
    }

    #[test]
    fn a_recycled_buffer_is_reused_and_holds_only_the_new_pixels() {
        let pool = PixelPool::default();
        let Pixels::Rgba8(first) = pool.rgba8(tight(&[1, 2, 3, 4, 5, 6, 7, 8])) else {
            panic!("8-bit pixels expected");
        };
        let address = first.as_ptr();
        pool.recycle(image(Pixels::Rgba8(first)));
        let Pixels::Rgba8(second) = pool.rgba8(tight(&[9, 8, 7, 6])) else {
            panic!("8-bit pixels expected");
        };
        assert_eq!(second, vec![9, 8, 7, 6]);
        assert_eq!(
            second.as_ptr(),
            address,
            "the recycled allocation was not reused"
        );
    }

    #[test]
    fn float_pixels_come_from_native_endian_bytes_and_kinds_do_not_mix() {
        let pool = PixelPool::default();
        pool.recycle(image(Pixels::Rgba8(vec![0; 16])));
        let bytes: Vec<u8> = [0.25f32, -1.5]
            .iter()
            .flat_map(|f| f.to_ne_bytes())
            .collect();
        assert_eq!(
            pool.rgba32f(tight(&bytes)),
            Pixels::Rgba32F(vec![0.25, -1.5])
        );
        // Unaligned input takes the byte-wise path and gives the same values.
        let mut shifted = vec![0u8];
        shifted.extend_from_slice(&bytes);
        assert_eq!(
            pool.rgba32f(tight(&shifted[1..])),
            Pixels::Rgba32F(vec![0.25, -1.5])
        );
        // The 8-bit buffer is still there for an 8-bit frame.
        assert!(matches!(pool.rgba8(tight(&[1])), Pixels::Rgba8(v) if v == [1]));
    }

    #[test]
    fn padded_rows_lose_their_padding() {
        // Two rows of 3 bytes, 5 bytes apart (a linear image's row pitch).
        let bytes = [1, 2, 3, 0xEE, 0xEE, 4, 5, 6, 0xEE, 0xEE];
        let rows = Rows {
            bytes: &bytes,
            pitch: 5,
            row_bytes: 3,
            height: 2,
        };
        assert_eq!(
            PixelPool::default().rgba8(rows),
            Pixels::Rgba8(vec![1, 2, 3, 4, 5, 6])
        );
    }
}
