#!/usr/bin/env python3
"""Re-creates the golden oracle files beside this script from ../shared/reference/oracle.

Usage (from anywhere; Python 3 standard library only):

    python3 crates/erythro-energy/tests/data/oracle/make_golden.py [ORACLE_DIR]

ORACLE_DIR defaults to <workspace root>/../shared/reference/oracle. For each mesh it writes
nodes.txt, perturbed_nodes.txt, faces.txt, sphere.json, perturbed.json,
<state>_forces_subset.txt and <state>_checksums.txt (see README.md for the formats).
Numbers are written with repr(), the shortest text that reads back as the same double
(at most 17 significant digits), so the copy is exact.
"""

import math
import os
import shutil
import sys

MESHES = ["fib774", "ico642"]
STATES = ["sphere", "perturbed"]
TERMS = ["E_S", "E_B", "E_A", "E_a", "E_V"]
# Every STRIDE-th node, plus the node of largest |F| of each force array.
STRIDE = 32

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", "..", "..", "..", ".."))


def rows(path):
    """Rows of whitespace-separated numbers, '#' lines skipped."""
    with open(path) as f:
        return [
            [float(w) for w in line.split()]
            for line in f
            if line.strip() and not line.lstrip().startswith("#")
        ]


def ply(path):
    """(vertices, faces) of an ASCII PLY with x y z first and a vertex_indices list."""
    with open(path) as f:
        lines = f.read().splitlines()
    n_v = n_f = 0
    body = 0
    for i, line in enumerate(lines):
        if line.startswith("element vertex "):
            n_v = int(line.split()[2])
        elif line.startswith("element face "):
            n_f = int(line.split()[2])
        elif line.strip() == "end_header":
            body = i + 1
            break
    verts = [[float(w) for w in l.split()[:3]] for l in lines[body : body + n_v]]
    faces = []
    for l in lines[body + n_v : body + n_v + n_f]:
        w = [int(t) for t in l.split()]
        assert w[0] == 3, f"{path}: a face that is not a triangle"
        faces.append(w[1:4])
    return verts, faces


def num(x):
    return repr(float(x))


def write(path, header, table):
    with open(path, "w") as f:
        for h in header:
            f.write(f"# {h}\n")
        for r in table:
            f.write(" ".join(r) + "\n")


def checksum(forces, x):
    """n, sum |F|, max |F|, its node, sum F (3), sum F.x, all with exact sums (fsum)."""
    norms = [math.sqrt(fx * fx + fy * fy + fz * fz) for fx, fy, fz in forces]
    arg = max(range(len(norms)), key=lambda i: norms[i])
    return [
        str(len(forces)),
        num(math.fsum(norms)),
        num(norms[arg]),
        str(arg),
        num(math.fsum(f[0] for f in forces)),
        num(math.fsum(f[1] for f in forces)),
        num(math.fsum(f[2] for f in forces)),
        num(math.fsum(f[0] * p[0] + f[1] * p[1] + f[2] * p[2] for f, p in zip(forces, x))),
    ]


def make(src, dst, mesh):
    os.makedirs(dst, exist_ok=True)
    origin = f"../shared/reference/oracle/{mesh}"
    nodes = rows(os.path.join(src, "nodes.txt"))
    faces = [[int(v) for v in r] for r in rows(os.path.join(src, "faces.txt"))]
    positions = {}
    for state in STATES:
        v, f = ply(os.path.join(src, f"{state}.ply"))
        assert f == faces, f"{mesh}/{state}.ply: other faces than faces.txt"
        positions[state] = v
    assert positions["sphere"] == nodes, f"{mesh}: sphere.ply differs from nodes.txt"
    write(
        os.path.join(dst, "nodes.txt"),
        [f"sphere positions x y z (m), one node per line; from {origin}/nodes.txt"],
        [[num(c) for c in p] for p in nodes],
    )
    write(
        os.path.join(dst, "perturbed_nodes.txt"),
        [f"perturbed positions x y z (m), one node per line; from {origin}/perturbed.ply"],
        [[num(c) for c in p] for p in positions["perturbed"]],
    )
    write(
        os.path.join(dst, "faces.txt"),
        [f"faces i j k (0-based, counter-clockwise from outside); from {origin}/faces.txt"],
        [[str(v) for v in f] for f in faces],
    )
    for state in STATES:
        shutil.copyfile(os.path.join(src, f"{state}.json"), os.path.join(dst, f"{state}.json"))
        names = ["total"] + TERMS
        files = [f"{state}_forces.txt"] + [f"{state}_forces_{t}.txt" for t in TERMS]
        forces = [rows(os.path.join(src, name)) for name in files]
        x = positions[state]
        for name, f in zip(files, forces):
            assert len(f) == len(x) and all(len(r) == 3 for r in f), f"{mesh}/{name}"
        sums = [checksum(f, x) for f in forces]
        write(
            os.path.join(dst, f"{state}_checksums.txt"),
            [
                f"checksums of the full force arrays {origin}/{state}_forces[_E_X].txt (N),",
                "exact sums: array n sum|F| max|F| argmax sumFx sumFy sumFz sum(F.x) (J)",
            ],
            [[name] + s for name, s in zip(names, sums)],
        )
        subset = set(range(0, len(x), STRIDE)) | {int(s[3]) for s in sums}
        columns = " ".join(f"{n}_{c}" for n in names for c in "xyz")
        write(
            os.path.join(dst, f"{state}_forces_subset.txt"),
            [
                f"forces -dE/dx (N) of every {STRIDE}th node and of each array's largest |F|,",
                f"from {origin}/{state}_forces[_E_X].txt; columns: node {columns}",
            ],
            [[str(i)] + [num(c) for f in forces for c in f[i]] for i in sorted(subset)],
        )


def main():
    src = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "..", "shared", "reference", "oracle")
    src = os.path.normpath(src)
    if not os.path.isdir(src):
        sys.exit(f"{src} is not a directory")
    for mesh in MESHES:
        make(os.path.join(src, mesh), os.path.join(HERE, mesh), mesh)
    total = sum(
        os.path.getsize(os.path.join(d, f))
        for d, _, fs in os.walk(HERE)
        for f in fs
        if not f.endswith(".py")
    )
    print(f"wrote {', '.join(MESHES)} under {HERE} ({total} bytes with README.md)")


if __name__ == "__main__":
    main()
