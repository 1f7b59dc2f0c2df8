"""Reads mesh files with outside readers (meshio, trimesh) and prints what they see as JSON.

Usage: python3 outside_reader.py FILE...

For every file and every reader that handles its extension, prints the number of points,
the triangle corners (x, y, z of each corner of each triangle, in file order) and, for
meshio, the point-data arrays. Python floats print with round-trip precision, so the
caller can compare bit for bit. A reader that fails reports its error text instead.
Prints {"skip": "..."} when a package is missing.
"""

import json
import sys
import warnings

warnings.simplefilter("ignore")  # meshio's STL probe overflows harmlessly on ASCII files

try:
    import numpy as np
    import meshio
    import trimesh
except ImportError as e:  # the Rust test turns this into a skip (or a failure on CI)
    print(json.dumps({"skip": f"python package missing: {e}"}))
    sys.exit(0)

MESHIO = {"ply", "stl", "obj", "off", "vtk", "vtu", "dat"}
TRIMESH = {"ply", "stl", "obj", "off"}


def corners(points, triangles):
    return np.asarray(points, dtype=np.float64)[np.asarray(triangles)].reshape(-1).tolist()


def with_meshio(path, ext):
    m = meshio.read(path, file_format="tecplot" if ext == "dat" else None)
    tris = [c.data for c in m.cells if c.type == "triangle"]
    others = [c.type for c in m.cells if c.type != "triangle"]
    if others:
        raise ValueError(f"unexpected cell types {others}")
    tri = np.concatenate(tris)
    data = {k: np.asarray(v, dtype=np.float64).reshape(-1).tolist() for k, v in m.point_data.items()}
    return {"n_points": len(m.points), "corners": corners(m.points, tri), "point_data": data}


def with_trimesh(path, ext):
    m = trimesh.load(path, process=False, force="mesh")
    return {"n_points": len(m.vertices), "corners": corners(m.vertices, m.faces), "point_data": {}}


out = {}
for path in sys.argv[1:]:
    ext = path.rsplit(".", 1)[-1].lower()
    seen = {}
    for name, readers, fn in (("meshio", MESHIO, with_meshio), ("trimesh", TRIMESH, with_trimesh)):
        if ext in readers:
            try:
                seen[name] = fn(path, ext)
            except BaseException as e:  # meshio exits on failure; report, do not stop
                seen[name] = {"error": f"{type(e).__name__}: {e}"}
    out[path] = seen
print(json.dumps(out))
