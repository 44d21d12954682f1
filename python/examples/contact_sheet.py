"""Renders a mesh from 36 poses around it into one contact sheet (a 6 x 6 grid PNG).

    python examples/contact_sheet.py [MESH.obj|.ply|.stl ...] [-o sheet.png]

With trimesh installed, any file trimesh reads is loaded by trimesh and handed to sheen as
arrays; without one, sheen draws its built-in torus. The 36
poses are rendered in one `render_poses` call: the scene's pipelines are built once.
"""

import argparse
import time

import numpy as np

import sheen


def orbit(radius: float, k: int, height: float = 0.35) -> np.ndarray:
    """``k`` OpenGL camera-to-world poses on a circle around the origin, looking at it."""
    poses = []
    for a in np.linspace(0, 2 * np.pi, k, endpoint=False):
        eye = radius * np.array([np.sin(a), height, np.cos(a)])
        z = eye / np.linalg.norm(eye)
        x = np.cross([0.0, 1.0, 0.0], z)
        x /= np.linalg.norm(x)
        y = np.cross(z, x)
        m = np.eye(4)
        m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, y, z, eye
        poses.append(m)
    return np.stack(poses)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mesh", nargs="?", help="a mesh file trimesh can read (default: a torus)")
    ap.add_argument("-o", "--out", default="contact_sheet.png")
    ap.add_argument("--size", type=int, default=160, help="pixels per tile")
    ap.add_argument("--backend", default="gpu", choices=["gpu", "cpu"])
    args = ap.parse_args()

    scene = sheen.Scene.from_dict(
        {
            "output": {"width": args.size, "height": args.size, "background": [1, 1, 1], "msaa": 4},
            "camera": {"fov_y_degrees": 35},
            "light": [
                {"type": "point", "position": [3, 4, 5], "attenuation": [1, 0, 0.01]},
                {"type": "directional", "direction": [-1, -0.3, -0.6], "intensity": [0.35, 0.35, 0.4]},
                # From behind, so that the far side of the orbit is lit too.
                {"type": "directional", "direction": [0.4, -0.5, 1.0], "intensity": [0.45, 0.4, 0.35]},
            ],
        }
    )
    material = {"kd": [0.25, 0.5, 0.85], "ks": [0.4, 0.4, 0.4], "shininess": 48}
    if args.mesh:
        import trimesh  # only for reading the file; sheen takes the arrays

        m = trimesh.load(args.mesh, force="mesh")
        m.apply_translation(-m.bounding_box.centroid)
        m.apply_scale(2.0 / m.extents.max())
        scene.add_object(m, shading="phong", material=material)
    else:
        scene.add_object("torus", shading="phong", rotate_degrees=[60, 0, 0], material=material)

    renderer = sheen.Renderer(args.backend)
    t = time.perf_counter()
    tiles = renderer.render_poses(scene, orbit(4.5, 36))
    ms = (time.perf_counter() - t) * 1e3
    k, h, w, _ = tiles.shape
    sheet = tiles.reshape(6, 6, h, w, 4).transpose(0, 2, 1, 3, 4).reshape(6 * h, 6 * w, 4)
    sheen.Image(sheet).save(args.out)
    print(f"{k} views of {w}x{h} on {renderer.device} in {ms:.0f} ms; wrote {args.out}")


if __name__ == "__main__":
    main()
