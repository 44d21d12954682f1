"""What comes back from a render: the bytes `sheen render` writes, shapes, dtypes, rows,
layers, poses, and meshes from arrays."""

import subprocess

import numpy as np
import pytest
from PIL import Image as PILImage

import sheen
from conftest import look_at_pose, small_scene


def test_render_matches_the_command_line_byte_for_byte(gpu, sheen_bin, repo, tmp_path):
    scene_file = repo / "examples" / "suite" / "spheres.toml"
    out = tmp_path / "cli.png"
    subprocess.run([str(sheen_bin), "render", str(scene_file), "-o", str(out)], check=True, capture_output=True)
    expected = np.asarray(PILImage.open(out).convert("RGBA"))
    got = gpu.render(sheen.Scene.load(scene_file))
    assert got.dtype == np.uint8 and got.shape == expected.shape
    assert np.array_equal(got, expected)


def test_shapes_dtypes_and_row_zero_at_the_top(gpu):
    s = sheen.Scene.from_dict(
        {
            "output": {"width": 40, "height": 30},
            "light": [{"type": "directional"}],
            # A sphere above the view axis: it must cover rows near the top only.
            "object": [{"mesh": "sphere", "translate": [0, 1.2, 0], "scale": [0.5, 0.5, 0.5]}],
        }
    )
    u8 = gpu.render(s)
    f32 = gpu.render(s, dtype=np.float32)
    assert u8.shape == (30, 40, 4) and u8.dtype == np.uint8
    assert f32.shape == (30, 40, 4) and f32.dtype == np.float32
    rows = np.nonzero(u8[:, :, 3].max(axis=1))[0]
    assert rows.size and rows.max() < 15, rows
    # uint8 is the float image quantized (linear encoding): round(clamp(x) * 255), halves up.
    expected = np.floor(np.clip(f32, 0, 1).astype(np.float64) * 255 + 0.5).astype(np.uint8)
    assert np.array_equal(u8, expected)
    # The array owns its buffer: writable, C-contiguous, not a view of something shared.
    assert u8.flags.c_contiguous and u8.flags.writeable


def test_layers_come_back_as_named_arrays(gpu):
    s = small_scene()
    out = gpu.render(s, layers=["depth", "normal", "object_id"])
    assert set(out) == {"color", "depth", "normal", "object_id"}
    depth, normal, ids = out["depth"], out["normal"], out["object_id"]
    assert depth.shape == (32, 48) and depth.dtype == np.float32
    assert normal.shape == (32, 48, 3) and ids.dtype == np.uint32
    covered = out["color"][:, :, 3] > 0
    assert np.array_equal(ids > 0, covered)
    assert np.all(np.isinf(depth[~covered])) and np.all(depth[covered] > 0)
    # The camera is 6 units away; the shapes lie within 1.2 of the origin along z.
    assert 4.5 < depth[covered].min() and depth[covered].max() < 7.5
    assert np.allclose(np.linalg.norm(normal[covered], axis=-1), 1, atol=1e-3)
    assert set(np.unique(ids)) == {0, 1, 2, 3}


def test_report_is_a_dict(gpu):
    _, report = gpu.render(small_scene(), report=True)
    assert report["backend"] == "gpu" and report["width"] == 48
    assert report["triangles"] > 0


def test_render_poses_equals_one_render_per_pose(gpu):
    s = small_scene()
    poses = np.stack([look_at_pose([6 * np.sin(a), 1.0, 6 * np.cos(a)]) for a in np.linspace(0, 2, 5)])
    batch = gpu.render_poses(s, poses)
    assert batch.shape == (5, 32, 48, 4) and batch.dtype == np.uint8
    for k, pose in enumerate(poses):
        s.set_pose(pose)
        assert np.array_equal(batch[k], gpu.render(s)), k
    with_layers = gpu.render_poses(s, poses, layers=["depth"], dtype=np.float32)
    assert with_layers["depth"].shape == (5, 32, 48)
    s.set_pose(poses[3])
    single = gpu.render(s, layers=["depth"], dtype=np.float32)
    assert np.array_equal(with_layers["depth"][3], single["depth"])
    assert np.array_equal(with_layers["color"][3], single["color"])


def test_pose_conventions_agree(gpu):
    s = small_scene()
    gl = look_at_pose([1.0, 2.0, 5.0])
    cv = gl.copy()
    cv[:3, 1:3] *= -1  # OpenCV's y and z axes are OpenGL's negated
    a = gpu.render(s.set_pose(gl))
    b = gpu.render(s.set_pose(cv, convention="opencv"))
    assert np.array_equal(a, b)


def test_centred_intrinsics_equal_the_field_of_view(gpu):
    s = small_scene(40, 30)
    a = gpu.render(s, dtype=np.float32)
    fy = 30 / 2 / np.tan(np.radians(40) / 2)
    b = gpu.render(s.set_intrinsics(fy, fy, (40 - 1) / 2, (30 - 1) / 2), dtype=np.float32)
    assert np.abs(a - b).max() < 1e-5


def test_off_centre_principal_point_shifts_the_image(gpu):
    s = small_scene(40, 30)
    fy = 30 / 2 / np.tan(np.radians(40) / 2)
    def centroid(img):
        ys, xs = np.nonzero(img[:, :, 3])
        return xs.mean(), ys.mean()

    # Narrower, so that nothing leaves the frame when it moves.
    s.add_object("sphere", translate=[0, 0, -30], scale=[0.01, 0.01, 0.01])
    s.width = 60
    bx, by = centroid(gpu.render(s.set_intrinsics(fy, fy, 29.5, 14.5)))
    # The principal point 4 pixels right and 2 down moves the picture 4 right and 2 down.
    mx, my = centroid(gpu.render(s.set_intrinsics(fy, fy, 33.5, 16.5)))
    assert abs(mx - bx - 4) < 0.05 and abs(my - by - 2) < 0.05, (bx, by, mx, my)


OBJ_CUBE = """\
v -1 -1 -1
v 1 -1 -1
v 1 1 -1
v -1 1 -1
v -1 -1 1
v 1 -1 1
v 1 1 1
v -1 1 1
f 1 4 3 2
f 5 6 7 8
f 1 2 6 5
f 2 3 7 6
f 3 4 8 7
f 4 1 5 8
"""


def _obj_arrays():
    v, f = [], []
    for line in OBJ_CUBE.splitlines():
        kind, *rest = line.split()
        (v if kind == "v" else f).append([float(x) if kind == "v" else int(x) - 1 for x in rest])
    return np.array(v), np.array(f)


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_mesh_from_numpy_equals_the_same_obj_file(gpu, tmp_path, shading):
    (tmp_path / "cube.obj").write_text(OBJ_CUBE)
    keys = {"shading": shading, "rotate_degrees": [30, 40, 0], "material": {"kd": [0.2, 0.6, 0.9]}}
    from_file = sheen.Scene.from_dict(
        {"output": {"width": 40, "height": 40}, "light": [{"type": "point"}], "object": [{"mesh": "cube.obj", **keys}]},
        base_dir=tmp_path,
    )
    v, f = _obj_arrays()
    in_memory = sheen.Scene.from_dict(
        {"output": {"width": 40, "height": 40}, "light": [{"type": "point"}], "object": [{"mesh": sheen.Mesh(v, f), **keys}]}
    )
    a, b = gpu.render(from_file), gpu.render(in_memory)
    assert a[:, :, 3].any()
    assert np.array_equal(a, b)


def test_a_textured_numpy_mesh_equals_the_same_obj_file_and_bad_uvs_are_named(gpu, cpu, tmp_path, repo):
    # A quad with per-vertex coordinates and the project's checker as its kd_texture, once
    # as arrays and once as an OBJ with vt: the same bytes, and the map visibly there.
    tex = repo / "examples" / "textures" / "checker.png"
    v = np.array([[-1.0, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]])
    uv = np.array([[0.0, 0], [2, 0], [2, 1], [0, 1]])
    f = np.array([[0, 1, 2, 3]])
    obj = "".join(f"v {a} {b} {c}\n" for a, b, c in v) + "".join(f"vt {a} {b}\n" for a, b in uv)
    (tmp_path / "quad.obj").write_text(obj + "f 1/1 2/2 3/3 4/4\n")
    keys = {"shading": "phong", "rotate_degrees": [-20, 25, 0], "material": {"kd": [1, 1, 1], "kd_texture": str(tex)}}
    base = {"output": {"width": 48, "height": 48}, "light": [{"type": "point"}]}
    from_file = sheen.Scene.from_dict({**base, "object": [{"mesh": "quad.obj", **keys}]}, base_dir=tmp_path)
    in_memory = sheen.Scene.from_dict({**base, "object": [{"mesh": sheen.Mesh(v, f, uvs=uv), **keys}]})
    a, b = gpu.render(from_file), gpu.render(in_memory)
    assert np.array_equal(a, b)
    plain = gpu.render(sheen.Scene.from_dict({**base, "object": [{"mesh": sheen.Mesh(v, f), **{**keys, "material": {"kd": [1, 1, 1]}}}]}))
    assert not np.array_equal(a, plain)
    c = sheen.compare(gpu.render(in_memory, dtype=np.float32), cpu.render(in_memory, dtype=np.float32))
    assert c["interior"]["max_abs"] < 0.07, c
    with pytest.raises(ValueError, match=r"uvs: shape \(4, 3\); expected \(N, 2\)"):
        sheen.Mesh(v, f, uvs=np.zeros((4, 3)))
    with pytest.raises(ValueError, match=r"uvs: 3 rows for 4 vertices"):
        sheen.Mesh(v, f, uvs=uv[:3])
    with pytest.raises(ValueError, match=r"uvs\[2\]"):
        sheen.Mesh(v, f, uvs=np.array([[0.0, 0], [1, 0], [np.nan, 1], [0, 1]]))
    # A map on a mesh without coordinates: the error names the key.
    with pytest.raises(sheen.SceneError, match=r"kd_texture.*no texture coordinates"):
        gpu.render(sheen.Scene.from_dict({**base, "object": [{"mesh": sheen.Mesh(v, f), **keys}]}))


def test_trimesh_like_objects_are_meshes(gpu):
    class Duck:  # what trimesh.Trimesh offers, without trimesh
        vertices = _obj_arrays()[0]
        faces = _obj_arrays()[1]

    s = sheen.Scene.from_dict({"output": {"width": 24, "height": 24}, "light": [{"type": "point"}]})
    s.add_object(Duck(), rotate_degrees=[20, 30, 0])
    s.add_object(sheen.Mesh(*_obj_arrays()), translate=[0, 0, -5])
    assert gpu.render(s)[:, :, 3].any()


def test_cpu_and_gpu_agree_from_python(gpu, cpu):
    s = small_scene()
    c = sheen.compare(gpu.render(s, dtype=np.float32), cpu.render(s, dtype=np.float32))
    assert c["interior"]["max_abs"] < 1e-4, c


def test_compare_reports_the_metrics_of_sheen_compare():
    a = np.zeros((8, 8, 4), np.float32)
    a[..., 3] = 1
    b = a.copy()
    b[2, 3, 0] = 0.5
    c = sheen.compare(a, b)
    assert c["all"]["max_abs"] == pytest.approx(0.5)
    # RMSE over 64 pixels x 3 channels with one error of 0.5.
    assert c["all"]["rmse"] == pytest.approx(np.sqrt(0.25 / 192))
    assert c["coverage_mismatch"] == 0


def test_image_shows_itself_as_png(gpu):
    img = sheen.Image(gpu.render(small_scene()))
    png = img._repr_png_()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    import io

    assert np.array_equal(np.asarray(PILImage.open(io.BytesIO(png)).convert("RGBA")), img.array)


@pytest.mark.parametrize("backend", ["cpu", "analytic"])
def test_every_backend_gives_the_dtype_asked_for_and_the_cli_bytes(backend, sheen_bin, repo, tmp_path):
    # The CPU reference and the ray caster keep float pixels for every format: the uint8
    # array must still be what `sheen render --backend ...` writes to a PNG.
    scene_file = repo / "examples" / "suite" / "spheres.toml"
    out = tmp_path / "cli.png"
    subprocess.run([str(sheen_bin), "render", str(scene_file), "-o", str(out), "--backend", backend, "--width", "64", "--height", "48"], check=True, capture_output=True)
    r = sheen.Renderer(backend)
    s = sheen.Scene.load(scene_file)
    s.width, s.height = 64, 48
    u8, f32 = r.render(s), r.render(s, dtype=np.float32)
    assert u8.dtype == np.uint8 and f32.dtype == np.float32
    assert np.array_equal(u8, np.asarray(PILImage.open(out).convert("RGBA")))
    poses = np.stack([look_at_pose([0.5 * k, 1.0, 6.0]) for k in range(3)])
    batch = r.render_poses(s, poses)
    assert batch.dtype == np.uint8
    for k in range(3):
        assert np.array_equal(batch[k], r.render(s.set_pose(poses[k]))), k


def test_a_scene_rendered_again_renders_on_what_was_kept_and_follows_the_pose():
    r = sheen.Renderer("gpu")
    s = small_scene()
    first = r.render(s)
    assert r.kept_scenes()[0] == 1
    again, report = r.render(s, report=True)
    assert np.array_equal(first, again)
    # Kept: nothing was loaded, built or uploaded for the second render.
    t = report["timings_ms"]
    assert (t["load"], t["pipelines"], t["upload"]) == (0.0, 0.0, 0.0), t
    # A new pose is the same kept scene, drawn from there: as a fresh renderer draws it.
    s.set_pose(look_at_pose([3.0, 1.0, 5.0], [0.0, 0.0, 0.0]))
    moved = r.render(s)
    assert r.kept_scenes()[0] == 1
    assert np.array_equal(moved, sheen.Renderer("gpu").render(s))
    assert not np.array_equal(moved, first)
    r.forget_kept_scenes()
    assert r.kept_scenes() == (0, 0)
