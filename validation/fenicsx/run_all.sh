#!/usr/bin/env bash
# Reruns the three FEniCSx reference runs from scratch: the meshes with gmsh, then dolfinx 0.5.
#   run 1  disc_p1.py        elastic Brazilian disc, continuous P1
#   run 2  disc_dg.py        the same disc, DG1 + elastic interface on every facet, alpha 50 and 1000
#   run 3  tpb_cohesive.py   three-point-bend beam, Mode-I cohesive ligament (half model)
# Needs: gmsh 4.x on PATH, Debian's python3-dolfinx (0.5) and python3-matplotlib for /usr/bin/python3:
#   apt-get install -y python3-dolfinx python3-matplotlib
# Outputs: validation/meshes/*.msh, validation/reference/*.{csv,json}, validation/figures/fenicsx_*.png.
# The CSV/JSON headers record the sha256 of the mesh they used: if gmsh's output changed, the
# meshes differ from the committed ones and czfem's tests must use the new files too.
set -euo pipefail
cd "$(dirname "$0")/../.."
PY=/usr/bin/python3

command -v gmsh >/dev/null || { echo "run_all.sh: gmsh not on PATH" >&2; exit 1; }
"$PY" -c "import dolfinx" 2>/dev/null || {
  echo "run_all.sh: $PY cannot import dolfinx; apt-get install -y python3-dolfinx python3-matplotlib" >&2; exit 1; }

mkdir -p validation/meshes validation/reference validation/figures
gmsh meshes/brazilian_disc.geo -2 -format msh41 -setnumber h 2e-3 -o validation/meshes/disc_h2.msh -v 2
gmsh meshes/tpb_beam.geo -2 -format msh41 -setnumber h 2.5e-3 -o validation/meshes/tpb_h2p5.msh -v 2
sha256sum validation/meshes/disc_h2.msh validation/meshes/tpb_h2p5.msh

time "$PY" validation/fenicsx/disc_p1.py
time "$PY" validation/fenicsx/disc_dg.py --alpha 50 1000
time "$PY" validation/fenicsx/tpb_cohesive.py
echo "run_all.sh: done"
