//! What sheen does differently on one driver, and why. Each difference is decided from the
//! driver's `VkDriverId` (`VkPhysicalDeviceDriverProperties`, core in Vulkan 1.2), never
//! from a device name, so that no other driver pays for it.
//!
//! **lavapipe inlines uniform values into branches.** Mesa's lavapipe (22.3 here) looks at
//! every shader of more than 100 SSA values, when the pipeline is created, for `if`
//! conditions and loop bounds that read only uniform-block values at constant offsets
//! (`lvp_find_inlinable_uniforms` in `lvp_inline_uniforms.c`). Where it finds one, it does
//! not compile the stage with the pipeline: at the first draw that binds the pipeline with
//! its uniform buffers newly bound, `update_inline_shader_state` (`lvp_execute.c`) clones
//! the stage's NIR, writes the values in as constants (`lvp_inline_uniforms`), optimizes
//! and compiles the clone. If that removed at least half the shader's SSA values (or the
//! stage is marked `must_inline`) it keeps doing so, and from then on compiles a new clone
//! at every such draw: every frame, since a frame binds its descriptor set anew. Each
//! clone is allocated under the pipeline's own NIR, so it is freed only when the pipeline
//! is destroyed, and the shader state compiled from it is never deleted. A kept pipeline
//! therefore grows memory by about 160 KiB a frame (a flat sphere at 64x48) and pays an
//! LLVM compile each frame, for as long as it lives; docs/reliability.md has the
//! experiments.
//!
//! sheen's shaders had two such conditions, both on the `Frame` block: the orthographic
//! test of `view_dir` and the generic path's light count. On lavapipe they read those
//! values through `opaque()` (interface.glsl), which the compiler cannot trace to a
//! uniform block, so no stage of a sheen pipeline is ever inlined: each is compiled once,
//! with its pipeline. Elsewhere the specialization constant is false and `opaque` is the
//! value itself, folded away by the driver's compiler.

#![forbid(unsafe_code)]

use ash::vk;

/// Whether `driver` inlines uniform values into branches (lavapipe, every version: Mesa
/// 23 keeps one variant per distinct value instead of one per draw, still compiled at draw
/// time and never let go), so that sheen's shaders hide them from it
/// (`SPEC_OPAQUE_UNIFORMS`).
pub(crate) fn hides_uniform_branches(driver: vk::DriverId) -> bool {
    driver == vk::DriverId::MESA_LLVMPIPE
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_lavapipe_gets_the_opaque_uniforms() {
        assert!(hides_uniform_branches(vk::DriverId::MESA_LLVMPIPE));
        for other in [
            vk::DriverId::NVIDIA_PROPRIETARY,
            vk::DriverId::MESA_RADV,
            vk::DriverId::INTEL_OPEN_SOURCE_MESA,
            vk::DriverId::AMD_PROPRIETARY,
            vk::DriverId::MOLTENVK,
            vk::DriverId::default(),
        ] {
            assert!(!hides_uniform_branches(other), "{other:?}");
        }
    }
}
