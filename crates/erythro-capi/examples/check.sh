#!/usr/bin/env bash
# Builds the C++ and Fortran examples against the static library, runs them on the 162-node
# geodesic sphere written by the CLI, and compares the energies and forces they print with
# the CLI's own (`erythro energy --json --forces`) to 1e-12 relative, entry by entry.
# Exits non-zero on a mismatch or a build failure. Needs g++, gfortran and python3.
set -euo pipefail
root=$(cd "$(dirname "$0")/../../.." && pwd)
cd "$root"
target=${CARGO_TARGET_DIR:-$root/target}
tolerance=1e-12

cargo build --release --quiet -p erythro-capi -p erythro-cli
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
lib="$target/release/liberythro_capi.a"
erythro="$target/release/erythro"

"$erythro" mesh --geodesic 4,0 -o "$work/sphere.ply" >/dev/null
"$erythro" energy "$work/sphere.ply" --json --forces "$work/rust_forces.csv" >"$work/rust.json"

examples=crates/erythro-capi/examples
g++ -std=c++17 -Wall -Wextra -O2 -I crates/erythro-capi/include "$examples/c++/energy.cpp" \
  "$lib" -lpthread -ldl -lm -o "$work/energy_cpp"
gfortran -std=f2008 -Wall -O2 -J "$work" "$examples/fortran/energy.f90" \
  "$lib" -lpthread -ldl -lm -o "$work/energy_f90"
"$work/energy_cpp" "$work/sphere.ply" >"$work/cpp.txt"
"$work/energy_f90" "$work/sphere.ply" >"$work/f90.txt"

python3 - "$work" "$tolerance" <<'PY'
import csv, json, sys
work, tol = sys.argv[1], float(sys.argv[2])
rust = json.load(open(f"{work}/rust.json"))
with open(f"{work}/rust_forces.csv") as fh:
    rust_forces = [[float(r["fx"]), float(r["fy"]), float(r["fz"])] for r in csv.DictReader(fh)]
terms = [k for k in rust if k.startswith("E_") and k != "E_total"]

def rel(a, b):
    scale = max(abs(a), abs(b))
    return 0.0 if scale == 0.0 else abs(a - b) / scale

failed = False
for name in ("cpp", "f90"):
    energies, forces, total, notes = {}, {}, None, []
    for line in open(f"{work}/{name}.txt"):
        w = line.split()
        if w[0] == "energy":
            energies[w[1]] = float(w[2])
        elif w[0] == "total":
            total = float(w[1])
        elif w[0] == "force":
            forces[int(w[1])] = [float(v) for v in w[2:5]]
        elif w[0] == "#":
            notes.append(line.strip())
    problems = []
    if list(energies) != terms:
        problems.append(f"terms {list(energies)} against the CLI's {terms}")
    if sorted(forces) != list(range(len(rust_forces))):
        problems.append(f"{len(forces)} force rows against the CLI's {len(rust_forces)}")
    if not any(n.startswith("# wrong length: code 2,") for n in notes):
        problems.append("no error code 2 for a wrong length")
    e_rel = max([rel(energies.get(t, float("nan")), rust[t]) for t in terms]
                + [rel(total, rust["E_total"]) if total is not None else float("inf")])
    f_rel = max((rel(a, b) for i, row in enumerate(rust_forces)
                 for a, b in zip(forces.get(i, [float("nan")] * 3), row)), default=0.0)
    print(f"{name}: {len(energies)} energies, {len(forces)} forces; max relative difference "
          f"to the CLI: energies {e_rel:.3g}, forces {f_rel:.3g} (tolerance {tol:g})")
    for n in notes:
        print(f"  {n}")
    if not (e_rel <= tol and f_rel <= tol):
        problems.append("a difference above the tolerance")
    for p in problems:
        print(f"  MISMATCH: {p}")
    failed |= bool(problems)
sys.exit(1 if failed else 0)
PY
