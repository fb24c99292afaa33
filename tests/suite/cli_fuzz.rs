//! A property test of the `carbody` command line: argument vectors for
//! every subcommand, built from a cheap valid command with some of its
//! values replaced by hostile ones (NaN, infinities, negative, zero, huge,
//! empty, non-ASCII, malformed ranges, malformed or mistyped TOML files,
//! directories where files are expected and files where directories are),
//! flags dropped, known flags added with hostile values and unknown flags
//! added. Each vector runs through `App::carbody().run_from`, the entry
//! point of the binary, in process: it must not panic, must end within a
//! time budget, must exit with 0, 1 or 2, and after a failure no file may
//! stand anywhere in the case's directory that was not there before.
//! A smaller sample runs through the built binary, whose stderr must hold
//! an error message whenever the exit code is not 0 and which must never
//! end by a signal (an abort).
//!
//! The cases are drawn from a fixed seed, so a run is reproducible;
//! `CLI_FUZZ_SEED=N` draws another sample, `CLI_FUZZ_CASES=N` changes its
//! size.
//!
//! The helpers live in this file, but for the checks of the number
//! forms, shared with `shortest_outputs` through `cli_support`.

use std::collections::BTreeSet;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestRunner};

use crate::cli_support::{assert_shortest, assert_shortest_json};

/// The longest an in-process case may take before the test fails: every
/// base command below runs in well under a second, so a case that takes
/// this long is a request the command line should have refused (an
/// unbounded count) or a loop that does not end.
const CASE_BUDGET: Duration = Duration::from_secs(20);

/// One subcommand: its words, a cheap valid command as (flag, value)
/// pairs (`None` for a switch), whether each base flag may be dropped
/// without making the run expensive, and the other flags it knows.
struct Sub {
    words: &'static [&'static str],
    base: &'static [(&'static str, Option<&'static str>, bool)],
    extra: &'static [&'static str],
    positional: &'static [&'static str],
}

/// Placeholders in values: `{out}` the case's (not yet existing) output
/// directory, `{dir}` an existing empty directory, `{file}` an existing
/// text file, `{missing}` a path that does not exist, `{toml_*}` the
/// parameter files written by [`fixtures`], `{shards}` a directory with
/// a malformed chart shard, `{ensemble}` a malformed ensemble shard.
const SUBS: &[Sub] = &[
    Sub {
        words: &["simulate"],
        base: &[
            ("--amplitude-m", Some("0.004"), true),
            ("--frequency-hz", Some("1"), true),
            ("--duration-s", Some("0.1"), true),
            ("--dt-s", Some("0.01"), true),
            ("--output", Some("{out}/s.csv"), true),
        ],
        extra: &[
            "--model",
            "--preset",
            "--params",
            "--set",
            "--input",
            "--speed-kmh",
            "--wavelength-m",
            "--in-phase",
            "--track-profile",
            "--integrator",
            "--rtol",
            "--atol",
            "--max-steps",
            "--init",
            "--every",
        ],
        positional: &[],
    },
    Sub {
        words: &["simulate"],
        base: &[
            ("--model", Some("ten-dof"), false),
            ("--speed-kmh", Some("250"), true),
            ("--wavelength-m", Some("28"), true),
            ("--amplitude-m", Some("0.004"), true),
            ("--duration-s", Some("0.1"), true),
            ("--dt-s", Some("0.01"), true),
            ("--output", Some("{out}/s.csv"), true),
        ],
        extra: &[
            "--preset",
            "--set",
            "--frequency-hz",
            "--in-phase",
            "--track-profile",
            "--integrator",
            "--every",
            "--init",
        ],
        positional: &[],
    },
    Sub {
        words: &["params"],
        base: &[("--format", Some("json"), true)],
        extra: &["--model", "--preset", "--params", "--set"],
        positional: &[],
    },
    Sub {
        words: &["modes"],
        base: &[
            ("--model", Some("ten-dof"), true),
            ("--format", Some("json"), true),
        ],
        extra: &["--preset", "--params", "--set"],
        positional: &[],
    },
    Sub {
        words: &["response"],
        base: &[
            ("--frequency-hz", Some("0.5:2:3"), true),
            ("--output", Some("{out}/r.csv"), true),
        ],
        extra: &["--model", "--preset", "--params", "--set", "--format"],
        positional: &[],
    },
    Sub {
        words: &["threshold"],
        base: &[
            ("--frequency-hz", Some("1"), true),
            ("--method", Some("floquet"), false),
            ("--amplitude-min-m", Some("0"), true),
            ("--amplitude-max-m", Some("0.01"), true),
            ("--steps-per-period", Some("32"), false),
            ("--scan-points", Some("3"), false),
            ("--relative-tolerance", Some("0.1"), false),
            ("--format", Some("json"), true),
        ],
        extra: &[
            "--model",
            "--preset",
            "--params",
            "--set",
            "--input",
            "--initial-roll-rad",
            "--retry-refinements",
            "--sway",
            "--projection",
            "--detuning",
        ],
        positional: &[],
    },
    Sub {
        words: &["threshold"],
        base: &[
            ("--frequency-hz", Some("1"), true),
            ("--method", Some("mms"), false),
            ("--format", Some("json"), true),
        ],
        extra: &[
            "--model",
            "--preset",
            "--set",
            "--sway",
            "--projection",
            "--detuning",
            "--speed-kmh",
            "--wavelength-m",
        ],
        positional: &[],
    },
    Sub {
        words: &["threshold"],
        base: &[
            ("--frequency-hz", Some("1"), true),
            ("--method", Some("numerical"), false),
            ("--amplitude-min-m", Some("0"), true),
            ("--amplitude-max-m", Some("0.01"), true),
            ("--dt-s", Some("0.01"), false),
            ("--duration-s", Some("7"), false),
            ("--fit-from-s", Some("1"), false),
            ("--refine-rounds", Some("1"), false),
            ("--refine-points", Some("2"), false),
            ("--format", Some("json"), true),
        ],
        extra: &["--model", "--initial-roll-rad", "--set"],
        positional: &[],
    },
    Sub {
        words: &["chart"],
        base: &[
            ("--frequency-hz", Some("0.9:1.1:2"), true),
            ("--amplitude-m", Some("0:0.01:2"), true),
            ("--steps-per-period", Some("32"), false),
            ("--output", Some("{out}/chart"), true),
        ],
        extra: &[
            "--model",
            "--preset",
            "--set",
            "--params",
            "--input",
            "--shard",
            "--initial-roll-rad",
            "--retry-transient-periods",
            "--threads",
        ],
        positional: &[],
    },
    Sub {
        words: &["chart"],
        base: &[
            ("--model", Some("ten-dof"), false),
            ("--speed-kmh", Some("200:250:2"), true),
            ("--wavelength-m", Some("28:30:2"), true),
            ("--amplitude-m", Some("0.004"), true),
            ("--steps-per-period", Some("32"), false),
            ("--shard", Some("1/2"), true),
            ("--output", Some("{out}/chart"), true),
        ],
        extra: &["--frequency-hz", "--threads"],
        positional: &[],
    },
    Sub {
        words: &["merge"],
        base: &[("--output", Some("{out}/merged"), true)],
        extra: &[],
        positional: &["{shards}", "{dir}", "{file}", "{missing}", "é"],
    },
    Sub {
        words: &["resonances"],
        base: &[("--format", Some("json"), true)],
        extra: &[
            "--model",
            "--preset",
            "--params",
            "--set",
            "--frequency-hz",
            "--ratio-tolerance",
            "--frequency-tolerance",
        ],
        positional: &[],
    },
    Sub {
        words: &["sweep"],
        base: &[
            ("--over", Some("amplitude"), true),
            ("--from", Some("0.001"), true),
            ("--to", Some("0.002"), true),
            ("--steps", Some("2"), true),
            ("--frequency-hz", Some("1"), true),
            ("--dt-s", Some("0.01"), false),
            ("--max-time-s", Some("1"), false),
            ("--min-time-s", Some("0.5"), false),
            ("--output", Some("{out}/sweep"), true),
        ],
        extra: &[
            "--model",
            "--preset",
            "--set",
            "--direction",
            "--amplitude-m",
            "--rel-tol",
            "--initial-roll-rad",
            "--sway",
            "--projection",
            "--detuning",
            "--threads",
        ],
        positional: &[],
    },
    Sub {
        words: &["study"],
        base: &[
            ("--vary", Some("h=0.5:0.6:2"), true),
            ("--method", Some("mms"), false),
            ("--frequency-hz", Some("1"), true),
            ("--output", Some("{out}/study"), true),
        ],
        extra: &[
            "--model",
            "--preset",
            "--set",
            "--params",
            "--at-resonance",
            "--hold-kz",
            "--sway",
            "--projection",
            "--detuning",
            "--format",
            "--threads",
        ],
        positional: &[],
    },
    Sub {
        words: &["study"],
        base: &[
            ("--vary", Some("h=0.5:0.6:2"), true),
            ("--method", Some("floquet"), false),
            ("--frequency-hz", Some("1"), true),
            ("--amplitude-min-m", Some("0"), true),
            ("--amplitude-max-m", Some("0.01"), true),
            ("--steps-per-period", Some("32"), false),
            ("--scan-points", Some("3"), false),
            ("--relative-tolerance", Some("0.1"), false),
            ("--output", Some("{out}/study"), true),
        ],
        extra: &["--model", "--format", "--initial-roll-rad"],
        positional: &[],
    },
    Sub {
        words: &["tune"],
        base: &[
            ("--param", Some("k_z"), true),
            ("--ratio", Some("0.5"), true),
            ("--mode", Some("1"), true),
            ("--mode", Some("2"), true),
            ("--format", Some("json"), true),
        ],
        extra: &["--model", "--preset", "--params", "--set", "--range-factor"],
        positional: &[],
    },
    Sub {
        words: &["continue"],
        base: &[
            ("--param", Some("frequency"), true),
            ("--from", Some("0.9"), true),
            ("--to", Some("1.0"), true),
            ("--amplitude", Some("0.001"), true),
            ("--max-points", Some("3"), false),
            ("--output", Some("{out}/cont"), true),
            ("--format", Some("json"), true),
        ],
        extra: &[
            "--model",
            "--preset",
            "--set",
            "--params",
            "--input",
            "--frequency-hz",
            "--segments",
            "--switch-at-pd",
            "--two-param",
            "--two-param-from",
            "--two-param-to",
        ],
        positional: &[],
    },
    // The other built-in models, through the subcommands that run them:
    // the 10-DOF's own threshold and the generic runners of the 3-DOF on
    // thermodynamic air springs.
    Sub {
        words: &["threshold"],
        base: &[
            ("--model", Some("ten-dof"), false),
            ("--speed-kmh", Some("250"), true),
            ("--wavelength-m", Some("28"), true),
            ("--method", Some("floquet"), false),
            ("--amplitude-max-m", Some("0.01"), true),
            ("--steps-per-period", Some("32"), false),
            ("--scan-points", Some("3"), false),
            ("--relative-tolerance", Some("0.1"), false),
            ("--format", Some("json"), true),
        ],
        extra: &[
            "--preset",
            "--set",
            "--params",
            "--frequency-hz",
            "--in-phase",
            "--amplitude-min-m",
            "--method",
        ],
        positional: &[],
    },
    Sub {
        words: &["threshold"],
        base: &[
            ("--model", Some("three-dof-air"), false),
            ("--frequency-hz", Some("1"), true),
            ("--method", Some("floquet"), false),
            ("--amplitude-max-m", Some("0.01"), true),
            ("--steps-per-period", Some("32"), false),
            ("--scan-points", Some("3"), false),
            ("--relative-tolerance", Some("0.1"), false),
            ("--format", Some("json"), true),
        ],
        extra: &["--preset", "--set", "--params", "--input", "--method"],
        positional: &[],
    },
    Sub {
        words: &["chart"],
        base: &[
            ("--model", Some("three-dof-air"), false),
            ("--frequency-hz", Some("0.9:1.1:2"), true),
            ("--amplitude-m", Some("0:0.01:2"), true),
            ("--steps-per-period", Some("32"), false),
            ("--output", Some("{out}/chart"), true),
        ],
        extra: &["--preset", "--set", "--input", "--shard", "--threads"],
        positional: &[],
    },
    Sub {
        words: &["sweep"],
        base: &[
            ("--model", Some("three-dof-air"), false),
            ("--over", Some("amplitude"), true),
            ("--from", Some("0.001"), true),
            ("--to", Some("0.002"), true),
            ("--steps", Some("2"), true),
            ("--frequency-hz", Some("1"), true),
            ("--dt-s", Some("0.01"), false),
            ("--max-time-s", Some("1"), false),
            ("--min-time-s", Some("0.5"), false),
            ("--output", Some("{out}/sweep"), true),
        ],
        extra: &[
            "--preset",
            "--set",
            "--params",
            "--input",
            "--direction",
            "--amplitude",
            "--initial-roll-rad",
            "--threads",
        ],
        positional: &[],
    },
    Sub {
        words: &["study"],
        base: &[
            ("--model", Some("three-dof-air"), false),
            ("--vary", Some("h=0.5:0.6:2"), true),
            ("--method", Some("floquet"), false),
            ("--frequency-hz", Some("1"), true),
            ("--amplitude-max-m", Some("0.01"), true),
            ("--steps-per-period", Some("32"), false),
            ("--scan-points", Some("3"), false),
            ("--relative-tolerance", Some("0.1"), false),
            ("--output", Some("{out}/study"), true),
        ],
        extra: &["--set", "--input", "--at-resonance", "--format", "--method"],
        positional: &[],
    },
    Sub {
        words: &["tune"],
        base: &[
            ("--model", Some("ten-dof"), false),
            ("--param", Some("k_z"), true),
            ("--ratio", Some("0.5"), true),
            ("--mode", Some("1"), true),
            ("--mode", Some("2"), true),
            ("--format", Some("json"), true),
        ],
        extra: &["--preset", "--set", "--params", "--range-factor"],
        positional: &[],
    },
    Sub {
        words: &["tune"],
        base: &[
            ("--model", Some("three-dof-air"), false),
            ("--param", Some("k_arb"), true),
            ("--ratio", Some("0.5"), true),
            ("--mode", Some("1"), true),
            ("--mode", Some("2"), true),
            ("--format", Some("json"), true),
        ],
        extra: &["--preset", "--set", "--range-factor"],
        positional: &[],
    },
    Sub {
        words: &["continue"],
        base: &[
            ("--model", Some("ten-dof"), false),
            ("--preset", Some("tuned"), false),
            ("--param", Some("frequency"), true),
            ("--from", Some("0.9"), true),
            ("--to", Some("1.0"), true),
            ("--amplitude", Some("0.001"), true),
            ("--max-points", Some("2"), false),
            ("--output", Some("{out}/cont"), true),
            ("--format", Some("json"), true),
        ],
        extra: &[
            "--set",
            "--input",
            "--frequency-hz",
            "--segments",
            "--switch-at-pd",
        ],
        positional: &[],
    },
    Sub {
        words: &["continue"],
        base: &[
            ("--model", Some("three-dof-air"), false),
            ("--param", Some("frequency"), true),
            ("--from", Some("0.9"), true),
            ("--to", Some("1.0"), true),
            ("--amplitude", Some("0.001"), true),
            ("--max-points", Some("2"), false),
            ("--output", Some("{out}/cont"), true),
            ("--format", Some("json"), true),
        ],
        extra: &["--set", "--input", "--segments", "--two-param"],
        positional: &[],
    },
    Sub {
        // The shards of an ensemble: CSV files rather than directories.
        words: &["merge"],
        base: &[("--output", Some("{out}/merged"), true)],
        extra: &[],
        positional: &[
            "{ensemble}",
            "{ensemble}",
            "{shards}",
            "{file}",
            "{missing}",
        ],
    },
    Sub {
        words: &["compare"],
        base: &[
            ("--speed-kmh", Some("250"), true),
            ("--wavelength-m", Some("28"), true),
            ("--amplitude-m", Some("0.004"), true),
            ("--duration-s", Some("1"), true),
            ("--dt-s", Some("0.01"), true),
            ("--periods", Some("1"), true),
            ("--format", Some("json"), true),
            ("--output", Some("{out}/cmp"), true),
        ],
        extra: &[
            "--frequency-hz",
            "--preset",
            "--three-dof-set",
            "--ten-dof-set",
            "--bogie-input",
            "--in-phase",
            "--every",
        ],
        positional: &[],
    },
    Sub {
        words: &["airspring", "stiffness"],
        base: &[
            ("--frequency-hz", Some("1"), true),
            ("--amplitude-m", Some("0.01"), true),
            ("--max-periods", Some("3"), false),
            ("--samples-per-period", Some("8"), false),
            ("--tolerance", Some("0.1"), false),
            ("--output", Some("{out}/k.json"), true),
        ],
        extra: &["--params", "--set", "--gas", "--log", "--format"],
        positional: &[],
    },
    Sub {
        words: &["airspring", "fit"],
        base: &[
            ("--amplitude-m", Some("0.01:0.02:3"), true),
            ("--max-periods", Some("3"), false),
            ("--samples-per-period", Some("8"), false),
            ("--tolerance", Some("0.1"), false),
            ("--output", Some("{out}/fit.json"), true),
        ],
        extra: &[
            "--frequency-hz",
            "--params",
            "--set",
            "--gas",
            "--log",
            "--format",
        ],
        positional: &[],
    },
    Sub {
        // Only requests refused before any work: a full run takes minutes.
        words: &["reproduce"],
        base: &[
            ("--out", Some("{out}/rep"), true),
            ("--quick", None, true),
            ("--only", Some("nothing"), false),
        ],
        extra: &["--only"],
        positional: &[],
    },
];

/// Hostile values, tried on every flag.
const WEIRD: &[&str] = &[
    "NaN",
    "nan",
    "inf",
    "-inf",
    "-1",
    "-0",
    "0",
    "1",
    "1e308",
    "1e-300",
    "-1e-300",
    "99999999999",
    "18446744073709551616",
    "",
    " ",
    "é",
    "日本",
    "0x10",
    "1,5",
    "1:2",
    "0:1:0",
    "1:1:3",
    "0:1:-2",
    "0:1:2.5",
    "a:b:c",
    "0:0.01:100000000000",
    "0:1e308:3",
    "-1e308:1e308:3",
    "NaN:1:3",
    "1/0",
    "0/0",
    "3/2",
    "1/99999999999",
    "k_z=NaN",
    "k_z=1e400",
    "k_z=-1",
    "k_z=0",
    "h=0:0:0",
    "nope=1",
    "=",
    "theta_c=1e308",
    "{dir}",
    "{file}",
    "{missing}",
    "{toml_bad}",
    "{toml_string}",
    "{toml_nan}",
    "{toml_unknown}",
    "{toml_empty}",
    "{toml_binary}",
    "{shards}",
    "{ensemble}",
    "three-dof",
    "ten-dof",
    "three-dof-air",
    "frequency",
    "amplitude",
];

/// The hostile numbers, drawn more often than the rest of [`WEIRD`]:
/// most flags take a number, and a count or duration at its extremes is
/// where a command line runs out of memory or time.
const NUMBERS: &[&str] = &[
    "NaN",
    "inf",
    "-inf",
    "-1",
    "0",
    "1e308",
    "1e-300",
    "99999999999",
    "100000000",
    "",
];

/// A hostile value: an index into [`NUMBERS`] followed by [`WEIRD`].
fn weird() -> impl Strategy<Value = usize> {
    prop_oneof![
        1 => 0..NUMBERS.len(),
        1 => NUMBERS.len()..NUMBERS.len() + WEIRD.len(),
    ]
}

/// The hostile value of index `j` (see [`weird`]).
fn value(j: usize) -> &'static str {
    NUMBERS
        .get(j)
        .copied()
        .unwrap_or_else(|| WEIRD[j - NUMBERS.len()])
}

/// Unknown flags.
const UNKNOWN: &[&str] = &["--nope", "--frequency", "-x", "--", "--é", "--output="];

/// One change of the base command.
#[derive(Debug, Clone)]
enum Edit {
    /// Replace the value of base flag `i % len` by `value(j)`.
    Replace(usize, usize),
    /// Drop base flag `i % len` if it may be dropped.
    Drop(usize),
    /// Add `extra[i % len]` with `value(j)` (a switch without it).
    Add(usize, usize),
    /// Add `UNKNOWN[i]` with `value(j)`.
    Unknown(usize, usize),
    /// Add the positional `positional[i % len]`, or `value(j)` where the
    /// subcommand has none.
    Positional(usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        6 => (0..32usize, weird()).prop_map(|(i, j)| Edit::Replace(i, j)),
        1 => (0..32usize).prop_map(Edit::Drop),
        3 => (0..32usize, weird()).prop_map(|(i, j)| Edit::Add(i, j)),
        1 => (0..UNKNOWN.len(), weird()).prop_map(|(i, j)| Edit::Unknown(i, j)),
        1 => (0..32usize, weird()).prop_map(|(i, j)| Edit::Positional(i, j)),
    ]
}

/// A case: a subcommand and the edits of its base command.
fn case() -> impl Strategy<Value = (usize, Vec<Edit>)> {
    (0..SUBS.len(), proptest::collection::vec(edit(), 0..4))
}

/// Switches (flags without a value) among the extra flags.
const SWITCHES: &[&str] = &[
    "--in-phase",
    "--at-resonance",
    "--hold-kz",
    "--switch-at-pd",
    "--log",
    "--quick",
    "--force",
];

/// The argument vector of a case (program name first), placeholders
/// still unresolved.
fn argv_of(sub: &Sub, edits: &[Edit]) -> Vec<String> {
    let mut pairs: Vec<(String, Option<String>)> = sub
        .base
        .iter()
        .map(|(f, v, _)| ((*f).to_owned(), v.map(str::to_owned)))
        .collect();
    let mut tail = Vec::new();
    for e in edits {
        match *e {
            Edit::Replace(i, j) => {
                let k = i % sub.base.len();
                if pairs[k].1.is_some() {
                    pairs[k].1 = Some(value(j).to_owned());
                }
            }
            Edit::Drop(i) => {
                let k = i % sub.base.len();
                if sub.base[k].2 {
                    pairs[k].0.clear();
                }
            }
            Edit::Add(i, j) => {
                if !sub.extra.is_empty() {
                    let f = sub.extra[i % sub.extra.len()];
                    let v = (!SWITCHES.contains(&f)).then(|| value(j).to_owned());
                    pairs.push((f.to_owned(), v));
                }
            }
            Edit::Unknown(i, j) => pairs.push((UNKNOWN[i].to_owned(), Some(value(j).to_owned()))),
            Edit::Positional(i, j) => tail.push(if sub.positional.is_empty() {
                value(j).to_owned()
            } else {
                sub.positional[i % sub.positional.len()].to_owned()
            }),
        }
    }
    let mut argv = vec!["carbody".to_owned()];
    argv.extend(sub.words.iter().map(|w| (*w).to_owned()));
    for (f, v) in pairs {
        if f.is_empty() {
            continue;
        }
        argv.push(f);
        argv.extend(v);
    }
    if sub.words == ["merge"] && tail.is_empty() {
        tail.push(
            sub.positional
                .first()
                .copied()
                .unwrap_or("{shards}")
                .to_owned(),
        );
    }
    argv.extend(tail);
    argv
}

/// Writes the input files of a case under `root/in`.
fn fixtures(root: &Path) -> PathBuf {
    let dir = root.join("in");
    let w = |name: &str, bytes: &[u8]| std::fs::write(dir.join(name), bytes).expect("fixture");
    std::fs::create_dir_all(dir.join("empty_dir")).expect("fixture dir");
    std::fs::create_dir_all(dir.join("shards")).expect("fixture dir");
    w("text.txt", b"not a directory\n");
    w("bad.toml", b"k_z = [1, 2\n");
    w("string.toml", b"k_z = \"stiff\"\n");
    w("nan.toml", b"k_z = nan\nh = inf\n");
    w("unknown.toml", b"no_such_parameter = 1.0\n");
    w("empty.toml", b"");
    w("binary.toml", &[0xff, 0xfe, 0x00, 0x80, b'=', b'\n']);
    // An ensemble shard whose rows and metadata do not fit together.
    std::fs::write(
        dir.join("ens.shard.csv"),
        b"frequency_hz,amplitude_m,z_c_max_abs,z_c_rms\n1,0.004,NaN,\n2,x\n",
    )
    .expect("fixture");
    std::fs::write(dir.join("ens.shard.json"), b"{\"model\": 1}").expect("fixture");
    std::fs::write(
        dir.join("shards/chart.shard-1-of-2.csv"),
        b"frequency_hz,amplitude_m\n1,NaN,7\n\xff\n",
    )
    .expect("fixture");
    dir
}

/// Resolves the placeholders of an argument.
fn resolve(arg: &str, input: &Path, out: &Path) -> String {
    let p = |name: &str| input.join(name).display().to_string();
    arg.replace("{out}", &out.display().to_string())
        .replace("{dir}", &p("empty_dir"))
        .replace("{file}", &p("text.txt"))
        .replace("{missing}", &p("does/not/exist.toml"))
        .replace("{toml_bad}", &p("bad.toml"))
        .replace("{toml_string}", &p("string.toml"))
        .replace("{toml_nan}", &p("nan.toml"))
        .replace("{toml_unknown}", &p("unknown.toml"))
        .replace("{toml_empty}", &p("empty.toml"))
        .replace("{toml_binary}", &p("binary.toml"))
        .replace("{shards}", &p("shards"))
        .replace("{ensemble}", &p("ens.shard.csv"))
}

/// Every regular file under `dir`, with its length.
fn files(dir: &Path) -> BTreeSet<(PathBuf, u64)> {
    let mut out = BTreeSet::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let path = e.path();
            match e.file_type() {
                Ok(t) if t.is_dir() => stack.push(path),
                Ok(_) => {
                    let len = e.metadata().map(|m| m.len()).unwrap_or(0);
                    out.insert((path, len));
                }
                Err(_) => {}
            }
        }
    }
    out
}

/// The flags whose value is a path.
const PATH_FLAGS: &[&str] = &["--output", "--out", "--params", "--track-profile"];

/// A case's directory and resolved argument vector.
fn prepare(sub: usize, edits: &[Edit]) -> (tempfile::TempDir, Vec<String>) {
    let root = tempfile::tempdir().expect("tempdir");
    let input = fixtures(root.path());
    let out = root.path().join("out");
    let mut argv: Vec<String> = argv_of(&SUBS[sub], edits)
        .iter()
        .map(|a| resolve(a, &input, &out))
        .collect();
    // A hostile value in a path flag is taken inside the case's
    // directory: the cases run in process, in the test's working
    // directory, which must never receive a file.
    for i in 1..argv.len() {
        if PATH_FLAGS.contains(&argv[i - 1].as_str()) && !Path::new(&argv[i]).is_absolute() {
            argv[i] = root.path().join(&argv[i]).display().to_string();
        }
    }
    (root, argv)
}

/// Runs one argument vector in process, on a thread of its own so that
/// a case beyond [`CASE_BUDGET`] is reported instead of hanging the test.
fn run_in_process(argv: Vec<String>) -> Result<i32, String> {
    let (tx, rx) = mpsc::channel();
    let shown = format!("{argv:?}");
    // An abort ends the test process without a report: `CLI_FUZZ_VERBOSE`
    // (with `--nocapture`) names each case before it runs.
    if std::env::var_os("CLI_FUZZ_VERBOSE").is_some() {
        eprintln!("case: {shown}");
    }
    std::thread::spawn(move || {
        let r = catch_unwind(AssertUnwindSafe(|| {
            carbody::cli::App::carbody().run_from(argv)
        }));
        let _ = tx.send(r);
    });
    match rx.recv_timeout(CASE_BUDGET) {
        Ok(Ok(code)) => Ok(code),
        Ok(Err(_)) => Err(format!("panicked: {shown}")),
        Err(_) => Err(format!("still running after {CASE_BUDGET:?}: {shown}")),
    }
}

/// The checks of one case after its run.
fn check_outcome(
    code: i32,
    argv: &[String],
    before: &BTreeSet<(PathBuf, u64)>,
    root: &Path,
) -> Result<(), TestCaseError> {
    prop_assert!(matches!(code, 0..=2), "exit code {code} for {argv:?}");
    if code != 0 {
        let after = files(root);
        let new: Vec<_> = after.difference(before).collect();
        prop_assert!(
            new.is_empty(),
            "files written by a failed run (exit {code}) {argv:?}: {new:?}"
        );
    }
    Ok(())
}

fn runner(default_cases: u32) -> TestRunner {
    let seed = std::env::var("CLI_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0x00ca_7b0d_u64);
    let cases = std::env::var("CLI_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default_cases);
    TestRunner::new(Config {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        max_shrink_iters: 200,
        ..Config::default()
    })
}

#[test]
fn the_command_line_never_panics_and_leaves_nothing_after_a_failure() {
    let started = Instant::now();
    let entries = || -> BTreeSet<PathBuf> {
        std::fs::read_dir(".")
            .map(|d| d.flatten().map(|e| e.path()).collect())
            .unwrap_or_default()
    };
    let cwd_before = entries();
    let codes = std::cell::RefCell::new([0usize; 3]);
    runner(400)
        .run(&case(), |(sub, edits)| {
            let (root, argv) = prepare(sub, &edits);
            let before = files(root.path());
            let code = run_in_process(argv.clone()).map_err(TestCaseError::fail)?;
            check_outcome(code, &argv, &before, root.path())?;
            if let Some(n) = usize::try_from(code)
                .ok()
                .and_then(|c| codes.borrow_mut().get_mut(c).copied())
                .and_then(|n| n.checked_add(1))
            {
                codes.borrow_mut()[usize::try_from(code).unwrap_or(0)] = n;
            }
            Ok(())
        })
        .unwrap_or_else(|e| panic!("{e}"));
    // No case writes into the working directory.
    let added: Vec<PathBuf> = entries().difference(&cwd_before).cloned().collect();
    assert!(
        added.is_empty(),
        "files written into the working directory: {added:?}"
    );
    // Some cases must succeed and some be refused, or the sample tests
    // little: the base commands are valid and most edits are not.
    let codes = codes.into_inner();
    assert!(
        codes[0] > 0 && codes[2] > 0,
        "exit codes 0, 1, 2: {codes:?}"
    );
    eprintln!(
        "exit codes 0, 1, 2: {codes:?} in {:.1} s",
        started.elapsed().as_secs_f64()
    );
}

#[test]
fn the_binary_reports_every_failure_on_stderr_and_never_aborts() {
    runner(60)
        .run(&case(), |(sub, edits)| {
            let (root, argv) = prepare(sub, &edits);
            let before = files(root.path());
            let out = Command::new(env!("CARGO_BIN_EXE_carbody"))
                .args(&argv[1..])
                .current_dir(root.path())
                .output()
                .map_err(|e| TestCaseError::fail(format!("cannot run: {e}")))?;
            let Some(code) = out.status.code() else {
                return Err(TestCaseError::fail(format!(
                    "ended by a signal ({}): {argv:?}",
                    out.status
                )));
            };
            check_outcome(code, &argv, &before, root.path())?;
            let stderr = String::from_utf8_lossy(&out.stderr);
            if code != 0 {
                prop_assert!(
                    stderr.contains("error"),
                    "exit {code} without an error message on stderr: {argv:?}: {stderr:?}"
                );
            }
            Ok(())
        })
        .unwrap_or_else(|e| panic!("{e}"));
}

/// Known hostile requests of the issue, each refused quickly with exit 2
/// and its limit named; nothing written.
#[test]
fn the_examples_of_huge_requests_are_refused_before_any_work() {
    let root = tempfile::tempdir().expect("tempdir");
    let out = root.path().join("ch");
    let o = out.display().to_string();
    for args in [
        vec![
            "chart",
            "--frequency-hz",
            "0.9:1.1:3",
            "--amplitude-m",
            "0:0.01:100000000000",
            "--output",
            &o,
        ],
        vec![
            "chart",
            "--frequency-hz",
            "0.9:1.1:3",
            "--amplitude-m",
            "0:0.01:100000000",
            "--output",
            &o,
        ],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_carbody"))
            .args(&args)
            .output()
            .expect("runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains("limit"), "{args:?}: {stderr}");
    }
    assert!(files(root.path()).is_empty(), "nothing written");
}

/// A closed standard output (`carbody params | head -c 1`) is a failed
/// write, exit 1 with a message, never a panic.
#[test]
fn a_closed_stdout_is_a_failure_not_a_panic() {
    use std::process::Stdio;
    for args in [
        &["params", "--format", "json"][..],
        &["params", "--format", "toml"],
        &["modes", "--model", "ten-dof", "--format", "json"],
        &["resonances"],
        &["resonances", "--format", "json"],
        &["threshold", "--frequency-hz", "1", "--method", "mms"],
        &[
            "tune", "--param", "k_z", "--ratio", "0.5", "--mode", "1", "--mode", "2",
        ],
        &["response", "--frequency-hz", "0.5:2:50"],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_carbody"))
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawns");
        drop(child.stdout.take());
        let out = child.wait_with_output().expect("runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            matches!(out.status.code(), Some(0 | 1)) && !stderr.contains("panicked"),
            "{args:?}: {} {stderr}",
            out.status
        );
    }
}

#[test]
fn numbers_are_written_in_shortest_round_trip_form_and_read_back_bit_for_bit() {
    let bin = env!("CARGO_BIN_EXE_carbody");
    let run = |args: &[&str]| {
        let out = Command::new(bin).args(args).output().expect("runs");
        let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        (out.status.code(), stdout, stderr)
    };
    // Values given on the command line come back bit for bit, in the
    // forms of the issue.
    let tiny = 4.879400565618164e-143_f64;
    let (code, json, err) = run(&[
        "params",
        "--set",
        "c_y=1e-300",
        "--set",
        "k_arb=4.879400565618164e-143",
        "--format",
        "json",
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        json.contains("1e-300") && json.contains("4.879400565618164e-143"),
        "{json}"
    );
    let v: serde_json::Value = serde_json::from_str(&json).expect("json");
    assert_eq!(
        v["c_y"].as_f64().map(f64::to_bits),
        Some(1e-300_f64.to_bits())
    );
    assert_eq!(v["k_arb"].as_f64().map(f64::to_bits), Some(tiny.to_bits()));
    assert_shortest_json("params json", &json);
    let (code, toml, err) = run(&["params", "--set", "c_y=1e-300", "--format", "toml"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(toml.contains("c_y = 1e-300"), "{toml}");

    // A message names the value as given.
    let root = tempfile::tempdir().expect("tempdir");
    let p = |name: &str| root.path().join(name).display().to_string();
    let (code, _, err) = run(&[
        "simulate",
        "--amplitude-m",
        "0.004",
        "--frequency-hz",
        "1",
        "--duration-s",
        "1",
        "--dt-s",
        "-1e-300",
        "--output",
        &p("x.csv"),
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("-1e-300"), "{err}");
    assert_shortest("message", &err);

    // Files: a 10-DOF time history (lateral states of order 1e-143 and
    // below in the issue), modes, a chart, a continuation, a threshold.
    let sim = p("ten.csv");
    let (code, _, err) = run(&[
        "simulate",
        "--model",
        "ten-dof",
        "--speed-kmh",
        "250",
        "--wavelength-m",
        "28",
        "--amplitude-m",
        "0.004",
        "--duration-s",
        "2",
        "--dt-s",
        "0.001",
        "--every",
        "50",
        "--output",
        &sim,
    ]);
    assert_eq!(code, Some(0), "{err}");
    let csv = std::fs::read_to_string(&sim).expect("csv");
    assert_shortest("simulate csv", &csv);
    // The time column is `i dt` on the output grid: each row's time reads
    // back to the nearest f64 of its exact decimal.
    for (i, line) in csv.lines().skip(1).enumerate() {
        let t: f64 = line
            .split(',')
            .next()
            .and_then(|s| s.parse().ok())
            .expect("t");
        let want = format!("{}", (i * 50) as f64 / 1000.0)
            .parse::<f64>()
            .expect("t");
        assert!((t - want).abs() <= 1e-12, "row {i}: t = {t}, want {want}");
    }
    let (code, modes, err) = run(&["modes", "--model", "ten-dof", "--format", "json"]);
    assert_eq!(code, Some(0), "{err}");
    assert_shortest_json("modes json", &modes);
    let chart = p("chart");
    let (code, _, err) = run(&[
        "chart",
        "--frequency-hz",
        "0.9:1.1:3",
        "--amplitude-m",
        "0:0.01:2",
        "--steps-per-period",
        "32",
        "--output",
        &chart,
    ]);
    assert_eq!(code, Some(0), "{err}");
    let chart_csv = std::fs::read_to_string(root.path().join("chart/chart.csv")).expect("csv");
    assert_shortest("chart csv", &chart_csv);
    // The grid's frequencies are those of START:END:COUNT, bit for bit:
    // (0.9 (2 - i) + 1.1 i) / 2.
    let freqs: BTreeSet<u64> = chart_csv
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').next()?.parse::<f64>().ok())
        .map(f64::to_bits)
        .collect();
    let want: BTreeSet<u64> = [0.9, (0.9 + 1.1) / 2.0, 1.1]
        .iter()
        .map(|f: &f64| f.to_bits())
        .collect();
    assert_eq!(freqs, want, "{chart_csv}");
    let chart_json = std::fs::read_to_string(root.path().join("chart/chart.json")).expect("json");
    assert_shortest_json("chart json", &chart_json);
    let cont = p("cont");
    let (code, cont_json, err) = run(&[
        "continue",
        "--param",
        "frequency",
        "--from",
        "0.9",
        "--to",
        "1.0",
        "--amplitude",
        "0.001",
        "--max-points",
        "3",
        "--output",
        &cont,
        "--format",
        "json",
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert_shortest_json("continue json", &cont_json);
    let points = std::fs::read_to_string(root.path().join("cont/points.csv")).expect("csv");
    assert_shortest("continue csv", &points);
    let (code, thr, err) = run(&[
        "threshold",
        "--frequency-hz",
        "1",
        "--method",
        "floquet",
        "--amplitude-max-m",
        "0.01",
        "--steps-per-period",
        "32",
        "--scan-points",
        "3",
        "--format",
        "json",
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert_shortest_json("threshold json", &thr);
}
