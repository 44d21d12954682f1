//! The pipelines a [`super::GpuRenderer`] keeps from one scene to the next.
//!
//! Building a pipeline is most of a small scene's cost on every driver (10-14 ms of a
//! 64x40 render on lavapipe), so a renderer that renders the same kinds of scene again and
//! again ([`crate::Renderer`], a dataset job, the Python package) should not build each
//! one anew. What makes two pipelines differ is all in their [`PipelineDesc`] (technique,
//! formats, samples, specialization constants, layers), so that is the key.
//!
//! Two bounds, both stated in the docs (docs/performance.md):
//! - at most [`KEPT_PIPELINES`] are kept, the least recently used let go first, so a
//!   million distinct scenes cannot grow the pool;
//! - each serves at most [`KEPT_PIPELINE_USES`] scenes and is then built afresh. Mesa
//!   22.3's lavapipe holds about 60 KiB of heap per draw made with a pipeline that has
//!   served an earlier scene, until the pipeline is destroyed (heaptrack puts it on
//!   lavapipe's queue thread; the same growth is reported against wgpu, which also keeps
//!   pipelines): a pipeline kept forever would grow memory by that much a render.
//!   Rebuilding after a bounded number of uses caps what any one pipeline holds, at a
//!   rebuild's cost shared among the scenes it served.

#![forbid(unsafe_code)]

use super::pipeline::{Pipeline, PipelineDesc};
use crate::Result;
use std::collections::VecDeque;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

/// The most pipelines kept: more than any one scene builds (3 techniques x 2
/// interpolations), and a few hundred KiB each on lavapipe.
pub const KEPT_PIPELINES: usize = 64;

/// The most scenes one kept pipeline serves before it is built afresh.
pub const KEPT_PIPELINE_USES: u32 = 64;

/// A kept pipeline and the scenes it has served.
struct Kept {
    pipeline: Arc<Pipeline>,
    uses: u32,
}

/// Kept pipelines, most recently used last.
pub(crate) struct KeptPipelines {
    bound: usize,
    uses: u32,
    kept: Mutex<VecDeque<Kept>>,
}

impl KeptPipelines {
    pub fn new(bound: usize, uses: u32) -> Self {
        KeptPipelines {
            bound,
            uses,
            kept: Mutex::new(VecDeque::new()),
        }
    }

    /// How many are kept now.
    pub fn len(&self) -> usize {
        self.lock().len()
    }

    fn lock(&self) -> MutexGuard<'_, VecDeque<Kept>> {
        self.kept.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// The pipelines of `descs`, in order: those kept (and not yet used up), and those
    /// `build` makes from the other descriptions, in order, which are kept from then on.
    /// The second value is how many were built. The lock is not held while building, so
    /// two threads that miss the same description both build it; the last one is kept.
    pub fn get_or_build(
        &self,
        descs: &[PipelineDesc],
        build: impl FnOnce(Vec<PipelineDesc>) -> Result<Vec<Pipeline>>,
    ) -> Result<(Vec<Arc<Pipeline>>, usize)> {
        let mut found: Vec<Option<Kept>> = {
            let mut kept = self.lock();
            descs
                .iter()
                .map(|d| take(&mut kept, d).filter(|k| k.uses < self.uses))
                .collect()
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
            *slot = fresh.next().map(|p| Kept {
                pipeline: Arc::new(p),
                uses: 0,
            });
        }
        let mut kept = self.lock();
        let mut out = Vec::with_capacity(descs.len());
        for k in found {
            let k = k.expect("invariant: build returns one pipeline per description");
            out.push(k.pipeline.clone());
            take(&mut kept, &k.pipeline.desc);
            kept.push_back(Kept {
                pipeline: k.pipeline,
                uses: k.uses + 1,
            });
        }
        while kept.len() > self.bound {
            kept.pop_front();
        }
        Ok((out, built))
    }
}

/// The kept pipeline of `desc`, taken out of `kept` (the caller puts it back, last).
fn take(kept: &mut VecDeque<Kept>, desc: &PipelineDesc) -> Option<Kept> {
    let i = kept.iter().position(|k| k.pipeline.desc == *desc)?;
    kept.remove(i)
}
