"""Shared fixtures: one GPU renderer and one CPU renderer for the whole session, as a user
would keep them, and the paths of the repository and of the `sheen` binary."""

import os
import pathlib

import numpy as np
import pytest

import sheen

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def repo() -> pathlib.Path:
    return REPO


@pytest.fixture(scope="session")
def sheen_bin() -> pathlib.Path:
    """The `sheen` command built from this checkout (SHEEN_BIN overrides)."""
    p = pathlib.Path(os.environ.get("SHEEN_BIN", REPO / "target" / "release" / "sheen"))
    if not p.exists():
        pytest.fail(f"{p} is missing: build it with `cargo build --release` (or set SHEEN_BIN)")
    return p


@pytest.fixture(scope="session")
def gpu() -> sheen.Renderer:
    # SHEEN_VALIDATE=1 (set by scripts/test) turns the validation layer on: any message of
    # warning or error severity fails the render with RenderError.
    return sheen.Renderer("gpu")


@pytest.fixture(scope="session")
def cpu() -> sheen.Renderer:
    return sheen.Renderer("cpu")


def small_scene(width: int = 48, height: int = 32) -> sheen.Scene:
    """Three shapes, a point and a directional light: every technique once."""
    s = sheen.Scene.from_dict(
        {
            "output": {"width": width, "height": height, "background": [0.05, 0.05, 0.1]},
            "camera": {"position": [0, 0, 6], "look_at": [0, 0, 0], "fov_y_degrees": 40},
            "light": [
                {"type": "point", "position": [2, 3, 4], "attenuation": [1, 0, 0.01]},
                {"type": "directional", "direction": [-1, -0.5, -1], "intensity": [0.3, 0.3, 0.3]},
            ],
            "object": [
                {"mesh": "sphere", "shading": "flat", "subdivisions": 12, "translate": [-1.6, 0, 0]},
                {"mesh": "torus", "shading": "gouraud", "subdivisions": 12, "rotate_degrees": [60, 0, 0]},
                {"mesh": "cube", "shading": "phong", "subdivisions": 4, "translate": [1.6, 0, 0], "scale": [0.6, 0.6, 0.6]},
            ],
        }
    )
    return s


def look_at_pose(eye, target=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0)) -> np.ndarray:
    """An OpenGL camera-to-world matrix, built here independently of sheen."""
    eye, target, up = (np.asarray(v, dtype=np.float64) for v in (eye, target, up))
    z = eye - target
    z /= np.linalg.norm(z)
    x = np.cross(up, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, y, z, eye
    return m
