"""sheen: an offscreen Vulkan renderer of the classic illumination model, for numpy users.

Flat, Gouraud and Phong shading of meshes under point, directional, rectangle and tube
lights, rendered headless on any Vulkan device (Mesa's lavapipe where there is no GPU) or on
the f64 CPU reference, which needs no Vulkan at all. Images come back as numpy arrays, row 0
at the top; depth, normals, positions and ids come back beside them when asked for.

    >>> import sheen
    >>> r = sheen.Renderer()                   # opens the device once
    >>> scene = sheen.Scene.default()          # or Scene.load(path), from_toml, from_dict
    >>> rgba = r.render(scene)                 # (H, W, 4) uint8
    >>> out = r.render(scene, layers=["depth", "object_id"])
    >>> out["depth"].shape                     # (H, W) float32, +inf where nothing was drawn

Everything here is a thin layer over the Rust library that the ``sheen`` command uses: the
same scene files, the same images byte for byte, the same error messages. See
docs/python.md in the repository for the whole guide.
"""

from __future__ import annotations

import itertools
import json
import os
from typing import Any, Dict, Iterable, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _sheen
from ._sheen import DeviceError, RenderError, SceneError

__version__: str = _sheen.__version__

__all__ = [
    "Renderer",
    "Scene",
    "Mesh",
    "Image",
    "compare",
    "SceneError",
    "DeviceError",
    "RenderError",
    "LAYERS",
]

#: The layers a render may return besides colour.
LAYERS: Tuple[str, ...] = (
    "depth",
    "distance",
    "normal",
    "position",
    "object_id",
    "material_id",
    "shadow",
)

ArrayLike = Any

#: Names for meshes held in memory, unique in the process.
_mesh_names = itertools.count()


def _rows(name: str, a: ArrayLike, width: int) -> np.ndarray:
    """``a`` as a C-contiguous float64 ``(N, width)`` array, or ValueError naming ``name``."""
    try:
        arr = np.asarray(a)
    except Exception as e:  # ragged lists and the like
        raise ValueError(f"{name}: not an array ({e})") from None
    if arr.ndim != 2 or arr.shape[1] != width:
        raise ValueError(f"{name}: shape {arr.shape}; expected (N, {width})")
    if not (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)):
        raise ValueError(f"{name}: dtype {arr.dtype}; expected numbers")
    return np.ascontiguousarray(arr, dtype=np.float64)


class Mesh:
    """A polygon mesh held in memory.

    ``vertices`` is ``(N, 3)``; ``faces`` is ``(M, 3)`` for triangles or ``(M, 4)`` for quads
    (any integer dtype; counter-clockwise seen from the front); ``normals``, optional, is one
    ``(N, 3)`` normal per vertex. Without normals the renderers average the faces' normals
    at each vertex, as for an OBJ file without ``vn``. ``uvs``, optional, is one ``(N, 2)``
    texture coordinate per vertex (``v`` up, as OBJ's ``vt``), which a material's maps
    (``kd_texture``, ``ks_texture``, ``normal_texture``) are sampled at. Bad values raise
    ``ValueError`` naming the argument and the first bad index (``faces[7][2]: index 12 is
    out of range``).
    """

    __slots__ = ("_native",)

    def __init__(
        self,
        vertices: ArrayLike,
        faces: ArrayLike,
        normals: Optional[ArrayLike] = None,
        uvs: Optional[ArrayLike] = None,
    ):
        v = _rows("vertices", vertices, 3)
        try:
            f = np.asarray(faces)
        except Exception as e:
            raise ValueError(f"faces: not an array ({e})") from None
        if f.ndim != 2 or f.shape[1] < 3:
            raise ValueError(f"faces: shape {f.shape}; expected (M, 3) or (M, 4)")
        if not np.issubdtype(f.dtype, np.integer):
            raise ValueError(f"faces: dtype {f.dtype}; expected integers")
        if f.size and f.min() < 0:
            m, k = np.argwhere(f < 0)[0]
            raise ValueError(f"faces[{m}][{k}]: index {f[m, k]} is negative")
        if f.size and f.max() > np.iinfo(np.uint32).max:
            m, k = np.argwhere(f > np.iinfo(np.uint32).max)[0]
            raise ValueError(f"faces[{m}][{k}]: index {f[m, k]} is out of range ({len(v)} vertices)")
        n = None if normals is None else _rows("normals", normals, 3)
        t = None if uvs is None else _rows("uvs", uvs, 2)
        arity = f.shape[1]
        flat = np.ascontiguousarray(f, dtype=np.uint32).reshape(-1)
        self._native = _sheen.Mesh(v, flat, arity, n, t)

    @classmethod
    def from_trimesh(cls, mesh: Any, normals: bool = False) -> "Mesh":
        """A mesh from any object with ``.vertices`` and ``.faces`` (a ``trimesh.Trimesh``,
        for one; trimesh itself is not needed). ``normals=True`` takes its
        ``.vertex_normals`` too instead of sheen's own averaging. Texture coordinates come
        along where it has them (``.visual.uv``, as a textured trimesh has)."""
        if not (hasattr(mesh, "vertices") and hasattr(mesh, "faces")):
            raise ValueError(f"mesh: a {type(mesh).__name__} has no .vertices and .faces")
        n = np.asarray(mesh.vertex_normals) if normals else None
        uv = getattr(getattr(mesh, "visual", None), "uv", None)
        return cls(np.asarray(mesh.vertices), np.asarray(mesh.faces), n, None if uv is None else np.asarray(uv))

    @classmethod
    def builtin(cls, name: str, subdivisions: int = 32) -> "Mesh":
        """The built-in shape ``name`` (``"sphere"``, ``"plane"``, ``"cube"``, ``"torus"``)
        tessellated at ``subdivisions``, exactly as an object of it is drawn."""
        m = cls.__new__(cls)
        m._native = _sheen.Mesh.builtin(name, subdivisions)
        return m

    def triangles(self) -> Tuple[np.ndarray, np.ndarray]:
        """``(vertices, faces)``: ``(N, 3)`` float64 and ``(M, 3)`` uint32, the polygons
        fanned into the triangles sheen draws (for another renderer, or a file)."""
        return self._native.triangles()

    @property
    def vertex_count(self) -> int:
        """The number of vertices."""
        return self._native.vertex_count

    @property
    def face_count(self) -> int:
        """The number of faces."""
        return self._native.face_count

    def __repr__(self) -> str:
        return repr(self._native)


def _as_mesh(m: Any) -> Optional[Mesh]:
    """``m`` as a Mesh if it is one or looks like one (``.vertices`` and ``.faces``)."""
    if isinstance(m, Mesh):
        return m
    if hasattr(m, "vertices") and hasattr(m, "faces"):
        return Mesh.from_trimesh(m)
    return None


class Scene:
    """A validated scene: the scene file's tables, held by the library.

    Make one from a file (``Scene.load``), TOML text (``Scene.from_toml``), a dict of the
    scene file's keys (``Scene.from_dict``, where an object's ``mesh`` may be a ``Mesh`` or a
    trimesh), or the built-in default (``Scene.default``), and change it in place with
    ``add_object``, ``add_light``, ``set_pose`` and ``set_intrinsics``. Every change is
    validated before it is kept: a bad value raises ``SceneError`` (or ``ValueError`` for a
    bad array) and leaves the scene as it was.
    """

    __slots__ = ("_native", "_held")

    def __init__(self, _native: Any = None):
        self._native = _native if _native is not None else _sheen.Scene.from_toml("")
        # The meshes handed in, by identity, with their names: one mesh drawn by many
        # objects is held once.
        self._held: Dict[int, Tuple[Any, str]] = {}

    def _hold(self, m: "Mesh", name: Optional[str] = None) -> str:
        key = id(m._native)
        if key in self._held and name is None:
            return self._held[key][1]
        name = name or f"mesh:{next(_mesh_names)}"
        self._native.add_mesh(name, m._native)
        self._held[key] = (m._native, name)
        return name

    @classmethod
    def load(cls, path: Union[str, os.PathLike]) -> "Scene":
        """Reads a scene file (TOML); relative mesh paths are resolved from its folder."""
        return cls(_sheen.Scene.load(os.fspath(path)))

    @classmethod
    def from_toml(cls, text: str, base_dir: Union[str, os.PathLike, None] = None) -> "Scene":
        """Parses scene-file text; relative mesh paths are resolved from ``base_dir``
        (default: the working directory)."""
        return cls(_sheen.Scene.from_toml(text, None if base_dir is None else os.fspath(base_dir)))

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], base_dir: Union[str, os.PathLike, None] = None) -> "Scene":
        """A scene from a dict with the scene file's keys (``output``, ``camera``,
        ``ambient``, ``light``: a list, ``object``: a list). An object's ``mesh`` may be a
        built-in shape's name, a file path, a ``Mesh``, or anything with ``.vertices`` and
        ``.faces``. numpy arrays and scalars are accepted wherever numbers are."""
        if not isinstance(d, Mapping):
            raise ValueError(f"scene: a {type(d).__name__}; expected a dict of the scene file's keys")
        table = dict(d)
        meshes: Dict[str, Any] = {}
        held: Dict[int, Tuple[Any, str]] = {}
        objects = table.get("object")
        if isinstance(objects, (list, tuple)):
            fixed = []
            for o in objects:
                if isinstance(o, Mapping) and "mesh" in o:
                    m = _as_mesh(o["mesh"])
                    if m is not None:
                        key = id(m._native)
                        if key not in held:
                            held[key] = (m._native, f"mesh:{next(_mesh_names)}")
                            meshes[held[key][1]] = m._native
                        o = {**o, "mesh": held[key][1]}
                fixed.append(o)
            table["object"] = fixed
        native = _sheen.Scene.from_dict(table, meshes, None if base_dir is None else os.fspath(base_dir))
        s = cls(native)
        s._held = held
        return s

    @classmethod
    def default(cls) -> "Scene":
        """The built-in default scene (what ``sheen render`` draws without a file)."""
        return cls(_sheen.Scene.default_scene())

    def add_object(self, mesh: Any, **keys: Any) -> "Scene":
        """Appends an object: ``mesh`` is a built-in shape (``"sphere"``, ``"plane"``,
        ``"cube"``, ``"torus"``), a mesh file's path, a ``Mesh`` or a trimesh; ``keys`` are the
        ``[[object]]`` table's (``shading="phong"``, ``translate=[0, 1, 0]``,
        ``material={"kd": [0.2, 0.5, 0.8]}``, ``name="bunny"``, ...). Returns the scene."""
        m = _as_mesh(mesh)
        if m is not None:
            mesh = self._hold(m)
        elif not isinstance(mesh, (str, os.PathLike)):
            raise ValueError(f"mesh: a {type(mesh).__name__}; expected a shape name, a path or a Mesh")
        self._native.add_object({"mesh": os.fspath(mesh), **keys})
        return self

    def add_light(self, type: str = "point", **keys: Any) -> "Scene":
        """Appends a light: ``type`` is ``"point"``, ``"directional"``, ``"rect"`` or
        ``"tube"``; ``keys`` are the ``[[light]]`` table's (``position``, ``intensity``,
        ``attenuation``, ...). Returns the scene."""
        self._native.add_light({"type": type, **keys})
        return self

    def set_pose(self, pose: ArrayLike, convention: str = "opengl") -> "Scene":
        """Places the camera by a 4x4 camera-to-world matrix. ``convention="opengl"`` (the
        default; pyrender's, trimesh's and Blender's): the camera looks along its -z with +y
        up. ``"opencv"``: it looks along +z with -y up. The rotation must be orthonormal.
        Returns the scene."""
        self._native.set_pose(_pose("pose", pose), _opencv(convention))
        return self

    def set_intrinsics(self, fx: float, fy: float, cx: float, cy: float) -> "Scene":
        """Sets pinhole intrinsics in pixels, in OpenCV's convention (x right, y down, the
        centre of the top-left pixel at (0, 0): a centred camera has ``cx = (width - 1) / 2``).
        They replace the field of view; the principal point may be off centre. Returns the
        scene."""
        self._native.set_intrinsics([float(fx), float(fy), float(cx), float(cy)])
        return self

    @property
    def width(self) -> int:
        """Image width in pixels."""
        return self._native.width

    @width.setter
    def width(self, w: int) -> None:
        self._native.width = w

    @property
    def height(self) -> int:
        """Image height in pixels."""
        return self._native.height

    @height.setter
    def height(self, h: int) -> None:
        self._native.height = h

    def to_toml(self) -> str:
        """The scene as scene-file text (meshes held in memory appear by name only)."""
        return self._native.to_toml()

    def __repr__(self) -> str:
        return repr(self._native)


def _opencv(convention: str) -> bool:
    if convention not in ("opengl", "opencv"):
        raise ValueError(f"convention: {convention!r}; expected 'opengl' or 'opencv'")
    return convention == "opencv"


def _pose(name: str, pose: ArrayLike) -> list:
    p = np.asarray(pose, dtype=np.float64)
    if p.shape != (4, 4):
        raise ValueError(f"{name}: shape {p.shape}; expected (4, 4)")
    return p.tolist()


def _dtype(dtype: Any) -> bool:
    """Whether ``dtype`` asks for float32 (else uint8)."""
    d = np.dtype(dtype)
    if d == np.uint8:
        return False
    if d == np.float32:
        return True
    raise ValueError(f"dtype: {d}; expected uint8 (what sheen render writes to PNG) or float32 (linear, as to EXR)")


def _layers(layers: Optional[Iterable[str]]) -> Optional[list]:
    if layers is None:
        return None
    if isinstance(layers, str):
        layers = [layers]
    return [str(l) for l in layers]


class Renderer:
    """A renderer. Open it once and render many scenes with it, from any number of threads.

    ``backend``: ``"gpu"`` (Vulkan: any GPU, or Mesa's lavapipe on the CPU), ``"cpu"`` (the
    f64 reference rasterizer; no Vulkan needed) or ``"analytic"`` (ray casting of the exact
    built-in shapes). ``device``: the first Vulkan device whose name contains it (default:
    the best one). ``memory``: ``"auto"``, ``"staged"`` or ``"host"``. ``validate``: the
    Vulkan validation layer on (slow; for debugging). ``gpu_timeout``: seconds a wait on
    the GPU may take before the render raises ``RenderError`` (default ``SHEEN_GPU_TIMEOUT``,
    else 120; 0 waits for ever); after it, or after a lost device, the next render opens the
    device again.

    A scene rendered again (the same scene, or the same from another camera) renders on
    what its last render prepared: nothing is built or uploaded again
    (:meth:`kept_scenes`). Without a Vulkan driver, ``Renderer()`` raises ``DeviceError``
    saying what to install. Every render releases the GIL.
    """

    __slots__ = ("_native",)

    def __init__(
        self,
        backend: str = "gpu",
        device: Optional[str] = None,
        memory: str = "auto",
        validate: bool = False,
        gpu_timeout: Optional[float] = None,
    ):
        self._native = _sheen.Renderer(backend, device, memory, validate, gpu_timeout)

    @property
    def backend(self) -> str:
        """``"gpu"``, ``"cpu"`` or ``"analytic"``."""
        return self._native.backend

    @property
    def device(self) -> str:
        """The name of the device that renders."""
        return self._native.device

    def live_objects(self) -> Optional[Dict[str, int]]:
        """The Vulkan objects the GPU backend has alive now, by kind (``buffers``,
        ``images``, ``pipelines``, ``fences``, ...), and the bytes its allocator has handed
        out and holds (``allocated_bytes``, ``device_memory_bytes``); ``None`` for the other
        backends. Between renders only the renderer's own objects, its kept pipelines and its
        kept scenes' objects are alive, however many renders came before: what a long run
        checks."""
        text = self._native.live_objects()
        return None if text is None else json.loads(text)

    def stats(self) -> Dict[str, Any]:
        """What the renderer holds now, in one call, for a long run to log: ``kept_scenes``
        and ``kept_scene_bytes``, ``kept_pipelines``, ``pipelines_built`` (every pipeline
        the device built; it stays put once each kind of scene is kept), ``live`` (what
        ``live_objects`` returns), ``resident_kib`` (the process's resident memory),
        ``heap_kib`` (the heap its allocations hold, without the freed memory kept for
        reuse) and ``hides_uniform_branches`` (lavapipe's measure: docs/reliability.md).
        The GPU's figures are ``None`` for the other backends."""
        return json.loads(self._native.stats())

    def kept_scenes(self) -> Tuple[int, int]:
        """How many prepared scenes the renderer keeps for their next render, and the bytes
        of device memory (and meshes) they hold: at most 128 scenes and 64 MiB, the least
        recently used let go first. A scene whose meshes are files is kept by their paths,
        sizes and modification times, and read again when one changes."""
        return self._native.kept_scenes()

    def forget_kept_scenes(self) -> None:
        """Lets every kept scene go, freeing what they hold on the device."""
        self._native.forget_kept_scenes()

    def render(
        self,
        scene: Scene,
        dtype: Any = np.uint8,
        layers: Optional[Iterable[str]] = None,
        report: bool = False,
    ) -> Any:
        """Renders ``scene`` into an ``(H, W, 4)`` RGBA array, row 0 at the top, alpha the
        coverage.

        ``dtype=np.uint8`` (default) gives the bytes ``sheen render`` writes to PNG;
        ``np.float32`` the linear values it writes to EXR. With ``layers`` (any of
        ``sheen.LAYERS``) the result is a dict: ``"color"`` and each layer (``depth`` and
        ``distance`` ``(H, W)`` float32, ``normal`` and ``position`` ``(H, W, 3)`` float32,
        ``object_id`` and ``material_id`` ``(H, W)`` uint32, ``shadow`` ``(H, W, K)``
        float32, per light with shadows the fraction of it that reaches the pixel's
        surface, 1 lit, 0 umbra). With ``report=True`` the
        result is ``(image_or_dict, report)``, the report being ``sheen render``'s JSON
        report as a dict. The arrays own the rendered buffers: nothing is copied.
        """
        if not isinstance(scene, Scene):
            raise ValueError(f"scene: a {type(scene).__name__}; expected a sheen.Scene")
        image, extra, rep = self._native.render(scene._native, _dtype(dtype), _layers(layers))
        out: Any = image
        if layers is not None:
            out = {"color": image, **extra}
        return (out, json.loads(rep)) if report else out

    def render_poses(
        self,
        scene: Scene,
        poses: ArrayLike,
        dtype: Any = np.uint8,
        layers: Optional[Iterable[str]] = None,
        convention: str = "opengl",
    ) -> Any:
        """Renders ``scene`` once per camera-to-world pose of ``poses`` (``(K, 4, 4)``; see
        ``Scene.set_pose`` for ``convention``) into one ``(K, H, W, 4)`` array, through the
        library's frames-in-flight path: the scene's pipelines and buffers are built once
        and two frames are in flight. The throughput path for datasets. With ``layers`` the
        result is a dict of ``(K, ...)`` arrays, as ``render``'s."""
        if not isinstance(scene, Scene):
            raise ValueError(f"scene: a {type(scene).__name__}; expected a sheen.Scene")
        p = np.asarray(poses, dtype=np.float64)
        if p.ndim == 2:
            raise ValueError(f"poses: shape {p.shape}; expected (K, 4, 4) (wrap one pose as poses[None])")
        if p.ndim != 3 or p.shape[1:] != (4, 4):
            raise ValueError(f"poses: shape {p.shape}; expected (K, 4, 4)")
        images, extra = self._native.render_poses(
            scene._native, np.ascontiguousarray(p), _opencv(convention), _dtype(dtype), _layers(layers)
        )
        if layers is not None:
            return {"color": images, **extra}
        return images

    def __repr__(self) -> str:
        return repr(self._native)


def compare(a: ArrayLike, b: ArrayLike, encoding: str = "linear") -> Dict[str, Any]:
    """The metrics of ``sheen compare`` for two ``(H, W, 4)`` images (uint8 or float32):
    max and mean absolute error, RMSE, PSNR and mean FLIP over every pixel (``"all"``) and
    over interior pixels (``"interior"``), and the coverage mismatches. ``encoding`` says how
    uint8 values encode intensity (``"linear"`` or ``"srgb"``)."""
    return json.loads(_sheen.compare(_image("a", a), _image("b", b), encoding))


def _image(name: str, a: ArrayLike) -> np.ndarray:
    if isinstance(a, Image):
        a = a.array
    arr = np.asarray(a)
    if arr.ndim != 3 or arr.shape[2] != 4:
        raise ValueError(f"{name}: shape {arr.shape}; expected (H, W, 4)")
    if arr.dtype not in (np.uint8, np.float32):
        raise ValueError(f"{name}: dtype {arr.dtype}; expected uint8 or float32")
    return np.ascontiguousarray(arr)


class Image:
    """An ``(H, W, 4)`` image that shows itself in Jupyter (``_repr_png_``) and saves as PNG.

    ``sheen.Image(renderer.render(scene))`` in a notebook cell draws the render.
    """

    __slots__ = ("array", "encoding")

    def __init__(self, array: ArrayLike, encoding: str = "linear"):
        self.array = _image("array", array)
        self.encoding = encoding

    def png(self) -> bytes:
        """The image as 8-bit PNG bytes."""
        return _sheen.encode_png(self.array, self.encoding)

    def _repr_png_(self) -> bytes:
        return self.png()

    def save(self, path: Union[str, os.PathLike]) -> None:
        """Writes the image as a PNG file."""
        with open(path, "wb") as f:
            f.write(self.png())

    def __repr__(self) -> str:
        h, w, _ = self.array.shape
        return f"sheen.Image({w}x{h}, {self.array.dtype})"
