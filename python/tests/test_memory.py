"""A renderer used for 10,000 renders in a loop keeps its resident memory flat, on the CPU
backend and on the GPU: the arrays handed to numpy are freed with them, nothing in the
binding accumulates, and a scene rendered again creates nothing on the device."""

import numpy as np

import sheen
from conftest import small_scene


def rss_kib() -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise RuntimeError("no VmRSS")


def test_ten_thousand_renders_keep_resident_memory_flat(cpu):
    # The CPU reference: the driver's own allocations (lavapipe keeps some per pipeline
    # made; see issue 28's soak run) stay out of what this measures.
    s = small_scene(16, 12)
    first = cpu.render(s)
    for _ in range(1000):  # warm-up: the allocator's arenas reach their size
        cpu.render(s)
    start = rss_kib()
    for i in range(9000):
        img = cpu.render(s)
        if i % 1500 == 0:
            assert np.array_equal(img, first)
    grown = rss_kib() - start
    assert grown < 1024, f"resident memory grew by {grown} KiB over 9,000 renders"


def test_ten_thousand_gpu_renders_keep_resident_memory_and_device_objects_flat():
    # The scene is kept prepared between renders: after the first, a render creates nothing
    # on the device, so neither sheen nor the driver has anything to accumulate. One
    # technique: lavapipe keeps a few KiB a render of its own for some mixes of techniques
    # in one frame, which sheen bounds but cannot remove (docs/reliability.md).
    r = sheen.Renderer("gpu")
    s = sheen.Scene.from_toml(small_scene(32, 24).to_toml().replace('"flat"', '"phong"').replace('"gouraud"', '"phong"'))
    probe = r.render(s)
    for _ in range(1000):  # warm-up, as above
        r.render(s)
    steady = r.live_objects()
    assert r.kept_scenes()[0] == 1 and steady["descriptor_pools"] == 1
    start = rss_kib()
    for i in range(9000):
        img = r.render(s)
        if i % 1500 == 0:
            assert np.array_equal(img, probe)
            assert r.live_objects() == steady
    grown = rss_kib() - start
    assert grown < 1024, f"resident memory grew by {grown} KiB over 9,000 GPU renders"
    # Let go, the kept scene leaves only the kept pipelines behind.
    r.forget_kept_scenes()
    left = r.live_objects()
    # Only the idle one-off command buffers of staged uploads keep a fence.
    fences = left["fences"] - left["idle_commands"]
    assert (left["buffers"], left["images"], left["descriptor_pools"], fences) == (0, 0, 0, 0)
    assert left["pipelines"] == steady["pipelines"] == 1
    assert sheen.Renderer("cpu").live_objects() is None
