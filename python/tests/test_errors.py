"""Bad input raises an exception a user can act on, names what was wrong, and leaves the
interpreter (and the renderer) working."""

import os
import subprocess
import sys

import numpy as np
import pytest

import sheen
from conftest import small_scene

V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float64)
F = np.array([[0, 1, 2]])


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: sheen.Mesh(V[:, :2], F), "vertices: shape (3, 2); expected (N, 3)"),
        (lambda: sheen.Mesh(V, F.astype(np.float32)), "faces: dtype float32; expected integers"),
        (lambda: sheen.Mesh(V, np.array([[0, 1, 3]])), "faces[0][2]: index 3 is out of range (3 vertices)"),
        (lambda: sheen.Mesh(V, np.array([[0, 1, 2], [0, -1, 2]])), "faces[1][1]: index -1 is negative"),
        (lambda: sheen.Mesh(np.where(np.eye(3, dtype=bool), np.nan, V), F), "vertices[0]: "),
        (lambda: sheen.Mesh(V, F, normals=np.zeros((2, 3))), "normals: 2 rows for 3 vertices"),
        (lambda: sheen.Mesh(V, F, normals=np.zeros((3, 3))), "normals[0]: "),
        (lambda: sheen.Mesh(V, np.zeros((0, 3), int)), "faces: 0 indices"),
        (lambda: small_scene().set_pose(np.eye(3)), "pose: shape (3, 3); expected (4, 4)"),
        (lambda: small_scene().set_pose(np.diag([2.0, 1, 1, 1])), "pose: the rotation"),
        (lambda: small_scene().set_pose(np.eye(4), convention="vulkan"), "convention: 'vulkan'"),
        (lambda: sheen.Renderer("metal"), 'backend: "metal"; expected gpu, cpu or analytic'),
        (lambda: sheen.Renderer("cpu", memory="vram"), 'memory: "vram"'),
        (lambda: sheen.Renderer("cpu", gpu_timeout=-1.0), "gpu_timeout: -1; expected seconds"),
        (lambda: sheen.compare(np.zeros((4, 4, 3), np.uint8), np.zeros((4, 4, 4), np.uint8)), "a: shape (4, 4, 3)"),
        (lambda: sheen.compare(np.zeros((4, 4, 4), np.uint8), np.zeros((4, 4, 4), np.int64)), "b: dtype int64"),
        (lambda: sheen.Scene.from_dict({"output": {"width": None}}), "output.width: None"),
        (lambda: sheen.Scene.from_dict({"object": [{"mesh": object()}]}), "object[0].mesh: a object cannot be a scene value"),
    ],
)
def test_bad_values_raise_value_error_naming_the_argument(make, message):
    with pytest.raises(ValueError) as e:
        make()
    assert str(e.value).startswith(message), str(e.value)


def test_nan_in_an_image_is_named():
    a = np.zeros((4, 4, 4), np.float32)
    a[2, 1, 0] = np.nan
    with pytest.raises(ValueError, match=r"^a: \[2, 1, 0\] = NaN is not finite"):
        sheen.compare(a, a)


def test_bad_poses_are_named(gpu):
    poses = np.stack([np.eye(4)] * 3)
    poses[1, 0, 3] = np.inf
    with pytest.raises(ValueError, match=r"^poses\[1\]: \[0\]\[3\] = inf is not finite"):
        gpu.render_poses(small_scene(), poses)
    poses[1, 0, 3] = 0
    poses[2, 0, 0] = 3
    with pytest.raises(ValueError, match=r"^poses\[2\]: the rotation"):
        gpu.render_poses(small_scene(), poses)
    with pytest.raises(ValueError, match=r"^poses: shape \(4, 4\); expected \(K, 4, 4\)"):
        gpu.render_poses(small_scene(), np.eye(4))


@pytest.mark.parametrize(
    "text, message",
    [
        ("[output]\nwidht = 3\n", "unknown field `widht`"),
        ("[output]\nwidth = 0\n", "output.width"),
        ("[[object]]\nmesh = \"teapot\"\n", "object[0].mesh"),
        ("[[object]]\nmesh = \"missing.obj\"\n", "missing.obj"),
        ("[camera]\nintrinsics = [100, -1, 10, 10]\n", "camera.intrinsics"),
    ],
)
def test_scene_errors_carry_the_message_the_command_line_prints(cpu, sheen_bin, tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(sheen.SceneError) as e:
        cpu.render(sheen.Scene.load(path))
    cli = subprocess.run([str(sheen_bin), "render", str(path), "-o", str(tmp_path / "x.png"), "--backend", "cpu"], capture_output=True, text=True)
    assert cli.returncode == 1
    assert message in str(e.value), str(e.value)
    assert str(e.value) in cli.stderr, (str(e.value), cli.stderr)


def test_a_failed_change_leaves_the_scene_as_it_was(cpu):
    s = small_scene()
    before = s.to_toml()
    with pytest.raises(sheen.SceneError):
        s.add_light(type="point", attenuation=[0, 0, 0])
    with pytest.raises(sheen.SceneError):
        s.width = 0
    with pytest.raises(sheen.SceneError):
        s.add_object("sphere", shading="toon")
    assert s.to_toml() == before
    assert cpu.render(s).shape == (32, 48, 4)


def test_the_interpreter_and_the_renderer_survive_bad_input(gpu):
    for bad in (lambda: gpu.render("scene.toml"), lambda: gpu.render(small_scene(), dtype=np.int16), lambda: gpu.render(small_scene(), layers=["albedo"])):
        with pytest.raises(ValueError):
            bad()
    assert gpu.render(small_scene())[:, :, 3].any()


def test_no_vulkan_driver_is_a_device_error_that_says_what_to_install(tmp_path):
    # A process that sees no Vulkan driver at all: the loader is pointed at an empty
    # folder of drivers. backend="cpu" still renders there.
    env = dict(os.environ, VK_DRIVER_FILES=str(tmp_path / "none.json"), VK_ICD_FILENAMES=str(tmp_path / "none.json"))
    code = r"""
import sheen
try:
    sheen.Renderer("gpu")
    print("OPENED")
except sheen.DeviceError as e:
    print("DEVICE_ERROR", e)
print("CPU", sheen.Renderer("cpu").render(sheen.Scene.default()).shape)
"""
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "DEVICE_ERROR" in out.stdout, out.stdout
    assert "mesa-vulkan-drivers" in out.stdout and 'backend="cpu"' in out.stdout
    assert "CPU (" in out.stdout
