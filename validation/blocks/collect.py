# One CSV row per run of the block studies of this folder (docs/results_blocks.md, "Pre-peak damage in the
# UCS", "UCS block-seed scatter"), read from each run's summary.json and path.csv.
# Usage: python3 collect.py OUT.csv CONFIG=STUDY_DIR [CONFIG=STUDY_DIR ...] [CONFIG=RUN_DIR@H ...]
#   CONFIG names the block population ("boundary", "inner", "disc"); STUDY_DIR is a `czfem study` output folder;
#   RUN_DIR@H one `czfem run` output folder of a case without blocks (the all-edge references), meshed at h = H.
# Columns: the configuration and block type, E CoV and seed per block, block seed, d and h (m), equations, the peak
# (step, load, strength in MPa: UCS = P/W, BTS = 2P/(pi D t)), the softening interfaces at the peak split
# tension / shear and the tension share, the lowest equilibrium past the peak as a fraction of it (empty if
# none: the peak was not passed) and the lowest load of any step past it (relaxation steps included), steps,
# relaxation steps, Newton iterations (in all and up to the peak step), how the run ended, wall time.
import csv, json, sys, tomllib
from pathlib import Path

rows = []
for arg in sys.argv[2:]:
    config, study = arg.split("=", 1)
    if "@" in study:  # one run without blocks
        study, h = study.split("@")
        runs = [(Path(study), {"mesh": {"size": float(h)}})]
    else:
        runs = [(run, tomllib.loads((Path(study) / "cases" / (run.name + ".toml")).read_text()))
                for run in sorted(Path(study, "runs").iterdir())]
    for run, case in runs:
        if not (run / "summary.json").exists():
            continue
        s = json.loads((run / "summary.json").read_text())
        if s["status"] == "running":
            continue
        b = case.get("blocks", {"type": "all-edge", "size": "", "seed": ""})
        path = list(csv.DictReader(open(run / "path.csv")))
        peak = s["peak_step"]
        after = [float(r["load_N"]) for r in path if int(r["step"]) > peak and r["control_mode"] != "relaxation"]
        anyafter = [float(r["load_N"]) for r in path if int(r["step"]) > peak]
        t, sh = s["softening_tension_at_peak"], s["softening_shear_at_peak"]
        strength = s["ucs_Pa"] if s["ucs_Pa"] is not None else s["brazilian_strength_Pa"]
        rows.append({
            "configuration": config,
            "block_type": b["type"],
            "young_cov": b.get("young_heterogeneity", {}).get("cov", 0.0),
            "young_seed": b.get("young_heterogeneity", {}).get("seed", ""),
            "block_seed": b.get("seed", 0),
            "d_m": b["size"],
            "h_m": case["mesh"]["size"],
            "interfaces": s["interfaces"],
            "equations": s["dofs"],
            "peak_step": peak,
            "peak_load_N": "%.6g" % s["peak_load_N"],
            "strength_MPa": "%.4g" % (strength / 1e6) if strength else "",
            "softening_tension_at_peak": t,
            "softening_shear_at_peak": sh,
            "tension_share": "%.3f" % (t / (t + sh)) if t + sh else "",
            "lowest_after_peak": "%.3f" % (min(after) / s["peak_load_N"]) if after else "",
            "lowest_any_after_peak": "%.3f" % (min(anyafter) / s["peak_load_N"]) if anyafter else "",
            "steps": s["steps"],
            "relaxation_steps": len(s["relaxation_steps"]),
            "newton_iterations": s["newton_iterations"],
            "iterations_to_peak": sum(int(r["iterations"]) for r in path if int(r["step"]) <= peak),
            "ended": ":".join(s["status"].split(":")[:2]).split(" (")[0],
            "wall_s": "%.1f" % s["wall_s"],
        })
with open(sys.argv[1], "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=list(rows[0]))
    w.writeheader()
    w.writerows(rows)
