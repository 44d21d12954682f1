"""One renderer, the same small scene rendered again and again: resident memory and time per
render, block by block. The figures of docs/performance.md#kept-pipelines come from it.

    python python/examples/render_loop.py [--renders 3000] [--block 500] [--backend gpu]
"""

import argparse
import time

import sheen


def rss_kib() -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--renders", type=int, default=3000)
    ap.add_argument("--block", type=int, default=500)
    ap.add_argument("--backend", default="gpu", choices=["gpu", "cpu"])
    args = ap.parse_args()
    r = sheen.Renderer(args.backend)
    scene = sheen.Scene.from_dict(
        {
            "output": {"width": 64, "height": 40},
            "light": [{"type": "point"}, {"type": "directional", "intensity": [0.3, 0.3, 0.3]}],
            "object": [
                {"mesh": "sphere", "shading": "flat", "subdivisions": 12, "translate": [-1.6, 0, 0]},
                {"mesh": "torus", "shading": "gouraud", "subdivisions": 12},
                {"mesh": "cube", "shading": "phong", "subdivisions": 4, "translate": [1.6, 0, 0], "scale": [0.6, 0.6, 0.6]},
            ],
        }
    )
    probe = r.render(scene)
    for _ in range(args.block):  # warm-up: allocator arenas and kept pipelines settle
        r.render(scene)
    start = rss_kib()
    print(f"{r.device}; after {args.block} warm-up renders: {start / 1024:.1f} MiB resident")
    done = 0
    while done < args.renders:
        t = time.perf_counter()
        for _ in range(args.block):
            img = r.render(scene)
        ms = (time.perf_counter() - t) / args.block * 1e3
        done += args.block
        same = (img == probe).all()
        print(f"{done:>8} renders: {rss_kib() / 1024:7.1f} MiB ({(rss_kib() - start) / 1024:+.1f}), {ms:.2f} ms a render, probe {'identical' if same else 'DIFFERENT'}")


if __name__ == "__main__":
    main()
