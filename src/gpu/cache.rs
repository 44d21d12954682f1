//! A persistent `VkPipelineCache`, one file per device and driver.
//!
//! The file lives in `$SHEEN_CACHE_DIR`, else `$XDG_CACHE_HOME/sheen`, else
//! `~/.cache/sheen`, and its name carries the vendor, device, driver version and the
//! driver's `pipelineCacheUUID`, so a driver update or another GPU never reads a stale cache.
//! The header inside is checked too before the data is handed to the driver.

use super::context::Device;
use super::error::VkResultExt;
use crate::Result;
use ash::vk;
use std::hash::{Hash, Hasher};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

/// The pipeline cache and where it persists.
pub(crate) struct PipelineCache {
    raw: vk::PipelineCache,
    path: Option<PathBuf>,
    /// Bytes of valid cache data loaded from disk at start (0: a cold cache).
    pub loaded_bytes: usize,
    /// A hash of what the file holds now, so that unchanged data is not written again.
    on_disk: Mutex<Option<u64>>,
    device: Arc<Device>,
}

fn digest(data: &[u8]) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    data.hash(&mut h);
    h.finish()
}

/// Where sheen keeps what it caches between runs (pipelines, calibrations).
pub(crate) fn cache_dir() -> Option<PathBuf> {
    let var = |k: &str| {
        std::env::var_os(k)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    var("SHEEN_CACHE_DIR")
        .or_else(|| var("XDG_CACHE_HOME").map(|d| d.join("sheen")))
        .or_else(|| var("HOME").map(|h| h.join(".cache").join("sheen")))
}

impl PipelineCache {
    /// Opens the cache; `persistent` false (`--no-cache`) keeps it in memory only.
    pub fn new(device: &Arc<Device>, persistent: bool) -> Result<Self> {
        let props = &device.properties;
        let uuid: String = props
            .pipeline_cache_uuid
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        let path = if persistent {
            cache_dir().map(|d| {
                d.join(format!(
                    "pipelines-{:04x}-{:04x}-{:08x}-{uuid}.bin",
                    props.vendor_id, props.device_id, props.driver_version
                ))
            })
        } else {
            None
        };
        let data = path
            .as_ref()
            .and_then(|p| std::fs::read(p).ok())
            .filter(|d| header_matches(d, props))
            .unwrap_or_default();
        let info = vk::PipelineCacheCreateInfo::default().initial_data(&data);
        // SAFETY: the initial data passed the header check for this device; drivers also
        // validate it and start empty on a mismatch.
        device.fault("vkCreatePipelineCache")?;
        let raw = unsafe { device.raw.create_pipeline_cache(&info, None) }
            .ctx("vkCreatePipelineCache")?;
        Ok(PipelineCache {
            raw,
            path,
            loaded_bytes: data.len(),
            on_disk: Mutex::new((!data.is_empty()).then(|| digest(&data))),
            device: device.clone(),
        })
    }

    pub fn raw(&self) -> vk::PipelineCache {
        self.raw
    }

    /// Where the cache persists, if it does.
    pub fn path(&self) -> Option<&PathBuf> {
        self.path.as_ref()
    }

    /// Writes the cache back (atomically) if its data changed. A failure only costs the next
    /// run its warm start, so it is reported, not fatal. Skipping unchanged data matters on
    /// drivers that cache nothing (lavapipe returns the 32-byte header): the write and its
    /// fsync would otherwise sit between the pipelines and the first image of every run.
    pub fn save(&self) -> std::result::Result<(), String> {
        let Some(path) = &self.path else {
            return Ok(());
        };
        // SAFETY: the cache is live; no pipeline creation is running concurrently.
        let data = unsafe { self.device.raw.get_pipeline_cache_data(self.raw) }
            .map_err(|e| e.to_string())?;
        let mut on_disk = self.on_disk.lock().unwrap_or_else(|p| p.into_inner());
        let d = digest(&data);
        if *on_disk == Some(d) {
            return Ok(());
        }
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
        crate::image::write_atomic(path, &data).map_err(|e| e.to_string())?;
        *on_disk = Some(d);
        Ok(())
    }
}

/// Checks the `VkPipelineCacheHeaderVersionOne` at the start of `data`.
fn header_matches(data: &[u8], props: &vk::PhysicalDeviceProperties) -> bool {
    if data.len() < 32 {
        return false;
    }
    let u32_at = |i: usize| u32::from_le_bytes([data[i], data[i + 1], data[i + 2], data[i + 3]]);
    u32_at(0) >= 32
        && u32_at(4) == 1
        && u32_at(8) == props.vendor_id
        && u32_at(12) == props.device_id
        && data[16..32] == props.pipeline_cache_uuid
}

impl Drop for PipelineCache {
    fn drop(&mut self) {
        if self.device.abandoned() {
            // A hung device's work may still read this: leave it (`Device::abandon`).
            return;
        }
        // SAFETY: no pipeline creation uses the cache any more.
        unsafe { self.device.raw.destroy_pipeline_cache(self.raw, None) };
    }
}
