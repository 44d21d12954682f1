//! The pipelines a [`super::GpuRenderer`] keeps from one scene to the next.
//!
//! Building a pipeline is most of a small scene's cost on every driver (10-14 ms of a
//! 64x40 render on lavapipe), so a renderer that renders the same kinds of scene again and
//! again ([`crate::Renderer`], a dataset job, the Python package) should not build each
//! one anew. What makes two pipelines differ is all in their [`PipelineDesc`] (technique,
//! formats, samples, specialization constants, layers), so that is the key.
//!
//! The bound, stated in the docs (docs/performance.md): at most [`KEPT_PIPELINES`] are
//! kept, the least recently used let go first, so that a million distinct scenes cannot
//! grow the pool. However many frames a kept pipeline draws, it holds no more on any
//! driver: on lavapipe that rests on the shaders hiding their uniform branches from it
//! (`super::quirks`).

#![forbid(unsafe_code)]

use super::pipeline::{Pipeline, PipelineDesc};
use crate::Result;
use std::collections::VecDeque;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

/// The most pipelines kept: more than any one scene builds (3 techniques x 2
/// interpolations), and a few hundred KiB each on lavapipe.
pub const KEPT_PIPELINES: usize = 64;

/// Kept pipelines, most recently used last.
pub(crate) struct KeptPipelines {
    bound: usize,
    kept: Mutex<VecDeque<Arc<Pipeline>>>,
}

impl KeptPipelines {
    pub fn new(bound: usize) -> Self {
        KeptPipelines {
            bound,
            kept: Mutex::new(VecDeque::new()),
        }
    }

    /// How many are kept now.
    pub fn len(&self) -> usize {
        self.lock().len()
    }

    fn lock(&self) -> MutexGuard<'_, VecDeque<Arc<Pipeline>>> {
        self.kept.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// The pipelines of `descs`, in order: those kept, and those `build` makes from the
    /// other descriptions, in order, which are kept from then on. The second value is how
    /// many were built. The lock is not held while building, so two threads that miss the
    /// same description both build it; the last one is kept.
    pub fn get_or_build(
        &self,
        descs: &[PipelineDesc],
        build: impl FnOnce(Vec<PipelineDesc>) -> Result<Vec<Pipeline>>,
    ) -> Result<(Vec<Arc<Pipeline>>, usize)> {
        let mut found: Vec<Option<Arc<Pipeline>>> = {
            let mut kept = self.lock();
            descs.iter().map(|d| take(&mut kept, d)).collect()
        };
        let missing: Vec<PipelineDesc> = descs
            .iter()
            .zip(&found)
            .filter(|(_, f)| f.is_none())
            .map(|(d, _)| *d)
            .collect();
        let built = missing.len();
        let mut fresh = build(missing)?.into_iter();
        for slot in found.iter_mut().filter(|f| f.is_none()) {
            *slot = fresh.next().map(Arc::new);
        }
        let mut kept = self.lock();
        let mut out = Vec::with_capacity(descs.len());
        for k in found {
            let k = k.expect("invariant: build returns one pipeline per description");
            take(&mut kept, &k.desc);
            kept.push_back(k.clone());
            out.push(k);
        }
        let evicted: Vec<_> = {
            let n = kept.len().saturating_sub(self.bound);
            kept.drain(..n).collect()
        };
        drop(kept);
        drop(evicted);
        Ok((out, built))
    }
}

/// The kept pipeline of `desc`, taken out of `kept` (the caller puts it back, last).
fn take(kept: &mut VecDeque<Arc<Pipeline>>, desc: &PipelineDesc) -> Option<Arc<Pipeline>> {
    let i = kept.iter().position(|k| k.desc == *desc)?;
    kept.remove(i)
}
