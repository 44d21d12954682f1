"""A renderer used for 10,000 renders in a loop keeps its resident memory flat: the arrays
handed to numpy are freed with them, and nothing in the binding accumulates."""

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


def test_gpu_renders_leave_nothing_alive_on_the_device(gpu):
    # The GPU backend's own objects and allocator bytes return to the same values after
    # every render: 1,000 renders later, nothing of sheen's has accumulated. (Resident
    # memory is not asserted here: lavapipe keeps a few KiB a render of its own; see
    # docs/performance.md#kept-pipelines.)
    s = small_scene(32, 24)
    probe = gpu.render(s)
    for _ in range(100):
        gpu.render(s)
    steady = gpu.live_objects()
    assert steady["pipelines"] == 3 and steady["descriptor_pools"] == 0
    for i in range(1000):
        img = gpu.render(s)
        if i % 250 == 0:
            assert np.array_equal(img, probe)
            assert gpu.live_objects() == steady
    assert gpu.live_objects() == steady
    assert sheen.Renderer("cpu").live_objects() is None
