//! Failure points for tests: every creation, recording and submit step in the Vulkan layer
//! calls [`Faults::check`] first, and a test build can arm a device so that its n-th step
//! fails as the Vulkan call would (`VK_ERROR_OUT_OF_DEVICE_MEMORY`). Walking n over every
//! step shows that each error path frees what it made and leaves the device usable.
//!
//! Outside `cfg(test)` the type is empty and `check` is an inlined `Ok(())`.

#[cfg(test)]
#[allow(clippy::items_after_test_module)]
mod armed {
    use crate::{Error, Result};
    use std::sync::atomic::{AtomicI64, Ordering};
    use std::sync::Mutex;

    /// Steps left before the armed failure (negative: disarmed), and the steps seen.
    pub(crate) struct Faults {
        countdown: AtomicI64,
        hit: Mutex<Option<&'static str>>,
    }

    impl Default for Faults {
        fn default() -> Self {
            Faults {
                countdown: AtomicI64::new(-1),
                hit: Mutex::new(None),
            }
        }
    }

    impl Faults {
        pub fn check(&self, step: &'static str) -> Result<()> {
            // Only the step that takes the count from 0 to -1 fails; later ones pass.
            if self.countdown.fetch_sub(1, Ordering::SeqCst) == 0 {
                *self.hit.lock().unwrap_or_else(|p| p.into_inner()) = Some(step);
                return Err(Error::Vulkan {
                    call: step,
                    result: crate::VkCode::from_raw(-2),
                });
            }
            Ok(())
        }

        /// Fails the `n`-th step from now (0: the next one).
        pub fn arm(&self, n: i64) {
            *self.hit.lock().unwrap_or_else(|p| p.into_inner()) = None;
            self.countdown.store(n, Ordering::SeqCst);
        }

        pub fn disarm(&self) {
            self.countdown.store(i64::MIN / 2, Ordering::SeqCst);
        }

        /// The step that failed since `arm`, if the count reached it.
        pub fn hit(&self) -> Option<&'static str> {
            *self.hit.lock().unwrap_or_else(|p| p.into_inner())
        }
    }
}

#[cfg(test)]
pub(crate) use armed::Faults;

/// No failure points outside tests.
#[cfg(not(test))]
#[derive(Default)]
pub(crate) struct Faults;

#[cfg(not(test))]
impl Faults {
    #[inline(always)]
    pub fn check(&self, _step: &'static str) -> crate::Result<()> {
        Ok(())
    }
}
