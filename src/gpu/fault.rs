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

/// Every failure point's step name, the names `SHEEN_FAULT` and
/// [`super::GpuRenderer::arm_fault`] take: the Vulkan calls that can fail and the two
/// allocations. A test holds it to the calls in the source, so a step added there and not
/// here fails it.
pub const STEPS: [&str; 23] = [
    "allocate buffer memory",
    "allocate image memory",
    "vkAllocateCommandBuffers",
    "vkAllocateDescriptorSets",
    "vkBeginCommandBuffer",
    "vkBindBufferMemory",
    "vkBindImageMemory",
    "vkCreateBuffer",
    "vkCreateCommandPool",
    "vkCreateDescriptorPool",
    "vkCreateDescriptorSetLayout",
    "vkCreateFence",
    "vkCreateGraphicsPipelines",
    "vkCreateImage",
    "vkCreateImageView",
    "vkCreatePipelineCache",
    "vkCreatePipelineLayout",
    "vkCreateQueryPool",
    "vkCreateSampler",
    "vkCreateShaderModule",
    "vkEndCommandBuffer",
    "vkQueueSubmit",
    "vkWaitForFences",
];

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
    /// device and it is set; a value that does not parse, or names a step there is none
    /// of, is an error naming it (a fault test with a typo would otherwise pass without
    /// injecting anything).
    pub fn from_env() -> Result<Self> {
        let faults = Faults::default();
        let Some(value) = std::env::var("SHEEN_FAULT").ok().filter(|v| !v.is_empty()) else {
            return Ok(faults);
        };
        let (kind, step, n) = parse(&value).map_err(Error::Usage)?;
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

/// `KIND@STEP` or `KIND@STEP#N`, STEP one of [`STEPS`]; else the one line saying what is
/// wrong.
fn parse(value: &str) -> std::result::Result<(FaultKind, String, i64), String> {
    let form = || {
        let kinds: Vec<&str> = FaultKind::ALL.iter().map(|(n, _)| *n).collect();
        format!(
            "SHEEN_FAULT={value:?}: expected KIND@STEP or KIND@STEP#N, KIND one of {}",
            kinds.join(", ")
        )
    };
    let (kind, rest) = value.split_once('@').ok_or_else(form)?;
    let kind = FaultKind::ALL
        .iter()
        .find(|(name, _)| *name == kind)
        .map(|(_, k)| *k)
        .ok_or_else(form)?;
    let (step, n) = match rest.rsplit_once('#') {
        Some((step, n)) => (
            step,
            n.parse().ok().filter(|n: &i64| *n >= 0).ok_or_else(form)?,
        ),
        None => (rest, 0),
    };
    if step.is_empty() {
        return Err(form());
    }
    if !STEPS.contains(&step) {
        return Err(format!(
            "SHEEN_FAULT={value:?}: no step is named {step:?}; the steps are {}",
            STEPS.join(", ")
        ));
    }
    Ok((kind, step.to_string(), n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_variable_names_a_kind_a_step_and_which_of_them() {
        assert_eq!(
            parse("device_lost@vkQueueSubmit"),
            Ok((FaultKind::DeviceLost, "vkQueueSubmit".into(), 0))
        );
        assert_eq!(
            parse("out_of_device_memory@allocate buffer memory#3"),
            Ok((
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
            let e = parse(bad).unwrap_err();
            assert!(e.contains("expected KIND@STEP"), "{bad}: {e}");
        }
        let e = parse("device_lost@vkQueueSubmitt#2").unwrap_err();
        assert!(
            e.starts_with("SHEEN_FAULT=\"device_lost@vkQueueSubmitt#2\": no step is named \"vkQueueSubmitt\"; the steps are allocate buffer memory, "),
            "{e}"
        );
        assert!(!e.contains('\n') && e.contains("vkWaitForFences"), "{e}");
    }

    #[test]
    fn the_steps_are_exactly_the_failure_points_in_the_source() {
        // Every name the Vulkan layer passes to a failure point (the device's `fault` and
        // its faults' `check`, each called with the step's name), read from the source.
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/gpu");
        let mut found = std::collections::BTreeSet::new();
        for entry in std::fs::read_dir(&dir).unwrap() {
            let text = std::fs::read_to_string(entry.unwrap().path()).unwrap();
            for call in ["fault(\"", "check(\""] {
                for piece in text.split(call).skip(1) {
                    let name = piece.split('"').next().unwrap();
                    if !name.contains('{') && !name.is_empty() {
                        found.insert(name.to_string());
                    }
                }
            }
        }
        let listed: std::collections::BTreeSet<String> =
            STEPS.iter().map(|s| s.to_string()).collect();
        let missing: Vec<_> = found.difference(&listed).collect();
        assert!(
            missing.is_empty(),
            "failure points missing from STEPS: {missing:?}"
        );
        let unused: Vec<_> = listed.difference(&found).collect();
        assert!(
            unused.is_empty(),
            "STEPS names no failure point: {unused:?}"
        );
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
