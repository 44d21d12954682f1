"""Shadows from Python: lights and objects take the scene file's keys in dicts, the shadow
layer comes back as an (H, W, K) array, and a render is `sheen render`'s to the byte."""

import subprocess

import numpy as np
from PIL import Image as PILImage

import sheen


def stage(receive=True):
    return {
        "output": {"width": 64, "height": 48},
        "camera": {"position": [0, 3, 4], "look_at": [0, 0, 0]},
        "light": [
            {"type": "directional", "direction": [0.3, -1, -0.2], "intensity": [0.5] * 3, "shadows": True},
            {
                "type": "spot",
                "position": [0.5, 3, 0.5],
                "direction": [0, -1, 0],
                "inner_cone_degrees": 25,
                "outer_cone_degrees": 40,
                "shadows": True,
            },
        ],
        "shadows": {"resolution": 512, "filter": "pcf"},
        "object": [
            {"mesh": "plane", "scale": [3, 1, 3], "receive_shadows": receive},
            {"mesh": "sphere", "translate": [0, 1, 0], "scale": [0.5] * 3},
            {"mesh": "cube", "translate": [1.2, 0.3, 0], "scale": [0.3] * 3, "cast_shadows": False},
        ],
    }


def test_the_shadow_layer_is_one_channel_per_light_with_shadows(gpu):
    out = gpu.render(sheen.Scene.from_dict(stage()), layers=["shadow", "object_id"])
    shadow, ids = out["shadow"], out["object_id"]
    assert shadow.shape == (48, 64, 2) and shadow.dtype == np.float32
    assert shadow.min() >= 0 and shadow.max() <= 1
    floor = ids == 1
    # The ball shadows the floor from both lights; the background holds 0.
    for k in range(2):
        assert (shadow[floor, k] < 0.01).sum() > 20, k
        assert (shadow[floor, k] > 0.99).sum() > 500, k
    assert np.all(shadow[ids == 0] == 0)


def test_a_floor_that_receives_no_shadows_is_lit_everywhere(gpu):
    out = gpu.render(sheen.Scene.from_dict(stage(receive=False)), layers=["shadow", "object_id"])
    assert np.all(out["shadow"][out["object_id"] == 1] == 1)


def test_a_dict_renders_what_the_command_line_renders_from_its_file(gpu, sheen_bin, tmp_path):
    path = tmp_path / "stage.toml"
    path.write_text(_toml(stage()))
    out = tmp_path / "cli.png"
    subprocess.run([str(sheen_bin), "render", str(path), "-o", str(out)], check=True, capture_output=True)
    expected = np.asarray(PILImage.open(out).convert("RGBA"))
    assert np.array_equal(gpu.render(sheen.Scene.load(path)), expected)
    assert np.array_equal(gpu.render(sheen.Scene.from_dict(stage())), expected)


def _toml(d):
    """A scene dict as TOML (tables, arrays of tables, numbers, strings, booleans)."""

    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return f'"{v}"'
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return repr(float(v)) if isinstance(v, float) else str(v)

    lines = []
    for key, v in d.items():
        if isinstance(v, dict):
            lines.append(f"[{key}]")
            lines += [f"{k} = {value(x)}" for k, x in v.items()]
        else:
            for item in v:
                lines.append(f"[[{key}]]")
                lines += [f"{k} = {value(x)}" for k, x in item.items()]
    return "\n".join(lines) + "\n"
