//! Encoding and writing images off the render thread, without slowing the render down.
//!
//! On a CPU device the rasterizer threads already use every core, so an encoder thread of
//! normal priority takes its time from them and a batch ends up slower than rendering one
//! frame at a time. The worker here runs at idle priority and so only fills the cores the
//! device leaves free (its vertex stage is single-threaded). When it falls behind, the
//! render thread does the job itself instead of waiting: a worker starved by other load on
//! the machine can delay a batch by at most the one job it holds.

#![forbid(unsafe_code)]

use crate::{Error, Result};
use std::collections::VecDeque;
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;

/// A job queue of bounded depth with one idle-priority worker.
pub struct BackgroundWriter<T: Send + 'static> {
    shared: Arc<Shared<T>>,
    job: Job<T>,
    depth: usize,
    worker: Option<JoinHandle<()>>,
}

type Job<T> = Arc<dyn Fn(T) -> Result<()> + Send + Sync>;

struct Shared<T> {
    state: Mutex<State<T>>,
    wake: Condvar,
}

struct State<T> {
    queue: VecDeque<T>,
    closed: bool,
    error: Option<Error>,
}

impl<T: Send + 'static> BackgroundWriter<T> {
    /// Starts the worker. `depth` items may wait for it; `job` runs once per item, on the
    /// worker or on the caller of [`write`](Self::write).
    pub fn new(depth: usize, job: impl Fn(T) -> Result<()> + Send + Sync + 'static) -> Self {
        let shared = Arc::new(Shared {
            state: Mutex::new(State {
                queue: VecDeque::with_capacity(depth),
                closed: false,
                error: None,
            }),
            wake: Condvar::new(),
        });
        let job: Job<T> = Arc::new(job);
        let worker = {
            let (shared, job) = (shared.clone(), job.clone());
            std::thread::spawn(move || {
                crate::gpu::host::yield_to_rendering();
                while let Some(item) = next(&shared) {
                    if let Err(e) = job(item) {
                        let mut s = lock(&shared);
                        s.error.get_or_insert(e);
                        s.closed = true;
                        s.queue.clear();
                    }
                }
            })
        };
        Self {
            shared,
            job,
            depth: depth.max(1),
            worker: Some(worker),
        }
    }

    /// Queues `item`, or runs the job on this thread when the queue is full. Returns the
    /// worker's first error, if it has met one.
    pub fn write(&self, item: T) -> Result<()> {
        let mut s = lock(&self.shared);
        if let Some(e) = s.error.take() {
            return Err(e);
        }
        if s.queue.len() < self.depth {
            s.queue.push_back(item);
            drop(s);
            self.shared.wake.notify_one();
            return Ok(());
        }
        drop(s);
        (self.job)(item)
    }

    /// Runs what is still queued on this thread, waits for the worker's current job and
    /// returns the first error of either.
    pub fn finish(mut self) -> Result<()> {
        let mine = loop {
            let item = {
                let mut s = lock(&self.shared);
                if s.error.is_some() {
                    break Ok(());
                }
                s.queue.pop_front()
            };
            match item {
                Some(item) => {
                    if let Err(e) = (self.job)(item) {
                        break Err(e);
                    }
                }
                None => break Ok(()),
            }
        };
        self.close();
        let theirs = lock(&self.shared).error.take();
        mine?;
        theirs.map_or(Ok(()), Err)
    }

    fn close(&mut self) {
        lock(&self.shared).closed = true;
        self.shared.wake.notify_all();
        if let Some(w) = self.worker.take() {
            // A panicking job is a bug; its message has already gone to stderr.
            let _ = w.join();
        }
    }
}

impl<T: Send + 'static> Drop for BackgroundWriter<T> {
    /// Without [`finish`](Self::finish) (an early return on the render thread), the worker
    /// still does what is queued: those images were rendered and are written.
    fn drop(&mut self) {
        self.close();
    }
}

/// The worker's next item; `None` once the writer is closed and drained.
fn next<T>(shared: &Shared<T>) -> Option<T> {
    let mut s = lock(shared);
    loop {
        if let Some(item) = s.queue.pop_front() {
            return Some(item);
        }
        if s.closed {
            return None;
        }
        s = shared.wake.wait(s).unwrap_or_else(|p| p.into_inner());
    }
}

fn lock<T>(shared: &Shared<T>) -> MutexGuard<'_, State<T>> {
    // A job never panics while holding the lock, so a poisoned lock still holds valid state.
    shared.state.lock().unwrap_or_else(|p| p.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    #[test]
    fn every_item_runs_once_whether_queued_or_run_inline() {
        let sum = Arc::new(AtomicUsize::new(0));
        let count = Arc::new(AtomicUsize::new(0));
        let (s, c) = (sum.clone(), count.clone());
        let w = BackgroundWriter::new(2, move |x: usize| {
            std::thread::sleep(std::time::Duration::from_micros(200));
            s.fetch_add(x, Ordering::SeqCst);
            c.fetch_add(1, Ordering::SeqCst);
            Ok(())
        });
        for x in 1..=50 {
            w.write(x).unwrap();
        }
        w.finish().unwrap();
        assert_eq!(count.load(Ordering::SeqCst), 50);
        assert_eq!(sum.load(Ordering::SeqCst), 50 * 51 / 2);
    }

    #[test]
    fn a_full_queue_runs_jobs_on_the_caller_and_drop_still_runs_the_queued_ones() {
        let caller = std::thread::current().id();
        let on_caller = Arc::new(AtomicUsize::new(0));
        let count = Arc::new(AtomicUsize::new(0));
        let (o, c) = (on_caller.clone(), count.clone());
        let w = BackgroundWriter::new(2, move |_: u32| {
            std::thread::sleep(std::time::Duration::from_millis(2));
            if std::thread::current().id() == caller {
                o.fetch_add(1, Ordering::SeqCst);
            }
            c.fetch_add(1, Ordering::SeqCst);
            Ok(())
        });
        // Ten 2 ms jobs submitted at once cannot all wait in a queue of two.
        for x in 0..10 {
            w.write(x).unwrap();
        }
        drop(w);
        assert_eq!(count.load(Ordering::SeqCst), 10);
        assert!(on_caller.load(Ordering::SeqCst) >= 1);
    }

    #[test]
    fn a_worker_error_reaches_the_caller() {
        let w = BackgroundWriter::new(4, |x: u32| {
            if x == 3 {
                Err(Error::Usage(format!("item {x} failed")))
            } else {
                Ok(())
            }
        });
        let mut first = None;
        for x in 0..20 {
            if let Err(e) = w.write(x) {
                first = Some(e);
                break;
            }
        }
        let err = match first {
            Some(e) => e,
            None => w.finish().unwrap_err(),
        };
        assert_eq!(err.to_string(), "item 3 failed");
    }
}
