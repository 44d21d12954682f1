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
    # on the device, so neither sheen nor the driver has anything to accumulate. All three
    # techniques, the flat sphere bound first: the scene lavapipe once grew on by a
    # compiled shader a frame (docs/reliability.md).
    r = sheen.Renderer("gpu")
    s = small_scene(32, 24)
    probe = r.render(s)
    for _ in range(1000):  # warm-up, as above
        r.render(s)
    steady = r.stats()
    assert steady["kept_scenes"] == 1 and steady["live"]["descriptor_pools"] == 1
    assert steady["pipelines_built"] == 3 and steady["hides_uniform_branches"] is True
    start = rss_kib()
    for i in range(9000):
        img = r.render(s)
        if i % 1500 == 0:
            assert np.array_equal(img, probe)
            now = r.stats()
            assert now["live"] == steady["live"] and now["pipelines_built"] == 3
    grown = rss_kib() - start
    assert grown < 1024, f"resident memory grew by {grown} KiB over 9,000 GPU renders"
    heap = r.stats()["heap_kib"] - steady["heap_kib"]
    assert heap < 1024, f"the heap grew by {heap} KiB over 9,000 GPU renders"
    # Let go, the kept scene leaves only the kept pipelines behind.
    r.forget_kept_scenes()
    left = r.live_objects()
    # Only the idle one-off command buffers of staged uploads keep a fence.
    fences = left["fences"] - left["idle_commands"]
    assert (left["buffers"], left["images"], left["descriptor_pools"], fences) == (0, 0, 0, 0)
    assert left["pipelines"] == steady["live"]["pipelines"] == 3
    cpu = sheen.Renderer("cpu")
    assert cpu.live_objects() is None
    st = cpu.stats()
    assert st["live"] is None and st["kept_pipelines"] is None and st["resident_kib"] > 0
