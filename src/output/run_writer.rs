//! The observer that writes a run's outputs while it goes: VTU steps + PVD, `path.csv`, progress, and at the
//! end the figures.
//!
//! VTU field data (one value per file): `step`, `relaxation` (1 for a relaxation step: a damped state on the
//! way to an equilibrium, not one), `lambda`, `load_N` (N), `platen_disp_m`, `monitor_m` (m).
//!
//! VTU fields (docs/outputs.md): point data `displacement` (m, 3 components); triangle cell data `sigma_xx`,
//! `sigma_yy`, `sigma_xy` (Pa), `region`; interface (quad) cell data `opening`, `slip` (m, mean of the two
//! points), `traction_n`, `traction_s` (Pa), `damage` (mean softening measure in [0, 1]), `kappa` (m), `mode`
//! (0 intact, ±1 softening, ±2 fully cracked; + tension-dominated, − shear-dominated) and `dissipated`
//! (cumulative dissipated energy per unit interface area, J/m²).

use crate::case::{Case, TestKind, VtuEncoding};
use crate::cracks::{
    disc_cracks, interface_damage, interface_mode, loading_axis, main_crack, DiscCracks, MainCrack,
};
use crate::law::gbk::GbkState;
use crate::model::Model;
use crate::output::csv::write_path_csv;
use crate::output::manifest::Manifest;
use crate::output::plot::{self, CrackKind, CrackPatternSpec, PlotSpec, Series, Style};
use crate::output::pvd::{step_file_name, Checkpoints, PvdWriter};
use crate::output::vtu::{
    interface_quads, write_vtu_with_fields, CellArray, Encoding, FieldArray, PointArray, Values,
    VtuGrid,
};
use crate::solver::path::{Observer, PathOutcome, StepRecord, StepView};
use crate::solver::stats::SolverStats;
use indicatif::{ProgressBar, ProgressStyle};
use std::collections::HashMap;
use std::io;
use std::path::{Path, PathBuf};

fn to_io<E: std::fmt::Display>(e: E) -> io::Error {
    io::Error::other(e.to_string())
}

/// The state of one step kept for writing later (the peak is known only after it has passed).
struct Snapshot {
    record: StepRecord,
    u_full: Vec<f64>,
    points: Vec<[crate::assembly::PointResult; 2]>,
    dissipation: Vec<f64>,
    stresses: Vec<[f64; 3]>,
    modes: Vec<f64>,
}

/// The main crack of a snapshot (its interfaces with mode ±2).
fn main_crack_of(model: &Model, s: &Snapshot) -> Option<MainCrack> {
    let cracked: Vec<bool> = s.modes.iter().map(|m| m.abs() == 2.0).collect();
    main_crack(&model.mesh, &cracked, loading_axis(model)?)
}

/// A length in m as mm with one decimal.
fn fmt_mm(v: f64) -> String {
    format!("{:.1}", 1e3 * v)
}

/// Writes outputs as the path advances; see the module documentation.
pub struct RunWriter<'m> {
    model: &'m Model,
    out_dir: PathBuf,
    encoding: Encoding,
    vtu_every: usize,
    figures: bool,
    test: TestKind,
    records: Vec<StepRecord>,
    written: Vec<(usize, String)>,
    quads: Vec<[usize; 4]>,
    progress: ProgressBar,
    quiet: bool,
    peak: Option<Snapshot>,
    last: Option<Snapshot>,
    outline: Vec<[(f64, f64); 2]>,
    specimen: (f64, f64),
    manifest: Manifest,
    pvd: PvdWriter,
    pvd_due: Checkpoints,
    csv_due: Checkpoints,
    /// Solver statistics copied at every step.
    pub stats: SolverStats,
}

impl<'m> RunWriter<'m> {
    /// The softening interfaces of the peak step split by dominant mode (tension, shear); (0, 0) before
    /// any step.
    pub fn softening_split_at_peak(&self) -> (usize, usize) {
        self.peak
            .as_ref()
            .map_or((0, 0), |p| crate::cracks::softening_split(&p.modes))
    }

    /// Prepares the output folder (it must exist) for `model`; every file written is claimed in `manifest`
    /// first.
    pub fn new(
        model: &'m Model,
        case: &Case,
        out_dir: &Path,
        quiet: bool,
        mut manifest: Manifest,
    ) -> io::Result<Self> {
        std::fs::create_dir_all(out_dir.join("steps"))?;
        manifest
            .claim(["path.csv", "result.pvd"].into_iter().chain(FIGURES))
            .map_err(io::Error::other)?;
        let progress = if quiet {
            ProgressBar::hidden()
        } else {
            let pb = ProgressBar::new_spinner();
            pb.set_style(
                ProgressStyle::with_template("{spinner} {elapsed_precise} {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_spinner()),
            );
            pb.enable_steady_tick(std::time::Duration::from_millis(200));
            pb
        };
        let encoding = match case.output.encoding {
            VtuEncoding::Binary => Encoding::AppendedRaw,
            VtuEncoding::Base64 => Encoding::Base64,
            VtuEncoding::Ascii => Encoding::Ascii,
        };
        Ok(RunWriter {
            model,
            out_dir: out_dir.to_path_buf(),
            encoding,
            vtu_every: case.output.vtu_every,
            figures: case.output.figures,
            test: case.report.test,
            records: Vec::new(),
            written: Vec::new(),
            quads: interface_quads(&model.mesh),
            progress,
            quiet,
            peak: None,
            last: None,
            outline: boundary_outline(model),
            specimen: model.specimen_size(&case.report),
            manifest,
            pvd: PvdWriter::new(&out_dir.join("result.pvd")),
            pvd_due: Checkpoints::new(1),
            csv_due: Checkpoints::new(10),
            stats: SolverStats::default(),
        })
    }

    fn snapshot(&self, view: &StepView<'_>) -> Snapshot {
        let model = self.model;
        let committed: Vec<[GbkState; 2]> = view
            .state
            .points
            .iter()
            .map(|p| [p[0].response.state, p[1].response.state])
            .collect();
        Snapshot {
            record: view.record.clone(),
            u_full: view.u_full.to_vec(),
            points: view.state.points.clone(),
            dissipation: view.interface_dissipation.to_vec(),
            stresses: view.system.assembler.stresses(model, view.u_full),
            modes: (0..committed.len())
                .map(|i| interface_mode(model, i, &committed[i]))
                .collect(),
        }
    }

    /// Writes the VTU of a snapshot and rewrites the PVD.
    fn write_step(&mut self, s: &Snapshot) -> io::Result<()> {
        let step = s.record.step;
        let name = step_file_name(step);
        if self.written.iter().any(|(k, _)| *k == step) {
            return Ok(());
        }
        // the step files the run will write next (every vtu_every-th), claimed in one block
        let every = self.vtu_every;
        let next = (1..)
            .map(move |i| step - step % every.max(1) + i * every)
            .take_while(move |_| every > 0)
            .map(step_file_name);
        self.manifest
            .claim_block(&name, next)
            .map_err(io::Error::other)?;
        let model = self.model;
        let n_if = model.mesh.interfaces.len();
        let mean = |f: &dyn Fn(&crate::assembly::PointResult) -> f64| -> Vec<f64> {
            s.points
                .iter()
                .map(|p| 0.5 * (f(&p[0]) + f(&p[1])))
                .collect()
        };
        let committed: Vec<[GbkState; 2]> = s
            .points
            .iter()
            .map(|p| [p[0].response.state, p[1].response.state])
            .collect();
        let dissipated: Vec<f64> = (0..n_if)
            .map(|i| s.dissipation[i] / (model.frames[i].length * model.thickness))
            .collect();
        let point_data = [PointArray {
            name: "displacement".into(),
            components: 2,
            values: Values::Float64(s.u_full.clone()),
        }];
        let tri = |c: usize| Some(s.stresses.iter().map(|v| v[c]).collect::<Vec<f64>>());
        let cell_data = vec![
            CellArray::float("sigma_xx", 1, tri(0), None),
            CellArray::float("sigma_yy", 1, tri(1), None),
            CellArray::float("sigma_xy", 1, tri(2), None),
            CellArray::int(
                "region",
                1,
                Some(
                    model
                        .mesh
                        .triangle_region
                        .iter()
                        .map(|&r| r as i32)
                        .collect(),
                ),
                None,
            ),
            CellArray::float("opening", 1, None, Some(mean(&|p| p.jump[0]))),
            CellArray::float("slip", 1, None, Some(mean(&|p| p.jump[1]))),
            CellArray::float(
                "traction_n",
                1,
                None,
                Some(mean(&|p| p.response.traction[0])),
            ),
            CellArray::float(
                "traction_s",
                1,
                None,
                Some(mean(&|p| p.response.traction[1])),
            ),
            CellArray::float(
                "damage",
                1,
                None,
                Some(
                    (0..n_if)
                        .map(|i| interface_damage(model, i, &committed[i]))
                        .collect(),
                ),
            ),
            CellArray::float("kappa", 1, None, Some(mean(&|p| p.response.state.kappa))),
            CellArray::float("mode", 1, None, Some(s.modes.clone())),
            CellArray::float("dissipated", 1, None, Some(dissipated)),
        ];
        let grid = VtuGrid {
            points: &model.mesh.coords,
            triangles: &model.mesh.triangles,
            quads: &self.quads,
        };
        let r = &s.record;
        let field_data = [
            FieldArray::int("step", &[r.step as i32]),
            FieldArray::int("relaxation", &[i32::from(r.is_relaxation())]),
            FieldArray::float("lambda", &[r.lambda]),
            FieldArray::float("load_N", &[r.load_n]),
            FieldArray::float("platen_disp_m", &[r.platen_disp_m]),
            FieldArray::float("monitor_m", &[r.monitor_m]),
        ];
        write_vtu_with_fields(
            &self.out_dir.join(&name),
            &grid,
            &field_data,
            &point_data,
            &cell_data,
            self.encoding,
        )
        .map_err(to_io)?;
        self.pvd.add(step as f64, &name).map_err(to_io)?;
        self.written.push((step, name));
        self.written.sort();
        if self.pvd_due.due(self.written.len()) {
            self.pvd.write().map_err(to_io)?;
        }
        Ok(())
    }

    /// The steps recorded so far (all of them once the path has ended).
    pub fn records(&self) -> &[StepRecord] {
        &self.records
    }

    /// Stops the progress display (on errors).
    pub fn finish_progress(&self) {
        self.progress.finish_and_clear();
    }

    /// Writes `path.csv`, the remaining VTU files (peak, last), the PVD and the figures. Every one is tried
    /// even if an earlier one fails; the first failure is returned.
    pub fn finish(&mut self, outcome: &PathOutcome) -> io::Result<()> {
        self.progress.finish_and_clear();
        let mut first_error =
            write_path_csv(&self.out_dir.join("path.csv"), &outcome.records).err();
        for which in [true, false] {
            let snap = if which {
                self.peak.take()
            } else {
                self.last.take()
            };
            if let Some(s) = snap {
                if let Err(e) = self.write_step(&s) {
                    first_error.get_or_insert(e);
                }
                *(if which {
                    &mut self.peak
                } else {
                    &mut self.last
                }) = Some(s);
            }
        }
        if !self.written.is_empty() {
            if let Err(e) = self.pvd.write() {
                first_error.get_or_insert(to_io(e));
            }
        }
        if self.figures {
            if let Err(e) = self.draw_figures(outcome) {
                first_error.get_or_insert(to_io(e));
            }
        }
        first_error.map_or(Ok(()), Err)
    }

    /// The main crack of the last step written ([`crate::cracks::main_crack`] along the loading platen's
    /// axis), if the model has a loading platen and a cracked interface.
    pub fn main_crack_final(&self) -> Option<MainCrack> {
        main_crack_of(self.model, self.last.as_ref()?)
    }

    /// [`crate::cracks::disc_cracks`] of the last step written, the loading platen's group the loaded jaw,
    /// with the first full crack at `first_full` (m); `None` without a loading platen.
    pub fn disc_cracks_final(&self, first_full: Option<[f64; 2]>) -> Option<DiscCracks> {
        let s = self.last.as_ref()?;
        let cracked: Vec<bool> = s.modes.iter().map(|m| m.abs() == 2.0).collect();
        let group = &self.model.platens[self.model.load_platen?].group;
        disc_cracks(
            &self.model.mesh,
            &cracked,
            loading_axis(self.model)?,
            group,
            first_full,
        )
    }

    fn draw_figures(&self, outcome: &PathOutcome) -> Result<(), plot::PlotError> {
        let r = &outcome.records;
        if r.len() < 2 {
            return Ok(());
        }
        let kn = |v: f64| v / 1e3;
        let mm = |v: f64| v * 1e3;
        let mut spec = PlotSpec::new(
            format!("{}: load vs platen displacement", self.model.name),
            "platen displacement (mm)",
            "load (kN)",
        );
        spec.series.push(Series::new(
            "czfem",
            r.iter()
                .map(|s| (mm(s.platen_disp_m), kn(s.load_n)))
                .collect(),
            Style::LineMarkers,
        ));
        spec.series.extend(relaxation_markers(r, |s| {
            (mm(s.platen_disp_m), kn(s.load_n))
        }));
        plot::line_plot(&self.out_dir.join("load_displacement.png"), &spec)?;
        if r.iter().any(|s| s.monitor_m != 0.0) {
            let mut spec = PlotSpec::new(
                format!("{}: load vs control monitor", self.model.name),
                "monitor (mm)",
                "load (kN)",
            );
            spec.series.push(Series::new(
                "czfem",
                r.iter().map(|s| (mm(s.monitor_m), kn(s.load_n))).collect(),
                Style::LineMarkers,
            ));
            spec.series
                .extend(relaxation_markers(r, |s| (mm(s.monitor_m), kn(s.load_n))));
            plot::line_plot(&self.out_dir.join("load_monitor.png"), &spec)?;
        }
        let mut energy = PlotSpec::new(
            format!("{}: energy ledger", self.model.name),
            "step",
            "energy (J)",
        );
        let e = |f: &dyn Fn(&StepRecord) -> f64| {
            r.iter().map(|s| (s.step as f64, f(s))).collect::<Vec<_>>()
        };
        energy.series.push(Series::new(
            "external work",
            e(&|s| s.external_work_j),
            Style::Line,
        ));
        energy
            .series
            .push(Series::new("stored", e(&|s| s.stored_j), Style::Line));
        energy.series.push(Series::new(
            "dissipated",
            e(&|s| s.dissipated_j),
            Style::Line,
        ));
        let relaxed = r.iter().any(StepRecord::is_relaxation);
        if relaxed {
            energy.series.push(Series::new(
                "damping of relaxation steps",
                e(&|s| s.relaxation_j),
                Style::Line,
            ));
        }
        energy.series.push(Series::new(
            if relaxed {
                "stored + dissipated + damping"
            } else {
                "stored + dissipated"
            },
            e(&|s| s.stored_j + s.dissipated_j + s.relaxation_j),
            Style::Markers,
        ));
        plot::line_plot(&self.out_dir.join("energy.png"), &energy)?;
        if self.test == TestKind::Ucs {
            let (w, h) = self.specimen;
            let area = w * self.model.thickness;
            let mut ss = PlotSpec::new(
                format!("{}: stress–strain", self.model.name),
                "strain (10⁻³)",
                "axial stress (MPa)",
            );
            ss.series.push(Series::new(
                "axial (platen displacement / height)",
                r.iter()
                    .map(|s| (1e3 * s.platen_disp_m / h, s.load_n / area / 1e6))
                    .collect(),
                Style::Line,
            ));
            if r.iter().any(|s| s.monitor_m != 0.0) {
                ss.series.push(Series::new(
                    "lateral (monitor / width)",
                    r.iter()
                        .map(|s| (-1e3 * s.monitor_m / w, s.load_n / area / 1e6))
                        .collect(),
                    Style::Line,
                ));
            }
            plot::line_plot(&self.out_dir.join("stress_strain.png"), &ss)?;
        }
        if self.model.mesh.interfaces.is_empty() {
            return Ok(());
        }
        for (snap, file, label) in [
            (&self.peak, "cracks_peak.png", "at the peak"),
            (&self.last, "cracks_final.png", "at the end"),
        ] {
            let Some(s) = snap else { continue };
            let cracks: Vec<([(f64, f64); 2], CrackKind)> = s
                .modes
                .iter()
                .enumerate()
                .filter_map(|(i, &m)| {
                    let kind = match m {
                        m if m >= 2.0 => CrackKind::Tension,
                        m if m <= -2.0 => CrackKind::Shear,
                        m if m != 0.0 => CrackKind::Softening,
                        _ => return None,
                    };
                    let n = self.model.mesh.interfaces[i].nodes;
                    let (a, b) = (self.model.mesh.coords[n[0]], self.model.mesh.coords[n[1]]);
                    Some(([(a[0], a[1]), (b[0], b[1])], kind))
                })
                .collect();
            let main = match main_crack_of(self.model, s) {
                Some(c) => format!(
                    "; main crack {} … {} mm in {}",
                    fmt_mm(c.from_m),
                    fmt_mm(c.to_m),
                    c.axis
                ),
                None => String::new(),
            };
            let spec = CrackPatternSpec {
                title: format!(
                    "{}: cracks {label} (step {}){main}",
                    self.model.name, s.record.step
                ),
                outline: self.outline.clone(),
                cracks,
                size: (1000, 1000),
            };
            plot::crack_pattern(&self.out_dir.join(file), &spec)?;
        }
        Ok(())
    }
}

impl Observer for RunWriter<'_> {
    fn step(&mut self, view: &StepView<'_>) -> io::Result<()> {
        let rec = view.record;
        self.stats = view.system.stats();
        self.records.push(rec.clone());
        if !self.quiet && self.progress.is_hidden() && rec.step % 25 == 0 {
            eprintln!(
                "step {:>5}  {:<12} load {:>11.4e} N  monitor {:>10.3e} m  it {:>2}  cracked {:>5}",
                rec.step,
                rec.control_mode,
                rec.load_n,
                rec.monitor_m,
                rec.iterations,
                rec.cracked_interfaces
            );
        }
        self.progress.set_message(format!(
            "step {:>5}  {:<12} load {:>11.4e} N  disp {:>10.3e} m  monitor {:>10.3e} m  it {:>2}  cracked {:>5}",
            rec.step,
            rec.control_mode,
            rec.load_n,
            rec.platen_disp_m,
            rec.monitor_m,
            rec.iterations,
            rec.cracked_interfaces
        ));
        let due = rec.step == 0 || (self.vtu_every > 0 && rec.step % self.vtu_every == 0);
        let snap = self.snapshot(view);
        if due {
            self.write_step(&snap)?;
        }
        // the solver's running peak: equilibria only, so a relaxation step whose load passes the peak (a
        // damped state, not an equilibrium) is neither the peak's VTU nor its crack counts; the initial state
        // stands for it until there is one (the solver's peak step is 0 then)
        if view.is_peak || self.peak.is_none() {
            self.peak = Some(self.snapshot(view));
        }
        self.last = Some(snap);
        if self.csv_due.due(self.records.len()) {
            write_path_csv(&self.out_dir.join("path.csv"), &self.records)?;
        }
        Ok(())
    }

    fn message(&mut self, text: &str) {
        if self.quiet {
            return;
        }
        if self.progress.is_hidden() {
            eprintln!("  {text}");
        } else {
            self.progress.println(format!("  {text}"));
        }
    }
}

/// The figures a run may write (claimed in the manifest before any is drawn).
pub const FIGURES: [&str; 6] = [
    "load_displacement.png",
    "load_monitor.png",
    "energy.png",
    "stress_strain.png",
    "cracks_peak.png",
    "cracks_final.png",
];

/// Boundary segments of the original mesh (edges used by one triangle), for figures.
pub fn boundary_outline(model: &Model) -> Vec<[(f64, f64); 2]> {
    let mesh = &model.mesh;
    let mut count: HashMap<(usize, usize), (usize, [usize; 2])> = HashMap::new();
    for t in &mesh.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let (pa, pb) = (mesh.parent_node[a], mesh.parent_node[b]);
            let key = (pa.min(pb), pa.max(pb));
            count.entry(key).or_insert((0, [a, b])).0 += 1;
        }
    }
    let mut out: Vec<[(f64, f64); 2]> = count
        .values()
        .filter(|(c, _)| *c == 1)
        .map(|(_, [a, b])| {
            let (p, q) = (mesh.coords[*a], mesh.coords[*b]);
            [(p[0], p[1]), (q[0], q[1])]
        })
        .collect();
    out.sort_by(|x, y| x.partial_cmp(y).unwrap_or(std::cmp::Ordering::Equal));
    out
}

/// Markers on the relaxation steps of a curve (damped states between two equilibria), if there are any.
fn relaxation_markers(
    records: &[StepRecord],
    xy: impl Fn(&StepRecord) -> (f64, f64),
) -> Option<Series> {
    let points: Vec<(f64, f64)> = records
        .iter()
        .filter(|s| s.is_relaxation())
        .map(xy)
        .collect();
    (!points.is_empty()).then(|| {
        Series::new(
            "relaxation steps (damped, not equilibria)",
            points,
            Style::Markers,
        )
    })
}
