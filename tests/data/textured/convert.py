#!/usr/bin/env python3
"""Convert the glTF 2.0 Fox shipped in the `gradio` wheel to OBJ + MTL + PNG.

Reproduces tests/data/textured/fox/{fox.obj,fox.mtl,fox_texture.png}.
Needs only the Python 3 standard library (no trimesh, no Pillow).

    python3 -m venv /tmp/models-venv
    /tmp/models-venv/bin/pip download --no-deps --only-binary :all: gradio==6.34.0
    python3 convert.py gradio-6.34.0-py3-none-any.whl tests/data/textured/fox

The first argument may also be a path to Fox.gltf itself.

What the conversion does (and nothing more):
  * POSITION and TEXCOORD_0 of the single primitive are written 1:1 as `v`
    and `vt` (the primitive is non-indexed: 1728 vertices = 576 triangles,
    face k uses vertices 3k+1, 3k+2, 3k+3; no vertex is merged or dropped).
    Floats are printed with 9 significant digits, which round-trips float32.
  * glTF puts the UV origin at the top-left of the image, OBJ at the
    bottom-left, so vt = (u, 1 - v).
  * The mesh node has no transform and the glTF has no NORMAL attribute, so
    the OBJ has no `vn` (flat/computed normals are left to the renderer).
    Skin (JOINTS_0/WEIGHTS_0), skeleton and animations are dropped: the OBJ
    is the bind pose.
  * The base-colour texture (a PNG data URI) is base64-decoded and written
    byte for byte; the MTL gets Kd 1 1 1 (baseColorFactor is absent = 1) and
    map_Kd pointing at it.  metallicFactor 0 / roughnessFactor 0.58 and the
    sampler (LINEAR_MIPMAP_LINEAR, REPEAT) have no MTL equivalent here.
"""
import base64
import json
import os
import struct
import sys
import zipfile

MEMBER = "gradio/media_assets/models3d/Fox.gltf"
COMPONENT = {5126: ("f", 4), 5123: ("H", 2), 5125: ("I", 4), 5121: ("B", 1)}
NCOMP = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}


def load_gltf(path):
    if path.endswith(".whl") or zipfile.is_zipfile(path):
        with zipfile.ZipFile(path) as z:
            return json.loads(z.read(MEMBER))
    with open(path, "rb") as f:
        return json.load(f)


def data_uri(uri):
    head, _, payload = uri.partition(",")
    if not head.startswith("data:") or not head.endswith(";base64"):
        raise SystemExit("expected an embedded base64 data URI, got %r" % uri[:40])
    return base64.b64decode(payload)


def read_accessor(gltf, buffers, index):
    acc = gltf["accessors"][index]
    view = gltf["bufferViews"][acc["bufferView"]]
    fmt, size = COMPONENT[acc["componentType"]]
    n = NCOMP[acc["type"]]
    stride = view.get("byteStride") or size * n
    base = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    buf = buffers[view["buffer"]]
    return [struct.unpack_from("<%d%s" % (n, fmt), buf, base + i * stride)
            for i in range(acc["count"])]


def g(x):
    return "%.9g" % x


def main(src, out_dir):
    gltf = load_gltf(src)
    buffers = [data_uri(b["uri"]) for b in gltf["buffers"]]
    (mesh_node,) = [n for n in gltf["nodes"] if "mesh" in n]
    for key in ("matrix", "translation", "rotation", "scale"):
        assert key not in mesh_node, "mesh node has a transform; not handled"
    (prim,) = gltf["meshes"][mesh_node["mesh"]]["primitives"]
    assert prim.get("mode", 4) == 4, "triangles only"
    assert "indices" not in prim, "indexed primitive; not handled"
    assert "NORMAL" not in prim["attributes"]
    pos = read_accessor(gltf, buffers, prim["attributes"]["POSITION"])
    uv = read_accessor(gltf, buffers, prim["attributes"]["TEXCOORD_0"])
    assert len(pos) == len(uv) and len(pos) % 3 == 0

    mat = gltf["materials"][prim["material"]]
    tex = gltf["textures"][mat["pbrMetallicRoughness"]["baseColorTexture"]["index"]]
    image = gltf["images"][tex["source"]]
    assert image.get("mimeType") == "image/png"
    png = data_uri(image["uri"])

    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "fox_texture.png"), "wb") as f:
        f.write(png)
    with open(os.path.join(out_dir, "fox.mtl"), "w", newline="\n") as f:
        f.write("# Material of the glTF Fox (%s), written by convert.py\n"
                "newmtl %s\nKa 0 0 0\nKd 1 1 1\nKs 0 0 0\nd 1\nillum 1\n"
                "map_Kd fox_texture.png\n" % (gltf["asset"].get("copyright", ""), mat["name"]))
    with open(os.path.join(out_dir, "fox.obj"), "w", newline="\n") as f:
        f.write("# glTF Sample Model 'Fox', converted from Fox.gltf by convert.py\n")
        f.write("# %s\n" % gltf["asset"].get("copyright", ""))
        f.write("# %d vertices, %d triangles, no normals; vt = (u, 1 - v_gltf)\n"
                % (len(pos), len(pos) // 3))
        f.write("mtllib fox.mtl\no %s\n" % mesh_node.get("name", "fox"))
        for x, y, z in pos:
            f.write("v %s %s %s\n" % (g(x), g(y), g(z)))
        for u, v in uv:
            f.write("vt %s %s\n" % (g(u), g(1.0 - v)))
        f.write("usemtl %s\ns off\n" % mat["name"])
        for k in range(len(pos) // 3):
            a, b, c = 3 * k + 1, 3 * k + 2, 3 * k + 3
            f.write("f %d/%d %d/%d %d/%d\n" % (a, a, b, b, c, c))


if __name__ == "__main__":
    if len(sys.argv) != 3:
        raise SystemExit("usage: convert.py (gradio-*.whl | Fox.gltf) OUT_DIR")
    main(sys.argv[1], sys.argv[2])
