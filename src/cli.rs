//! The command line: `quadplan [edit [SCENE]]` (the interactive editor, on the built-in default
//! scene when none is named), `quadplan solve SCENE [--csv FILE] [--dt 0.01] [--json]` and
//! `quadplan render SCENE --out FILE.png [--width W] [--height H] [--time S | --ghosts N]
//! [--camera AZ_DEG,EL_DEG,DIST_M] [--no-solve]`.
//!
//! Exit codes: 0 when the plan converged and passed the dense check, 1 when the planner ran but
//! did not produce a verified solution, 2 for bad input (a scene error, a bad `--dt`, a CSV path
//! that cannot be written), with a one-line error on stderr.

use crate::planner::limits::LimitKind;
use crate::planner::verify::Excess;
use crate::planner::{plan, Control, Plan, PlanStatus, Sample, Trajectory};
use crate::scene::{self, Scene};
use anyhow::{bail, Context};
use clap::{Args, Parser, Subcommand};
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The exact CSV header of a sampled trajectory (SI units, rad, rad/s, N·m).
pub const CSV_HEADER: &str = "t,x,y,z,alpha,beta,gamma,w1,w2,w3,w4,tau1,tau2,tau3,tau4";

/// Most rows a CSV may have (a guard against a tiny `--dt`).
pub const MAX_CSV_ROWS: usize = 10_000_000;

/// Time-optimal quadrotor trajectory planning.
#[derive(Debug, Parser)]
#[command(name = "quadplan", version, about)]
pub struct Cli {
    /// What to do (default: open the editor on the built-in scene).
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Open the interactive editor on a scene file (default: the built-in example 1, fine).
    Edit(EditArgs),
    /// Plan the trajectory of a scene file and report it.
    Solve(SolveArgs),
    /// Solve a scene and write a picture of it (PNG), off screen: no display or GPU needed.
    Render(RenderArgs),
}

/// Arguments of `quadplan edit`.
#[derive(Debug, Args)]
pub struct EditArgs {
    /// The scene file (TOML); the built-in default scene when absent.
    pub scene: Option<PathBuf>,
}

/// Arguments of `quadplan render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// The PNG file to write.
    #[arg(long, value_name = "FILE.png")]
    pub out: PathBuf,
    /// Image width in pixels.
    #[arg(long, default_value_t = 1280)]
    pub width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 720)]
    pub height: u32,
    /// Show the vehicle at this time in seconds (default: half way).
    #[arg(
        long,
        value_name = "SECONDS",
        conflicts_with = "ghosts",
        allow_negative_numbers = true
    )]
    pub time: Option<f64>,
    /// Show this many ghost poses spread over the trajectory instead of one vehicle.
    #[arg(long, value_name = "N")]
    pub ghosts: Option<usize>,
    /// Camera azimuth and elevation in degrees and distance in metres around the workspace
    /// centre (default: a view that frames the workspace).
    #[arg(long, value_name = "AZ_DEG,EL_DEG,DIST_M", allow_hyphen_values = true)]
    pub camera: Option<String>,
    /// Draw the scene and its initial control polygon without solving.
    #[arg(long)]
    pub no_solve: bool,
}

/// Arguments of `quadplan solve`.
#[derive(Debug, Args)]
pub struct SolveArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Write the trajectory sampled every `--dt` seconds to this CSV file.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Sampling step of the CSV in seconds.
    #[arg(
        long,
        default_value_t = 0.01,
        allow_negative_numbers = true,
        value_name = "SECONDS"
    )]
    pub dt: f64,
    /// Print one JSON object on stdout instead of the human summary.
    #[arg(long)]
    pub json: bool,
}

/// How a command that ran to the end went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// A converged plan that passed the dense check.
    Verified,
    /// The planner ran but its result is not a verified solution.
    Unverified,
}

impl Outcome {
    /// The process exit code: 0 verified, 1 not.
    pub fn exit_code(self) -> ExitCode {
        match self {
            Outcome::Verified => ExitCode::SUCCESS,
            Outcome::Unverified => ExitCode::from(1),
        }
    }
}

/// Exit code of bad input.
pub const EXIT_BAD_INPUT: u8 = 2;

/// Parses the process arguments, runs the command and returns the exit code; errors go to
/// stderr as one line.
pub fn main() -> ExitCode {
    crate::memory::retain_freed_memory();
    let cli = Cli::parse();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    match run(&cli, &mut out) {
        Ok(outcome) => outcome.exit_code(),
        Err(e) => {
            eprintln!("{}", one_line(&format!("{e:#}")));
            ExitCode::from(EXIT_BAD_INPUT)
        }
    }
}

/// Collapses line breaks so that an error stays on one line.
fn one_line(message: &str) -> String {
    message.lines().map(str::trim).collect::<Vec<_>>().join(" ")
}

/// Runs a parsed command line, writing its report to `out`. Every error is bad input.
pub fn run(cli: &Cli, out: &mut dyn Write) -> anyhow::Result<Outcome> {
    match &cli.command {
        Some(Command::Solve(args)) => solve(args, out),
        Some(Command::Render(args)) => render(args, out),
        Some(Command::Edit(args)) => edit(args.scene.as_deref()),
        None => edit(None),
    }
}

/// `quadplan edit`: opens the editor window on the scene (or the built-in one) until closed.
fn edit(path: Option<&Path>) -> anyhow::Result<Outcome> {
    let scene = match path {
        Some(path) => scene::load(path)?,
        None => scene::default_scene(),
    };
    crate::app::run(scene).map_err(|e| anyhow::anyhow!("cannot open the editor window: {e}"))?;
    Ok(Outcome::Verified)
}

/// `quadplan render`: loads the scene, solves it unless told not to, renders off screen and
/// writes the PNG (atomically). Prints which adapter and backend drew it.
pub fn render(args: &RenderArgs, out: &mut dyn Write) -> anyhow::Result<Outcome> {
    let camera = args.camera.as_deref().map(parse_camera).transpose()?;
    if let Some(t) = args.time {
        if !(t.is_finite() && t >= 0.0) {
            bail!("--time: must be a finite time in seconds, got {t}");
        }
    }
    let dir = csv_dir(&args.out);
    if !dir.is_dir() {
        bail!(
            "--out {}: directory {} does not exist",
            args.out.display(),
            dir.display()
        );
    }
    let scene = scene::load(&args.scene)?;
    let spec = crate::export::PictureSpec {
        width: args.width,
        height: args.height,
        time_s: args.time,
        ghosts: args.ghosts.unwrap_or(0),
        camera,
    };
    let exported = crate::export::export_picture(
        scene.problem(),
        scene.plan_settings(),
        !args.no_solve,
        &spec,
        &args.out,
    )?;
    writeln!(out, "rendered by {}", exported.adapter)?;
    let verified = match &exported.plan {
        Some(plan) => {
            writeln!(
                out,
                "{}: {} T = {:.3} s ({} iterations)",
                scene.display_name(),
                plan.status,
                plan.trajectory.duration_s(),
                plan.iterations
            )?;
            plan.status.is_success() && plan.verification.holds
        }
        None => true,
    };
    writeln!(out, "wrote {}", args.out.display())?;
    Ok(if verified {
        Outcome::Verified
    } else {
        Outcome::Unverified
    })
}

/// Parses `AZ_DEG,EL_DEG,DIST_M` into radians and metres.
fn parse_camera(text: &str) -> anyhow::Result<[f32; 3]> {
    let parts: Vec<f32> = text
        .split(',')
        .map(|p| p.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("--camera {text}: expected AZ_DEG,EL_DEG,DIST_M"))?;
    match parts.as_slice() {
        [az, el, dist] if az.is_finite() && el.is_finite() && dist.is_finite() && *dist > 0.0 => {
            Ok([az.to_radians(), el.to_radians(), *dist])
        }
        _ => bail!("--camera {text}: expected three numbers AZ_DEG,EL_DEG,DIST_M with DIST_M > 0"),
    }
}

/// `quadplan solve`: loads the scene, plans, writes the CSV if asked, reports.
pub fn solve(args: &SolveArgs, out: &mut dyn Write) -> anyhow::Result<Outcome> {
    check_dt(args.dt)?;
    if let Some(csv) = &args.csv {
        check_csv_target(csv)?;
        let same = match (
            std::fs::canonicalize(csv),
            std::fs::canonicalize(&args.scene),
        ) {
            (Ok(a), Ok(b)) => a == b,
            _ => false,
        };
        if same {
            bail!("--csv {}: would overwrite the scene file", csv.display());
        }
    }
    let scene = scene::load(&args.scene)?;
    let plan = plan(
        scene.problem(),
        scene.plan_settings(),
        None,
        Control::default(),
    );
    let csv_rows = match &args.csv {
        Some(path) => Some(write_csv_atomic(path, &plan.trajectory, args.dt)?),
        None => None,
    };
    let report = SolveReport::new(&scene, &plan, args.csv.as_deref(), csv_rows);
    if args.json {
        serde_json::to_writer(&mut *out, &report).context("cannot write the JSON report")?;
        writeln!(out).context("cannot write the JSON report")?;
    } else {
        report.write_human(out).context("cannot write the report")?;
    }
    Ok(if plan.status.is_success() && plan.verification.holds {
        Outcome::Verified
    } else {
        Outcome::Unverified
    })
}

/// Refuses a sampling step that is not a finite positive number of seconds.
pub fn check_dt(dt_s: f64) -> anyhow::Result<()> {
    if !(dt_s.is_finite() && dt_s > 0.0) {
        bail!("--dt: must be a finite positive number of seconds, got {dt_s}");
    }
    Ok(())
}

/// Refuses, before any solving, a CSV path whose directory does not exist or that is a directory.
pub fn check_csv_target(path: &Path) -> anyhow::Result<()> {
    let dir = csv_dir(path);
    if !dir.is_dir() {
        bail!(
            "--csv {}: directory {} does not exist",
            path.display(),
            dir.display()
        );
    }
    if path.is_dir() {
        bail!("--csv {}: is a directory", path.display());
    }
    Ok(())
}

fn csv_dir(path: &Path) -> &Path {
    crate::atomic::parent_dir(path)
}

/// Writes the CSV rows of `samples` (header first) to `w`.
pub fn write_csv(w: &mut dyn Write, samples: &[Sample]) -> std::io::Result<()> {
    writeln!(w, "{CSV_HEADER}")?;
    for s in samples {
        let [x, y, z] = s.position_m;
        let [alpha, beta, gamma] = s.attitude_rad;
        let [w1, w2, w3, w4] = s.rotor_speed_radps();
        let [t1, t2, t3, t4] = s.torque_nm;
        writeln!(
            w,
            "{},{x},{y},{z},{alpha},{beta},{gamma},{w1},{w2},{w3},{w4},{t1},{t2},{t3},{t4}",
            s.t_s
        )?;
    }
    Ok(())
}

/// Writes `trajectory` sampled every `dt_s` (first row t = 0, last row t = T) to `path`: into a
/// temporary file in the same directory, renamed over `path` only once complete, so that `path`
/// never holds a partial file; on any error the temporary file is removed. Returns the number of
/// data rows.
pub fn write_csv_atomic(path: &Path, trajectory: &Trajectory, dt_s: f64) -> anyhow::Result<usize> {
    check_dt(dt_s)?;
    let total = trajectory.duration_s();
    let rows = (total / dt_s).ceil() + 1.0;
    if !(rows.is_finite() && rows <= MAX_CSV_ROWS as f64) {
        bail!("--dt: {dt_s} s over T = {total} s would write more than {MAX_CSV_ROWS} rows");
    }
    let samples = trajectory.sample_every(dt_s);
    crate::atomic::write_atomic(path, |w| write_csv(w, &samples).map(|()| samples.len()))
        .with_context(|| format!("--csv {}: cannot write", path.display()))
}

/// The outcome of `quadplan solve`, as printed by `--json`.
#[derive(Debug, Clone, Serialize)]
pub struct SolveReport {
    /// The scene's name (its file name when it has none).
    pub scene: String,
    /// The scene file as given.
    pub scene_file: String,
    /// How planning ended.
    pub status: PlanStatus,
    /// Whether the trajectory converged and passed the dense check.
    pub verified: bool,
    /// Total duration in s.
    #[serde(rename = "T")]
    pub duration_s: f64,
    /// SQP iterations over all segments, refinements and routes.
    pub iterations: usize,
    /// Wall-clock solve time in ms.
    pub solve_ms: f64,
    /// Largest relative excess over all limits on the dense grid (0 when all hold).
    pub max_violation: f64,
    /// Binding limits, by name.
    pub binding: Vec<String>,
    /// Binding limits, structured.
    pub binding_kinds: Vec<LimitKind>,
    /// Routes tried around obstacles.
    pub routes_tried: usize,
    /// Index of the route kept.
    pub route: usize,
    /// Rest-to-rest segments of the trajectory.
    pub segments: usize,
    /// Instants checked by the dense verification.
    pub verification_samples: usize,
    /// The limit closest to (or furthest past) its tolerance on the dense grid.
    pub worst_limit: Option<Excess>,
    /// The CSV written, if any.
    pub csv: Option<String>,
    /// Data rows in the CSV.
    pub csv_rows: Option<usize>,
}

impl SolveReport {
    /// Collects the report of `plan` on `scene`.
    pub fn new(scene: &Scene, plan: &Plan, csv: Option<&Path>, csv_rows: Option<usize>) -> Self {
        Self {
            scene: scene.display_name().to_string(),
            scene_file: scene.source_name().to_string(),
            status: plan.status,
            verified: plan.status.is_success() && plan.verification.holds,
            duration_s: plan.trajectory.duration_s(),
            iterations: plan.iterations,
            solve_ms: plan.solve_time.as_secs_f64() * 1e3,
            max_violation: plan.verification.max_violation(),
            binding: plan.binding.iter().map(ToString::to_string).collect(),
            binding_kinds: plan.binding.clone(),
            routes_tried: plan.routes_tried,
            route: plan.route,
            segments: plan.trajectory.segments.len(),
            verification_samples: plan.verification.samples,
            worst_limit: plan.verification.worst_limit(),
            csv: csv.map(|p| p.display().to_string()),
            csv_rows,
        }
    }

    /// The human summary: a few lines.
    pub fn write_human(&self, out: &mut dyn Write) -> std::io::Result<()> {
        writeln!(out, "scene:         {} ({})", self.scene, self.scene_file)?;
        writeln!(out, "status:        {}", self.status)?;
        writeln!(
            out,
            "T:             {:.4} s ({} segment{})",
            self.duration_s,
            self.segments,
            if self.segments == 1 { "" } else { "s" }
        )?;
        writeln!(
            out,
            "iterations:    {} ({} route{} tried)",
            self.iterations,
            self.routes_tried,
            if self.routes_tried == 1 { "" } else { "s" }
        )?;
        writeln!(out, "solve time:    {:.1} ms", self.solve_ms)?;
        writeln!(out, "max violation: {:.3e} (relative)", self.max_violation)?;
        let binding = if self.binding.is_empty() {
            "none".to_string()
        } else {
            self.binding.join(", ")
        };
        writeln!(out, "binding:       {binding}")?;
        let worst = match &self.worst_limit {
            Some(e) => format!(
                "; worst: {} at t = {:.3} s ({:.2} of its tolerance)",
                e.limit, e.t_s, e.tolerance_ratio
            ),
            None => String::new(),
        };
        writeln!(
            out,
            "verification:  {} on {} samples{worst}",
            if self.verified { "holds" } else { "FAILS" },
            self.verification_samples
        )?;
        if let (Some(csv), Some(rows)) = (&self.csv, self.csv_rows) {
            writeln!(out, "csv:           {rows} rows to {csv}")?;
        }
        Ok(())
    }
}
