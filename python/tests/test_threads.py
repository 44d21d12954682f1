"""One Renderer shared by Python threads: the GIL is released while rendering, and every
thread's images are those of renders one after another."""

import threading
import time

import numpy as np

from conftest import look_at_pose, small_scene


def test_eight_threads_sharing_one_renderer_match_sequential_renders(gpu):
    scenes = []
    for k in range(8):
        s = small_scene(40 + k, 30)
        s.set_pose(look_at_pose([6 * np.sin(k), 0.5 * k - 2, 6 * np.cos(k)]))
        scenes.append(s)
    sequential = [gpu.render(s) for s in scenes]
    results = [None] * len(scenes)
    errors = []
    start = threading.Barrier(len(scenes))

    def work(k):
        try:
            start.wait()
            for _ in range(3):
                img = gpu.render(scenes[k])
                if results[k] is not None and not np.array_equal(results[k], img):
                    raise AssertionError(f"thread {k}: renders differ")
                results[k] = img
        except BaseException as e:  # reported below, on the main thread
            errors.append(e)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(len(scenes))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    for k, (a, b) in enumerate(zip(results, sequential)):
        assert np.array_equal(a, b), k


def test_renders_release_the_interpreter(cpu):
    # While one thread renders a large image on the CPU reference, the main thread keeps
    # running Python. Had the render held the GIL, no step of the main thread could fall
    # inside the render's middle (a switch happens only at its start or end).
    s = small_scene(640, 480)
    window = []
    done = threading.Event()

    def work():
        window.append(time.perf_counter())
        cpu.render(s)
        window.append(time.perf_counter())
        done.set()

    t = threading.Thread(target=work)
    t.start()
    stamps = []
    while not done.is_set():
        stamps.append(time.perf_counter())
    t.join()
    t0, t1 = window
    assert t1 - t0 > 0.02, "the render was too short to tell"
    lo, hi = t0 + 0.2 * (t1 - t0), t1 - 0.2 * (t1 - t0)
    inside = sum(lo < x < hi for x in stamps)
    assert inside > 100, (inside, t1 - t0)
