"""The example notebook runs in a real Jupyter kernel and shows its renders: each
`sheen.Image` cell's output is the PNG that `Image.png()` gives for the same render."""

import base64
import io

import nbformat
from nbclient import NotebookClient
from PIL import Image

import sheen


def test_the_example_notebook_shows_its_renders(repo):
    nb = nbformat.read(repo / "python" / "examples" / "notebook.ipynb", as_version=4)
    NotebookClient(nb, timeout=120, kernel_name="python3").execute()
    pngs = [
        base64.b64decode(o["data"]["image/png"])
        for c in nb.cells
        if c.cell_type == "code"
        for o in c.outputs
        if "image/png" in o.get("data", {})
    ]
    assert len(pngs) == 2
    assert pngs[0] == sheen.Image(sheen.Renderer().render(sheen.Scene.default())).png()
    moved = Image.open(io.BytesIO(pngs[1]))
    assert moved.size == (960, 360) and pngs[1] != pngs[0]
