# Where the interfaces softening at (near) the peak of a UCS run lie, and in which mode: counts of tension- and
# shear-dominated softening or cracked interfaces (VTU `mode` = ±1, ±2) by the angle of the interface to the
# load axis (0° = vertical, parallel to the load: the orientation of an axial splitting crack) and by the
# distance to the platens. 15–35° holds the planes of largest Mohr–Coulomb stress ratio in uniaxial compression
# (45° − φ/2 = 27.5° from the load axis for φ = 35°). Reads the step VTU at or below the peak step of summary.json.
# Usage: python3 orientation.py RUN_DIR [RUN_DIR ...] (needs meshio)   Prints one block of rows per run.
import json, sys
from pathlib import Path
import meshio, numpy as np

for run in map(Path, sys.argv[1:]):
    s = json.loads((run / "summary.json").read_text())
    vtus = sorted((run / "steps").glob("step_*.vtu"), key=lambda p: int(p.stem[5:]))
    vtu = [v for v in vtus if int(v.stem[5:]) <= s["peak_step"]][-1]
    m = meshio.read(vtu)
    pts = m.points[:, :2]
    segs, modes = [], []
    for cb, d in zip(m.cells, m.cell_data["mode"]):
        if cb.type == "quad":
            segs.append(np.stack([pts[cb.data[:, 0]], pts[cb.data[:, 1]]], axis=1))
            modes.append(np.asarray(d).ravel())
    seg, mode = np.concatenate(segs), np.concatenate(modes)
    v = seg[:, 1] - seg[:, 0]
    ang = np.degrees(np.arctan2(np.abs(v[:, 0]), np.abs(v[:, 1])))  # 0 = vertical
    ymid = seg[:, :, 1].mean(axis=1)
    y0, y1 = pts[:, 1].min(), pts[:, 1].max()
    near = np.minimum(ymid - y0, y1 - ymid) < 0.01
    print("%s: %s (peak step %d)" % (run.name, vtu.name, s["peak_step"]))
    print("  angle to load   all  tension shear  tension share | within 10 mm of a platen: tension shear")
    for lo, hi in [(0, 15), (15, 35), (35, 60), (60, 90.1)]:
        sel = (ang >= lo) & (ang < hi)
        t = np.sum(sel & (mode > 0)); sh = np.sum(sel & (mode < 0))
        tn = np.sum(sel & near & (mode > 0)); sn = np.sum(sel & near & (mode < 0))
        print("  %2d–%2d°       %5d  %5d  %5d  %5s         | %5d %5d" % (lo, min(hi, 90), np.sum(sel), t, sh,
              "%.2f" % (t / (t + sh)) if t + sh else "-", tn, sn))
    t = np.sum(mode > 0); sh = np.sum(mode < 0)
    print("  all           %5d  %5d  %5d  %.2f          | %5d %5d" % (len(mode), t, sh, t / max(t + sh, 1),
          np.sum(near & (mode > 0)), np.sum(near & (mode < 0))))
