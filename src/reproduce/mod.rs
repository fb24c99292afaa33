//! `carbody reproduce`: every result of the paper, computed into one
//! directory, with a report that puts each headline claim of the paper
//! beside the computed value.
//!
//! The work is split into sections (modes, air spring, multiple scales and
//! numerical response, 3-DOF vs 10-DOF, stability chart); each writes its
//! CSV files and figures and returns the claims it checked. `summary.json`
//! and `report.md` collect them. Every file is written atomically; a
//! directory that carbody did not write (no `.carbody-output` marker) and
//! that is not empty is refused unless forced. A run holds the lock file
//! `.carbody-lock` (its process id) in the directory while it writes;
//! a second run into the same directory refuses while that process
//! lives, and takes over a lock whose process has ended.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use crate::figures::FigureError;
use crate::output::write_atomic;

pub mod airspring;
pub mod bump_stops;
pub mod chart;
pub mod compare;
pub mod continued;
pub mod modes;
pub mod sway;

/// Name of the marker file that identifies a directory carbody wrote.
pub const MARKER: &str = ".carbody-output";

/// Name of the lock file a run holds in its output directory.
pub const LOCK: &str = ".carbody-lock";

/// Whether process `pid` is running: `/proc/<pid>` where `/proc`
/// exists; elsewhere every process counts as running (a stale lock is
/// then removed by hand, as the message says). An implementation detail
/// of [`DirLock`]; public for the crate's tests.
#[doc(hidden)]
pub fn process_alive(pid: u32) -> bool {
    let proc = Path::new("/proc");
    !proc.is_dir() || proc.join(pid.to_string()).exists()
}

/// The lock of an output directory, removed when dropped (a run's end,
/// whether it succeeded or failed).
#[derive(Debug)]
pub struct DirLock {
    path: PathBuf,
}

impl DirLock {
    /// Takes the lock of `dir` (which must exist): creates `dir/.carbody-lock`
    /// with this process's id, or replaces one whose process has ended.
    ///
    /// # Errors
    /// [`ReproduceError::Locked`] while another live process holds it,
    /// [`ReproduceError::Io`].
    pub fn acquire(dir: &Path) -> Result<Self, ReproduceError> {
        use std::io::Write;
        let path = dir.join(LOCK);
        let io = |source| ReproduceError::Io {
            path: path.clone(),
            source,
        };
        // Two attempts: the second after removing a stale lock.
        for _ in 0..2 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    let held = Self { path: path.clone() };
                    f.write_all(format!("{}\n", std::process::id()).as_bytes())
                        .and_then(|()| f.sync_all())
                        .map_err(io)?;
                    return Ok(held);
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let text = std::fs::read_to_string(&path).unwrap_or_default();
                    match text.trim().parse::<u32>() {
                        Ok(pid) if process_alive(pid) => {
                            return Err(ReproduceError::Locked {
                                path: dir.to_path_buf(),
                                pid,
                            })
                        }
                        // A lock being written has no pid yet: the other
                        // run is alive.
                        Err(_) if text.is_empty() => {
                            return Err(ReproduceError::Locked {
                                path: dir.to_path_buf(),
                                pid: 0,
                            })
                        }
                        _ => {
                            let _ = std::fs::remove_file(&path);
                        }
                    }
                }
                Err(e) => return Err(io(e)),
            }
        }
        Err(ReproduceError::Locked {
            path: dir.to_path_buf(),
            pid: 0,
        })
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        // Only our own lock: a stale-lock takeover by another run must
        // not lose its lock to us.
        let ours = std::fs::read_to_string(&self.path)
            .ok()
            .and_then(|t| t.trim().parse::<u32>().ok())
            == Some(std::process::id());
        if ours {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// A reproduction could not be completed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReproduceError {
    /// The output directory holds files that carbody did not write.
    #[error("`{}` is not empty and was not written by carbody; use --force to write into it", path.display())]
    NotOurs {
        /// The directory.
        path: PathBuf,
    },
    /// Another run writes into the same directory.
    #[error(
        "`{}` is being written by another `carbody reproduce` (process {pid}); wait for it \
         to finish, or remove `{}` if that process is gone",
        path.display(),
        path.join(LOCK).display()
    )]
    Locked {
        /// The directory.
        path: PathBuf,
        /// The process that holds the lock.
        pid: u32,
    },
    /// A file could not be written or read.
    #[error("cannot write `{}`: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A figure could not be drawn.
    #[error(transparent)]
    Figure(#[from] FigureError),
    /// An analysis failed.
    #[error("{section}: {reason}")]
    Analysis {
        /// The section that failed.
        section: &'static str,
        /// What failed.
        reason: String,
    },
}

impl ReproduceError {
    /// An analysis error of a section.
    pub fn analysis(section: &'static str, reason: impl std::fmt::Display) -> Self {
        Self::Analysis {
            section,
            reason: reason.to_string(),
        }
    }
}

/// Whether a computed value reproduces the paper's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Within the stated tolerance.
    Reproduced,
    /// Outside it; the claim's `reason` says why.
    Differs,
    /// Qualitative claims that hold only in part.
    Partly,
}

/// One headline claim of the paper beside the computed value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Claim {
    /// Stable identifier, e.g. `threshold_3_1_mm`.
    pub id: String,
    /// The paper's statement, short.
    pub claim: String,
    /// The paper's value, as printed.
    pub paper: String,
    /// The computed value.
    pub computed: String,
    /// How they compare.
    pub status: Status,
    /// The tolerance or criterion of the comparison.
    pub criterion: String,
    /// Why they differ, or how the value was obtained.
    pub reason: String,
    /// The preset (parameter set) used.
    pub preset: String,
}

/// A table of a section's results for the report (comparisons between
/// methods, a study's rows).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Table {
    /// Heading above the table.
    pub title: String,
    /// Column headings.
    pub columns: Vec<String>,
    /// The rows, one cell per column.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// An empty table with a title and its column headings.
    pub fn new(title: impl Into<String>, columns: &[&str]) -> Self {
        Self {
            title: title.into(),
            columns: columns.iter().map(|c| (*c).to_owned()).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a row.
    pub fn row(&mut self, cells: Vec<String>) {
        self.rows.push(cells);
    }

    /// The table in Markdown, a heading of level 3 above it.
    pub fn markdown(&self) -> String {
        let mut md = format!("\n### {}\n\n|", cell(&self.title));
        for c in &self.columns {
            md.push_str(&format!(" {} |", cell(c)));
        }
        md.push_str("\n|");
        md.push_str(&"---|".repeat(self.columns.len()));
        md.push('\n');
        for r in &self.rows {
            md.push('|');
            for c in r {
                md.push_str(&format!(" {} |", cell(c)));
            }
            md.push('\n');
        }
        md
    }
}

/// What one section produced.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SectionReport {
    /// Section name.
    pub name: String,
    /// Files written, relative to the output directory.
    pub files: Vec<PathBuf>,
    /// Claims checked.
    pub claims: Vec<Claim>,
    /// Further remarks for the report.
    pub notes: Vec<String>,
    /// Tables of results for the report (after the notes).
    pub tables: Vec<Table>,
    /// Wall time (s).
    pub seconds: f64,
}

impl SectionReport {
    /// An empty report of section `name`.
    pub fn new(name: &str) -> Self {
        Self {
            name: name.to_owned(),
            files: Vec::new(),
            claims: Vec::new(),
            notes: Vec::new(),
            tables: Vec::new(),
            seconds: 0.0,
        }
    }
}

/// The whole reproduction.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// carbody version.
    pub version: String,
    /// Whether CI-sized grids were used.
    pub quick: bool,
    /// Every section in order.
    pub sections: Vec<SectionReport>,
}

/// Settings shared by the sections.
#[derive(Debug)]
pub struct Context {
    /// Output directory.
    pub out: PathBuf,
    /// CI-sized grids and shorter runs.
    pub quick: bool,
    /// Show progress on stderr.
    pub progress: bool,
}

impl Context {
    /// Writes `bytes` to `name` in the output directory and records it.
    ///
    /// # Errors
    /// [`ReproduceError::Io`].
    pub fn write(
        &self,
        report: &mut SectionReport,
        name: &str,
        bytes: &[u8],
    ) -> Result<(), ReproduceError> {
        let path = self.out.join(name);
        write_atomic(&path, bytes).map_err(|source| ReproduceError::Io {
            path: path.clone(),
            source,
        })?;
        report.files.push(PathBuf::from(name));
        Ok(())
    }

    /// Writes a figure `<stem>.svg` and `<stem>.png` and records them.
    ///
    /// # Errors
    /// [`ReproduceError::Figure`].
    pub fn figure<F: crate::figures::Figure>(
        &self,
        report: &mut SectionReport,
        stem: &str,
        figure: &F,
    ) -> Result<(), ReproduceError> {
        figure.write(&self.out.join(stem))?;
        report.files.push(PathBuf::from(format!("{stem}.svg")));
        report.files.push(PathBuf::from(format!("{stem}.png")));
        Ok(())
    }

    /// Prints a progress line on stderr when progress is on.
    pub fn say(&self, msg: &str) {
        if self.progress {
            eprintln!("{msg}");
        }
    }
}

/// A section of the reproduction.
pub type SectionFn = fn(&Context) -> Result<SectionReport, ReproduceError>;

/// The sections, in the order they run.
pub fn sections() -> Vec<(&'static str, SectionFn)> {
    vec![
        ("modes", modes::run as SectionFn),
        ("airspring", airspring::run as SectionFn),
        ("compare", compare::run as SectionFn),
        ("chart", chart::run as SectionFn),
        ("sway", sway::run as SectionFn),
        ("bump-stops", bump_stops::run as SectionFn),
    ]
}

/// Checks that `out` may be written: absent, empty, or carbody's.
///
/// # Errors
/// [`ReproduceError::NotOurs`] or [`ReproduceError::Io`].
pub fn prepare_dir(out: &Path, force: bool) -> Result<(), ReproduceError> {
    let io = |source| ReproduceError::Io {
        path: out.to_path_buf(),
        source,
    };
    if out.exists() {
        // A lock alone (a run that is starting or was killed) is not a
        // foreign file.
        let mut entries = std::fs::read_dir(out)
            .map_err(io)?
            .filter(|e| e.as_ref().map_or(true, |e| e.file_name() != LOCK));
        let empty = entries.next().is_none();
        if !empty && !out.join(MARKER).exists() && !force {
            return Err(ReproduceError::NotOurs {
                path: out.to_path_buf(),
            });
        }
    }
    std::fs::create_dir_all(out).map_err(io)?;
    write_atomic(
        &out.join(MARKER),
        b"This directory is written by `carbody reproduce`; its files are replaced on each run.\n",
    )
    .map_err(io)
}

/// Runs every section (or those named in `only`) and writes
/// `summary.json` and `report.md`.
///
/// # Errors
/// The first section's error, or an I/O error.
pub fn run(ctx: &Context, force: bool, only: &[String]) -> Result<Summary, ReproduceError> {
    // The lock first: a second run must not see the first one's marker
    // half written and take the directory for a foreign one.
    std::fs::create_dir_all(&ctx.out).map_err(|source| ReproduceError::Io {
        path: ctx.out.clone(),
        source,
    })?;
    let _lock = DirLock::acquire(&ctx.out)?;
    prepare_dir(&ctx.out, force)?;
    let mut summary = Summary {
        version: env!("CARGO_PKG_VERSION").to_owned(),
        quick: ctx.quick,
        sections: Vec::new(),
    };
    for (name, f) in sections() {
        if !only.is_empty() && !only.iter().any(|o| o == name) {
            continue;
        }
        ctx.say(&format!("[reproduce] {name} ..."));
        let start = Instant::now();
        let mut report = f(ctx)?;
        report.seconds = start.elapsed().as_secs_f64();
        ctx.say(&format!(
            "[reproduce] {name}: {} files, {} claims, {:.1} s",
            report.files.len(),
            report.claims.len(),
            report.seconds
        ));
        summary.sections.push(report);
    }
    let json = serde_json::to_string_pretty(&summary)
        .map_err(|e| ReproduceError::analysis("summary", e))?;
    let path = ctx.out.join("summary.json");
    write_atomic(&path, json.as_bytes()).map_err(|source| ReproduceError::Io { path, source })?;
    let path = ctx.out.join("report.md");
    write_atomic(&path, report_markdown(&summary).as_bytes())
        .map_err(|source| ReproduceError::Io { path, source })?;
    Ok(summary)
}

fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// The report: one table of claims, then each section's files and notes.
pub fn report_markdown(summary: &Summary) -> String {
    let mut md = String::new();
    md.push_str("# carbody: reproduction of Jia & Dai (2026)\n\n");
    md.push_str(&format!(
        "carbody {}{}. Every number below is computed by this run; `summary.json` holds the same table.\n\n",
        summary.version,
        if summary.quick { ", quick (CI-sized grids)" } else { "" }
    ));
    md.push_str("## Claims\n\n| claim | paper | computed | status | preset | criterion | reason |\n|---|---|---|---|---|---|---|\n");
    for s in &summary.sections {
        for c in &s.claims {
            let status = match c.status {
                Status::Reproduced => "reproduced",
                Status::Differs => "differs",
                Status::Partly => "partly",
            };
            md.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} |\n",
                cell(&c.claim),
                cell(&c.paper),
                cell(&c.computed),
                status,
                cell(&c.preset),
                cell(&c.criterion),
                cell(&c.reason)
            ));
        }
    }
    for s in &summary.sections {
        md.push_str(&format!("\n## {} ({:.1} s)\n\n", s.name, s.seconds));
        for n in &s.notes {
            md.push_str(&format!("- {n}\n"));
        }
        for t in &s.tables {
            md.push_str(&t.markdown());
        }
        if !s.files.is_empty() {
            md.push_str("\nFiles:\n\n");
            for f in &s.files {
                let f = f.display().to_string();
                if f.ends_with(".png") {
                    md.push_str(&format!("- ![{f}]({f})\n"));
                } else {
                    md.push_str(&format!("- [{f}]({f})\n"));
                }
            }
        }
    }
    md
}

pub use crate::format::sig;
