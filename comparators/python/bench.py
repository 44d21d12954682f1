"""sheen from Python against the renderers Python users pick instead, on one scene, in one run.

    PYOPENGL_PLATFORM=egl python comparators/python/bench.py [--scene examples/bench/sphere_2k.toml]
        [--frames 50] [--poses 100] [--json out.json]
    PYOPENGL_PLATFORM=egl python comparators/python/bench.py --shadows
        [--scene examples/shadows/bench/directional.toml] [--frames 30] [--json out.json]

Each peer runs in a process of its own, so that "first image" is timed from the process's
first line (the import included) and peak memory is the peer's alone:
- sheen: `sheen.Renderer("gpu")` on the Vulkan device (lavapipe here), `render` per call and
  `render_poses` for the poses;
- sheen-cpu: the same on the f64 CPU reference (no Vulkan);
- pyrender: `OffscreenRenderer` on EGL (Mesa's llvmpipe here), colour and depth read back as
  pyrender always does;
- moderngl: a standalone EGL context, a Phong program written here, colour read back.

The peers draw the same triangles (sheen's own tessellation of the scene's sphere, handed
over as arrays) at the same size with a point and a directional light; their shading models
differ (pyrender's is metallic-roughness), which changes nothing measured here. Figures are
medians; the table's ratios are the peer's figure over sheen's, from this run only.

With --shadows the peers draw the scene as its file has it instead: every object (sheen's
triangles of each, placed as the file places it, with its kd), the file's camera, ambient,
point and directional lights. sheen renders the file, and the file with `shadows = true`
replaced by `shadows = false`; pyrender renders with `RenderFlags.SHADOWS_DIRECTIONAL` (its
2048² orthographic map per directional light; pyrender has no point-light shadows) and
without. The two variants alternate frame by frame in each process, and the table gives both
per-frame medians, shadowed over unshadowed, and each peer's shadowed frame over sheen's.
"""

import argparse
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
T0 = time.perf_counter()
DEFAULT_SCENE = os.path.join(REPO, "examples", "bench", "sphere_2k.toml")
DEFAULT_PEERS = "sheen,sheen-cpu,pyrender,moderngl"


def orbit(np, k, radius=5.0):
    poses = []
    for a in np.linspace(0, 2 * np.pi, k, endpoint=False):
        eye = np.array([radius * np.sin(a), 1.0, radius * np.cos(a)])
        z = eye / np.linalg.norm(eye)
        x = np.cross([0.0, 1.0, 0.0], z)
        x /= np.linalg.norm(x)
        y = np.cross(z, x)
        m = np.eye(4)
        m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, y, z, eye
        poses.append(m)
    return np.stack(poses)


def median(xs):
    xs = sorted(xs)
    n = len(xs)
    return xs[n // 2] if n % 2 else 0.5 * (xs[n // 2 - 1] + xs[n // 2])


def peak_mib():
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def timed(f, frames):
    for _ in range(3):
        f()
    out = []
    for _ in range(frames):
        t = time.perf_counter()
        f()
        out.append((time.perf_counter() - t) * 1e3)
    return median(out)


def geometry(scene_path):
    """The scene's first object as sheen tessellates it, with its size and camera."""
    import tomllib

    with open(scene_path, "rb") as f:
        table = tomllib.load(f)
    out = table.get("output", {})
    w, h = out.get("width", 640), out.get("height", 480)
    obj = table["object"][0]
    return w, h, obj


def run_sheen(args, backend):
    import numpy as np

    import sheen

    r = sheen.Renderer(backend)
    scene = sheen.Scene.load(args.scene)
    img = r.render(scene)
    first = (time.perf_counter() - T0) * 1e3
    per_call = timed(lambda: r.render(scene), args.frames)
    poses = orbit(np, args.poses)
    r.render_poses(scene, poses[:4])
    t = time.perf_counter()
    batch = r.render_poses(scene, poses)
    poses_ms = (time.perf_counter() - t) * 1e3
    assert batch.shape[0] == args.poses and img[:, :, 3].any()
    # The Python layer's own cost, in this process: the wall time of a render (with its
    # report, parsed) less the time the library reports for it.
    layer = []
    for _ in range(args.frames):
        t = time.perf_counter()
        _, report = r.render(scene, report=True)
        wall = (time.perf_counter() - t) * 1e3
        layer.append(wall - (report["timings_ms"]["total"] - report["timings_ms"]["setup"]))
    library = report["timings_ms"]["total"] - report["timings_ms"]["setup"]
    return {
        "python_layer_us": median(layer) * 1e3,
        "python_layer_pct": 100 * median(layer) / library,
        "device": r.device,
        "first_image_ms": first,
        "frame_ms": per_call,
        "poses_per_s": args.poses / poses_ms * 1e3,
        "pose_ms": poses_ms / args.poses,
        "triangles": report["triangles"],
    }


def sphere_arrays(args):
    """The scene's sphere as sheen tessellates it (its OBJ export would do as well): the
    peers get these triangles, so the work per frame is the same."""
    import numpy as np

    import sheen  # only for the mesh; the timing of sheen itself is in its own process

    w, h, obj = geometry(args.scene)
    v, f = sheen.Mesh.builtin(obj["mesh"], obj.get("subdivisions", 32)).triangles()
    return w, h, np.asarray(v, np.float32), np.asarray(f, np.uint32)


def model_matrix(np, obj):
    """sheen's object transform: T * Rz * Ry * Rx * S (rotations about X, then Y, then Z)."""
    rx, ry, rz = np.radians(obj.get("rotate_degrees", [0.0, 0.0, 0.0]))

    def rot(a, i, j):
        r = np.eye(4)
        r[i, i], r[i, j], r[j, i], r[j, j] = np.cos(a), -np.sin(a), np.sin(a), np.cos(a)
        return r

    t = np.eye(4)
    t[:3, 3] = obj.get("translate", [0.0, 0.0, 0.0])
    return t @ rot(rz, 0, 1) @ rot(ry, 2, 0) @ rot(rx, 1, 2) @ np.diag(list(obj.get("scale", [1.0, 1.0, 1.0])) + [1.0])


def stage_arrays(args):
    """Every object of the scene as sheen tessellates it, in world space, and what else a
    peer needs to draw the file (--shadows): size, camera, ambient, lights, each object's kd."""
    import tomllib

    import numpy as np

    import sheen  # only for the meshes, as in sphere_arrays

    with open(args.scene, "rb") as fh:
        table = tomllib.load(fh)
    out = table.get("output", {})
    arrays, objects = {}, []
    for k, obj in enumerate(table["object"]):
        v, f = sheen.Mesh.builtin(obj["mesh"], obj.get("subdivisions", 32)).triangles()
        v = np.asarray(v, np.float64)
        v = (np.c_[v, np.ones(len(v))] @ model_matrix(np, obj).T)[:, :3]
        arrays[f"v{k}"], arrays[f"f{k}"] = v.astype(np.float32), np.asarray(f, np.uint32)
        # Smooth normals for the curved shapes, a face's own for the flat ones.
        objects.append({"kd": obj.get("material", {}).get("kd", [0.8, 0.2, 0.2]), "smooth": obj["mesh"] in ("sphere", "torus")})
    cam = table.get("camera", {})
    meta = {
        "width": out.get("width", 640),
        "height": out.get("height", 480),
        "background": out.get("background", [0.0, 0.0, 0.0]),
        "camera": {
            "position": cam.get("position", [0.0, 0.0, 5.0]),
            "look_at": cam.get("look_at", [0.0, 0.0, 0.0]),
            "up": cam.get("up", [0.0, 1.0, 0.0]),
            "fov_y_degrees": cam.get("fov_y_degrees", 45.0),
            "near": cam.get("near", 0.1),
            "far": cam.get("far", 100.0),
        },
        "ambient": table.get("ambient", {}).get("intensity", [0.1, 0.1, 0.1]),
        "lights": table.get("light", []),
        "objects": objects,
    }
    triangles = sum(len(arrays[f"f{k}"]) for k in range(len(objects)))
    return meta, arrays, triangles


def look_pose(np, eye, forward, up):
    """A camera-to-world pose looking along `forward` (OpenGL: the camera looks down -z)."""
    z = -np.asarray(forward, float) / np.linalg.norm(forward)
    x = np.cross(up, z)
    if np.linalg.norm(x) < 1e-9:  # forward along up: any perpendicular will do
        x = np.cross([1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 0.0, 1.0], z)
    x /= np.linalg.norm(x)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, np.cross(z, x), z, eye
    return m


def timed_pair(f, g, frames):
    """Medians of f's and g's wall times, ms, the two alternating frame by frame after warm-up."""
    for _ in range(3):
        f()
        g()
    a, b = [], []
    for _ in range(frames):
        for fn, out in ((f, a), (g, b)):
            t = time.perf_counter()
            fn()
            out.append((time.perf_counter() - t) * 1e3)
    return median(a), median(b)


def run_sheen_shadows(args):
    import sheen

    r = sheen.Renderer("gpu")
    on = sheen.Scene.load(args.scene)
    with open(args.scene) as fh:
        text = fh.read()
    off = sheen.Scene.from_toml(text.replace("shadows = true", "shadows = false"), base_dir=os.path.dirname(os.path.abspath(args.scene)))
    img = r.render(on)
    first = (time.perf_counter() - T0) * 1e3
    frame_on, frame_off = timed_pair(lambda: r.render(on), lambda: r.render(off), args.frames)
    _, report = r.render(on, report=True)
    assert img[:, :, 3].any()
    return {"device": r.device, "first_image_ms": first, "frame_ms": frame_on, "frame_ms_unshadowed": frame_off, "triangles": report["triangles"]}


def run_pyrender_shadows(args, meta, arrays):
    import numpy as np

    # pyrender 0.1.45 still names np.infty, which NumPy 2 removed (mmatl/pyrender#288): its
    # scene bounds, which directional shadows need, read it.
    np.infty = np.inf
    import pyrender
    import trimesh

    w, h = meta["width"], meta["height"]
    scene = pyrender.Scene(ambient_light=meta["ambient"], bg_color=list(meta["background"]) + [0.0])
    for k, o in enumerate(meta["objects"]):
        tm = trimesh.Trimesh(arrays[f"v{k}"], arrays[f"f{k}"], process=False)
        material = pyrender.MetallicRoughnessMaterial(baseColorFactor=list(o["kd"]) + [1.0], metallicFactor=0.0, roughnessFactor=0.6)
        scene.add(pyrender.Mesh.from_trimesh(tm, material=material, smooth=o["smooth"]))
    c = meta["camera"]
    eye = np.asarray(c["position"], float)
    camera = pyrender.PerspectiveCamera(yfov=np.radians(c["fov_y_degrees"]), aspectRatio=w / h, znear=c["near"], zfar=c["far"])
    scene.add(camera, pose=look_pose(np, eye, np.asarray(c["look_at"]) - eye, c["up"]))
    for light in meta["lights"]:
        rgb = light.get("intensity", [1.0, 1.0, 1.0])
        if light["type"] == "directional":
            pose = look_pose(np, np.zeros(3), light.get("direction", [-1.0, -1.0, -1.0]), [0.0, 1.0, 0.0])
            scene.add(pyrender.DirectionalLight(color=rgb, intensity=3.0), pose=pose)
        elif light["type"] == "point":
            pose = np.eye(4)
            pose[:3, 3] = light.get("position", [2.0, 3.0, 4.0])
            scene.add(pyrender.PointLight(color=rgb, intensity=20.0), pose=pose)
        else:
            raise SystemExit(f"pyrender: a {light['type']} light is not drawn here")
    r = pyrender.OffscreenRenderer(w, h)
    shadowed = any(light.get("shadows", False) and light["type"] == "directional" for light in meta["lights"])
    on = pyrender.RenderFlags.RGBA | (pyrender.RenderFlags.SHADOWS_DIRECTIONAL if shadowed else 0)
    off = pyrender.RenderFlags.RGBA
    color, _ = r.render(scene, flags=on)
    first = (time.perf_counter() - T0) * 1e3
    frame_on, frame_off = timed_pair(lambda: r.render(scene, flags=on), lambda: r.render(scene, flags=off), args.frames)
    assert color[:, :, 3].any()
    if args.save:
        from PIL import Image

        Image.fromarray(color).save(args.save)
    return {"device": "OpenGL (EGL)", "first_image_ms": first, "frame_ms": frame_on, "frame_ms_unshadowed": frame_off, "shadow_map": pyrender.constants.SHADOW_TEX_SZ if shadowed else 0}


def shadows_main(args):
    """--shadows: the scene's shadowed and unshadowed frames, sheen against pyrender."""
    import tempfile

    import numpy as np

    meta, arrays, triangles = stage_arrays(args)
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        mesh_file = os.path.join(tmp, "stage.npz")
        np.savez(mesh_file, meta=json.dumps(meta), **arrays)
        env = dict(os.environ, PYOPENGL_PLATFORM=os.environ.get("PYOPENGL_PLATFORM", "egl"))
        peers = args.peers if args.peers != DEFAULT_PEERS else "sheen,pyrender"
        for peer in peers.split(","):
            cmd = [sys.executable, __file__, "--shadows", "--peer", peer, "--mesh-file", mesh_file, "--scene", args.scene, "--frames", str(args.frames)]
            if args.save:
                cmd += ["--save", os.path.abspath(args.save)]
            p = subprocess.run(cmd, capture_output=True, text=True, env=env)
            if p.returncode != 0:
                last = (p.stderr.strip().splitlines() or ["no output"])[-1]
                results[peer] = {"error": last}
                print(f"{peer}: failed: {last}", file=sys.stderr)
                continue
            results[peer] = json.loads(p.stdout.strip().splitlines()[-1])
    base = results.get("sheen", {})
    print(f"{os.path.relpath(args.scene, REPO)}: {triangles} triangles at {meta['width']}x{meta['height']}; {args.frames} frames of each variant, alternating; medians, this run only\n")
    print("| renderer | device | per frame, shadows off | per frame, shadows on | on / off | on, over sheen's | first image from import |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for peer, r in results.items():
        if "error" in r:
            print(f"| {peer} | failed: {r['error']} | | | | | |")
            continue
        over = f"{r['frame_ms'] / base['frame_ms']:.1f}x" if peer != "sheen" and "frame_ms" in base else ""
        print(
            f"| {peer} | {r['device']} | {r['frame_ms_unshadowed']:.2f} ms | {r['frame_ms']:.2f} ms | {r['frame_ms'] / r['frame_ms_unshadowed']:.2f}x "
            f"| {over} | {r['first_image_ms']:.0f} ms |"
        )
    if args.json:
        with open(args.json, "w") as fjs:
            json.dump({"scene": args.scene, "triangles": triangles, "width": meta["width"], "height": meta["height"], "results": results}, fjs, indent=2)


def run_pyrender(args, v, f, w, h):
    import numpy as np
    import pyrender
    import trimesh

    tm = trimesh.Trimesh(v, f, process=False)
    mesh = pyrender.Mesh.from_trimesh(tm, smooth=True)
    scene = pyrender.Scene(ambient_light=[0.1, 0.1, 0.1], bg_color=[0, 0, 0, 0])
    scene.add(mesh)
    poses = orbit(np, args.poses)
    cam = scene.add(pyrender.PerspectiveCamera(yfov=np.radians(45), aspectRatio=w / h), pose=orbit(np, 1)[0])
    light = np.eye(4)
    light[:3, 3] = [2, 3, 4]
    scene.add(pyrender.PointLight(color=[1, 1, 1], intensity=20), pose=light)
    scene.add(pyrender.DirectionalLight(color=[1, 1, 1], intensity=1))
    r = pyrender.OffscreenRenderer(w, h)
    color, depth = r.render(scene, flags=pyrender.RenderFlags.RGBA)
    first = (time.perf_counter() - T0) * 1e3
    per = timed(lambda: r.render(scene, flags=pyrender.RenderFlags.RGBA), args.frames)
    t = time.perf_counter()
    for p in poses:
        scene.set_pose(cam, p)
        r.render(scene, flags=pyrender.RenderFlags.RGBA)
    poses_ms = (time.perf_counter() - t) * 1e3
    assert color[:, :, 3].any()
    return {"device": "OpenGL (EGL)", "first_image_ms": first, "frame_ms": per, "poses_per_s": args.poses / poses_ms * 1e3, "pose_ms": poses_ms / args.poses}


VERT = """
#version 330
uniform mat4 mvp;
in vec3 in_pos;
in vec3 in_normal;
out vec3 p;
out vec3 n;
void main() { p = in_pos; n = in_normal; gl_Position = mvp * vec4(in_pos, 1.0); }
"""
FRAG = """
#version 330
uniform vec3 eye;
in vec3 p;
in vec3 n;
out vec4 color;
void main() {
    vec3 N = normalize(n), V = normalize(eye - p);
    vec3 kd = vec3(0.8, 0.2, 0.2), ks = vec3(0.5);
    vec3 c = 0.1 * vec3(1.0);
    vec3 Lp = vec3(2.0, 3.0, 4.0) - p;
    float d = length(Lp);
    vec3 L[2] = vec3[2](Lp / d, normalize(vec3(1.0)));
    float att[2] = float[2](1.0 / (1.0 + 0.02 * d * d), 1.0);
    for (int i = 0; i < 2; i++) {
        float nl = max(dot(N, L[i]), 0.0);
        vec3 R = reflect(-L[i], N);
        c += att[i] * (kd * nl + ks * pow(max(dot(R, V), 0.0), 32.0) * step(0.0, nl));
    }
    color = vec4(clamp(c, 0.0, 1.0), 1.0);
}
"""


def run_moderngl(args, v, f, w, h):
    import moderngl
    import numpy as np

    ctx = moderngl.create_context(standalone=True, backend="egl")
    prog = ctx.program(vertex_shader=VERT, fragment_shader=FRAG)
    normals = v / np.linalg.norm(v, axis=1, keepdims=True)  # a sphere's exact normals
    vbo = ctx.buffer(np.hstack([v, normals]).astype("f4").tobytes())
    ibo = ctx.buffer(f.astype("u4").tobytes())
    vao = ctx.vertex_array(prog, [(vbo, "3f 3f", "in_pos", "in_normal")], ibo)
    fbo = ctx.framebuffer(color_attachments=[ctx.renderbuffer((w, h), 4)], depth_attachment=ctx.depth_renderbuffer((w, h)))
    fbo.use()
    ctx.enable(moderngl.DEPTH_TEST)
    fov, near, far = np.radians(45), 0.1, 100.0
    proj = np.zeros((4, 4))
    proj[0, 0] = 1 / np.tan(fov / 2) / (w / h)
    proj[1, 1] = 1 / np.tan(fov / 2)
    proj[2, 2] = (far + near) / (near - far)
    proj[2, 3] = 2 * far * near / (near - far)
    proj[3, 2] = -1

    def frame(pose):
        fbo.clear(0, 0, 0, 0)
        prog["mvp"].write((proj @ np.linalg.inv(pose)).T.astype("f4").tobytes())
        prog["eye"].value = tuple(pose[:3, 3])
        vao.render()
        return np.frombuffer(fbo.read(components=4), np.uint8).reshape(h, w, 4)[::-1]

    poses = orbit(np, args.poses)
    img = frame(poses[0])
    first = (time.perf_counter() - T0) * 1e3
    per = timed(lambda: frame(poses[0]), args.frames)
    t = time.perf_counter()
    for p in poses:
        frame(p)
    poses_ms = (time.perf_counter() - t) * 1e3
    assert img[:, :, 3].any()
    return {"device": ctx.info["GL_RENDERER"], "first_image_ms": first, "frame_ms": per, "poses_per_s": args.poses / poses_ms * 1e3, "pose_ms": poses_ms / args.poses}


def python_overhead(args, env):
    """Rounds of (Python render() per call, Rust Renderer::render per call) on the scene,
    alternated so that the host's minute is the same for both; [] without the example."""
    rust = os.path.join(REPO, "target", "release", "examples", "render_calls")
    if not os.path.exists(rust):
        print(f"no {rust}: build it with `cargo build --release --example render_calls` for the overhead figure", file=sys.stderr)
        return []
    out = []
    for _ in range(args.rounds):
        r = subprocess.run([rust, args.scene, str(args.frames)], capture_output=True, text=True, env=env, check=True)
        rs = json.loads(r.stdout.strip().splitlines()[-1])["median_ms"]
        cmd = [sys.executable, __file__, "--peer", "sheen", "--scene", args.scene, "--frames", str(args.frames), "--poses", "4"]
        p = subprocess.run(cmd, capture_output=True, text=True, env=env, check=True)
        py = json.loads(p.stdout.strip().splitlines()[-1])["frame_ms"]
        out.append((py, rs))
    return out


def child(args):
    if args.shadows:
        if args.peer == "sheen":
            result = run_sheen_shadows(args)
        elif args.peer == "pyrender":
            import numpy as np

            data = np.load(args.mesh_file)
            arrays = {k: data[k] for k in data.files if k != "meta"}
            result = run_pyrender_shadows(args, json.loads(str(data["meta"])), arrays)
        else:
            raise SystemExit(f"--shadows: no peer {args.peer!r} (sheen, pyrender)")
    elif args.peer in ("sheen", "sheen-cpu"):
        result = run_sheen(args, "gpu" if args.peer == "sheen" else "cpu")
    else:
        # The mesh comes from a file the parent wrote, so that this process imports only
        # its own renderer.
        import numpy as np

        data = np.load(args.mesh_file)
        v, f, w, h = data["v"], data["f"], int(data["w"]), int(data["h"])
        result = (run_pyrender if args.peer == "pyrender" else run_moderngl)(args, v, f, w, h)
    result["peak_mib"] = peak_mib()
    print(json.dumps(result))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default=DEFAULT_SCENE)
    ap.add_argument("--frames", type=int, default=50)
    ap.add_argument("--poses", type=int, default=100)
    ap.add_argument("--peers", default=DEFAULT_PEERS, help=f"default {DEFAULT_PEERS}; with --shadows sheen,pyrender")
    ap.add_argument("--shadows", action="store_true", help="draw the scene file whole, shadows on against off (see above)")
    ap.add_argument("--save", help="--shadows: pyrender's shadowed image to this PNG")
    ap.add_argument("--json", help="write the results here too")
    ap.add_argument("--rounds", type=int, default=3, help="rounds of the Python-layer overhead measurement")
    ap.add_argument("--peer", help=argparse.SUPPRESS)
    ap.add_argument("--mesh-file", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.peer:
        return child(args)
    if args.shadows:
        if args.scene == DEFAULT_SCENE:
            args.scene = os.path.join(REPO, "examples", "shadows", "bench", "directional.toml")
        return shadows_main(args)

    import tempfile

    import numpy as np

    w, h, v, f = sphere_arrays(args)
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        mesh_file = os.path.join(tmp, "mesh.npz")
        np.savez(mesh_file, v=v, f=f, w=w, h=h)
        env = dict(os.environ, PYOPENGL_PLATFORM=os.environ.get("PYOPENGL_PLATFORM", "egl"))
        for peer in args.peers.split(","):
            cmd = [sys.executable, __file__, "--peer", peer, "--mesh-file", mesh_file, "--scene", args.scene, "--frames", str(args.frames), "--poses", str(args.poses)]
            p = subprocess.run(cmd, capture_output=True, text=True, env=env)
            if p.returncode != 0:
                last = (p.stderr.strip().splitlines() or ["no output"])[-1]
                results[peer] = {"error": last}
                print(f"{peer}: failed: {last}", file=sys.stderr)
                continue
            results[peer] = json.loads(p.stdout.strip().splitlines()[-1])
        overhead = python_overhead(args, env)
    base = results.get("sheen", {})
    print(f"{len(f)} triangles at {w}x{h}; {args.frames} frames, {args.poses} poses; medians, this run only\n")
    print("| renderer | device | first image from import | per frame | per pose (100 poses) | peak memory |")
    print("|---|---|---:|---:|---:|---:|")
    for peer, r in results.items():
        if "error" in r:
            print(f"| {peer} | failed: {r['error']} | | | | |")
            continue

        def ratio(key):
            if peer == "sheen" or key not in base:
                return ""
            return f" ({r[key] / base[key]:.1f}x)"

        print(
            f"| {peer} | {r['device']} | {r['first_image_ms']:.0f} ms{ratio('first_image_ms')} | {r['frame_ms']:.2f} ms{ratio('frame_ms')} "
            f"| {r['pose_ms']:.2f} ms{ratio('pose_ms')} | {r['peak_mib']:.0f} MiB |"
        )
    if "python_layer_us" in base:
        print(f"\nPython layer, in sheen's process: {base['python_layer_us']:.0f} us a render() call beyond the library's own time ({base['python_layer_pct']:.1f}% of it)")
    if overhead:
        rounds = ", ".join(f"{py:.3f} / {rs:.3f} ms" for py, rs in overhead)
        ratios = sorted(py / rs - 1 for py, rs in overhead)
        print(f"\nPython layer against the Rust library, render() per call, Python / Rust by round: {rounds}; median overhead {100 * ratios[len(ratios) // 2]:+.1f}%")
    if args.json:
        with open(args.json, "w") as fjs:
            json.dump({"triangles": len(f), "width": w, "height": h, "results": results, "overhead_rounds": overhead}, fjs, indent=2)


if __name__ == "__main__":
    main()
