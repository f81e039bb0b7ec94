# Crack figure of block-structure runs: block-boundary interfaces coloured by the VTU `mode` field.
# Usage: python3 blocks_cracks.py OUT.png RUN/steps/step_A.vtu [RUN/steps/step_B.vtu ...]  (needs meshio, matplotlib)
import meshio, sys, numpy as np
import matplotlib; matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.collections import LineCollection
out = sys.argv[1]; files = sys.argv[2:]
fig, axes = plt.subplots(1, len(files), figsize=(4.2*len(files), 4.6 if 'bd' in files[0] else 7.5))
for ax, f in zip(np.atleast_1d(axes), files):
    m = meshio.read(f)
    pts = m.points[:, :2]
    for cb, d in zip(m.cells, m.cell_data["mode"]):
        if cb.type != "quad": continue
        q = cb.data; mode = np.asarray(d).ravel()
        seg = np.stack([pts[q[:, 0]], pts[q[:, 1]]], axis=1)
        ax.add_collection(LineCollection(seg[mode == 0], lw=0.25, color="0.75"))
        for val, col, lw in [(1, "#f4a582", 0.9), (-1, "#92c5de", 0.9), (2, "#b2182b", 1.8), (-2, "#2166ac", 1.8)]:
            ax.add_collection(LineCollection(seg[mode == val], lw=lw, color=col))
    fd = m.field_data
    ax.set_title("step %d, %.3g kN%s" % (int(fd["step"][0][0]), fd["load_N"][0][0] / 1e3, " (relaxation)" if fd["relaxation"][0][0] else ""), fontsize=9)
    ax.set_aspect("equal"); ax.autoscale(); ax.set_xticks([]); ax.set_yticks([])
fig.suptitle("block boundaries: grey intact; light red/blue softening tension/shear; dark red/blue cracked tension/shear", fontsize=8)
fig.tight_layout(); fig.savefig(out, dpi=130)
