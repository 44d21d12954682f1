//! Failure points: every creation, allocation, recording, submit and wait step in the
//! Vulkan layer calls [`Faults::check`] first, and an armed device makes its n-th step fail
//! as the driver would: out of device or host memory, the device lost, or a wait that does
//! not end in time. Walking n over every step shows that each error path frees what it
//! made and that the renderer recovers (docs/reliability.md, the fault matrix).
//!
//! Tests arm a device directly ([`Faults::arm`]). A process is armed with `SHEEN_FAULT`
//! (`KIND@STEP` or `KIND@STEP#N`: the N-th such step from the first device's creation,
//! 0 by default), so that a user's own pipeline can be tried against a lost device: the
//! first device the process opens takes it, and a device opened again after the failure
//! does not, as a device reset by its driver would not fail again. Disarmed, a check is
//! one relaxed atomic load.

use crate::{Error, Result};
use std::sync::atomic::{AtomicBool, AtomicI64, Ordering};
use std::sync::Mutex;

/// What an armed failure point returns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FaultKind {
    /// `VK_ERROR_OUT_OF_DEVICE_MEMORY`.
    OutOfDeviceMemory,
    /// `VK_ERROR_OUT_OF_HOST_MEMORY`.
    OutOfHostMemory,
    /// `VK_ERROR_DEVICE_LOST`.
    DeviceLost,
    /// A wait that did not end within the GPU timeout ([`Error::GpuTimeout`]).
    Timeout,
}

impl FaultKind {
    /// Every kind, by the names `SHEEN_FAULT` takes.
    pub const ALL: [(&'static str, FaultKind); 4] = [
        ("out_of_device_memory", FaultKind::OutOfDeviceMemory),
        ("out_of_host_memory", FaultKind::OutOfHostMemory),
        ("device_lost", FaultKind::DeviceLost),
        ("timeout", FaultKind::Timeout),
    ];

    /// The error `step` returns when this fault is injected there.
    fn error(self, step: &'static str) -> Error {
        let code = match self {
            FaultKind::OutOfHostMemory => -1,
            FaultKind::OutOfDeviceMemory => -2,
            FaultKind::DeviceLost => -4,
            FaultKind::Timeout => {
                return Error::GpuTimeout {
                    call: step,
                    seconds: 0.0,
                }
            }
        };
        Error::Vulkan {
            call: step,
            result: crate::VkCode::from_raw(code),
        }
    }
}

/// A failure armed for one device: its kind, the steps it counts, and the steps left.
pub(crate) struct Faults {
    armed: AtomicBool,
    /// Steps left before the armed failure.
    countdown: AtomicI64,
    /// The kind, and the one step name counted (`None`: every step).
    what: Mutex<(FaultKind, Option<String>)>,
    hit: Mutex<Option<&'static str>>,
}

impl Default for Faults {
    fn default() -> Self {
        Faults {
            armed: AtomicBool::new(false),
            countdown: AtomicI64::new(-1),
            what: Mutex::new((FaultKind::OutOfDeviceMemory, None)),
            hit: Mutex::new(None),
        }
    }
}

/// Whether `SHEEN_FAULT` was taken by a device already.
static ENV_TAKEN: AtomicBool = AtomicBool::new(false);

impl Faults {
    /// A device's failure points: armed from `SHEEN_FAULT` if this is the process's first
    /// device and it is set; a value that does not parse is an error naming it.
    pub fn from_env() -> Result<Self> {
        let faults = Faults::default();
        let Some(value) = std::env::var("SHEEN_FAULT").ok().filter(|v| !v.is_empty()) else {
            return Ok(faults);
        };
        let (kind, step, n) = parse(&value).ok_or_else(|| {
            let kinds: Vec<&str> = FaultKind::ALL.iter().map(|(n, _)| *n).collect();
            Error::Usage(format!(
                "SHEEN_FAULT={value:?}: expected KIND@STEP or KIND@STEP#N, KIND one of {}",
                kinds.join(", ")
            ))
        })?;
        if !ENV_TAKEN.swap(true, Ordering::SeqCst) {
            faults.arm_at(kind, Some(step), n);
        }
        Ok(faults)
    }

    /// `Err` where this is the armed step.
    #[inline]
    pub fn check(&self, step: &'static str) -> Result<()> {
        if !self.armed.load(Ordering::Relaxed) {
            return Ok(());
        }
        self.check_armed(step)
    }

    #[cold]
    fn check_armed(&self, step: &'static str) -> Result<()> {
        let (kind, only) = lock(&self.what).clone();
        if only.as_deref().is_some_and(|s| s != step) {
            return Ok(());
        }
        // Only the step that takes the count from 0 to -1 fails; later ones pass.
        if self.countdown.fetch_sub(1, Ordering::SeqCst) == 0 {
            self.armed.store(false, Ordering::SeqCst);
            *lock(&self.hit) = Some(step);
            return Err(kind.error(step));
        }
        Ok(())
    }

    /// Fails the `n`-th step from now (0: the next one) with out of device memory.
    #[cfg(test)]
    pub fn arm(&self, n: i64) {
        self.arm_at(FaultKind::OutOfDeviceMemory, None, n);
    }

    /// Fails the `n`-th step from now named `step` (every step where `None`) with `kind`.
    pub fn arm_at(&self, kind: FaultKind, step: Option<String>, n: i64) {
        *lock(&self.hit) = None;
        *lock(&self.what) = (kind, step);
        self.countdown.store(n, Ordering::SeqCst);
        self.armed.store(true, Ordering::SeqCst);
    }

    #[cfg(test)]
    pub fn disarm(&self) {
        self.armed.store(false, Ordering::SeqCst);
    }

    /// The step that failed since it was armed, if the count reached it.
    pub fn hit(&self) -> Option<&'static str> {
        *lock(&self.hit)
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// `KIND@STEP` or `KIND@STEP#N`.
fn parse(value: &str) -> Option<(FaultKind, String, i64)> {
    let (kind, rest) = value.split_once('@')?;
    let kind = FaultKind::ALL
        .iter()
        .find(|(name, _)| *name == kind)
        .map(|(_, k)| *k)?;
    let (step, n) = match rest.rsplit_once('#') {
        Some((step, n)) => (step, n.parse().ok().filter(|n: &i64| *n >= 0)?),
        None => (rest, 0),
    };
    (!step.is_empty()).then(|| (kind, step.to_string(), n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_variable_names_a_kind_a_step_and_which_of_them() {
        assert_eq!(
            parse("device_lost@vkQueueSubmit"),
            Some((FaultKind::DeviceLost, "vkQueueSubmit".into(), 0))
        );
        assert_eq!(
            parse("out_of_device_memory@allocate buffer memory#3"),
            Some((
                FaultKind::OutOfDeviceMemory,
                "allocate buffer memory".into(),
                3
            ))
        );
        for bad in [
            "",
            "device_lost",
            "lost@vkQueueSubmit",
            "timeout@",
            "timeout@vkWaitForFences#-1",
            "timeout@vkWaitForFences#x",
        ] {
            assert_eq!(parse(bad), None, "{bad}");
        }
    }

    #[test]
    fn an_armed_step_fails_once_with_its_kind_and_only_its_name_counts() {
        let f = Faults::default();
        assert!(f.check("vkCreateBuffer").is_ok());
        f.arm_at(FaultKind::DeviceLost, Some("vkQueueSubmit".into()), 1);
        assert!(f.check("vkCreateBuffer").is_ok());
        assert!(f.check("vkQueueSubmit").is_ok());
        let e = f.check("vkQueueSubmit").unwrap_err();
        assert!(e.loses_device(), "{e}");
        assert!(e
            .to_string()
            .contains("vkQueueSubmit failed: ERROR_DEVICE_LOST"));
        assert_eq!(f.hit(), Some("vkQueueSubmit"));
        assert!(f.check("vkQueueSubmit").is_ok(), "it fails once");
        f.arm_at(FaultKind::Timeout, None, 0);
        let e = f.check("vkWaitForFences").unwrap_err();
        assert!(matches!(e, Error::GpuTimeout { .. }) && e.loses_device());
        f.arm_at(FaultKind::OutOfHostMemory, None, 0);
        let e = f.check("vkCreateImage").unwrap_err();
        assert!(!e.loses_device());
        assert!(e.to_string().contains("ERROR_OUT_OF_HOST_MEMORY"), "{e}");
    }
}
