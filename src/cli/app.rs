//! The command line as a library: [`App`] builds the full `carbody`
//! command line for any set of declared models.
//!
//! ```no_run
//! carbody::vehicle_model! {
//!     /// A base-excited mass.
//!     pub struct Bouncer {
//!         params { /// mass [kg]
//!             m: f64 = 1.0, /// stiffness [N/m]
//!             k: f64 = 100.0 }
//!         inputs { /// base [m]
//!             base }
//!         dofs { /// mass [m]
//!             x: m }
//!         elements { spring: spring(k, x - base) }
//!     }
//! }
//!
//! fn main() -> std::process::ExitCode {
//!     carbody::cli::App::new("my-vehicles")
//!         .model::<Bouncer>("bouncer")
//!         .run()
//! }
//! ```
//!
//! Every registered model gets the generic subcommands (`params`,
//! `simulate`, `modes`, `response`, `threshold`, `chart`, `merge`,
//! `resonances`, `tune`) under `--model NAME`; the first registered model
//! is the default. Each model has the preset `default` (its declared
//! parameter values) and those registered with [`ModelSpec::preset`];
//! `--params FILE.toml` and `--set NAME=VALUE` apply on top, for every
//! model. Exit codes are those of [`super::CliError`]: 0 success, 1 a run
//! that failed, 2 bad input.

use std::any::Any;
use std::ffi::OsString;
use std::fmt;
use std::sync::Arc;

use clap::builder::PossibleValuesParser;
use clap::{CommandFactory, FromArgMatches};
use model_core::nalgebra::{Const, DimMin};
use model_core::registry::{DeclaredModel, ModelVisitor};
use model_core::Model;

use super::commands::{self, ModelCli, ModelCommand};
use super::common::{overrides, Built, ModelArgs};
use super::error::CliError;

/// Builds a model of a preset.
type BuildFn<M> = Arc<dyn Fn() -> Result<M, CliError> + Send + Sync>;
/// Runs after the overrides: (model, preset name, overrides in order).
type AfterFn<M> = Arc<dyn Fn(&mut M, &str, &[(String, f64)]) -> Result<(), CliError> + Send + Sync>;
/// A model's own implementation of some subcommands: `None` falls back
/// to the generic one.
pub(crate) type SpecialFn =
    Arc<dyn Fn(&ModelCommand) -> Option<Result<(), CliError>> + Send + Sync>;

/// A named parameter set of a model.
struct Preset<M> {
    name: String,
    build: BuildFn<M>,
}

/// How a model is registered with an [`App`]: its presets and what
/// happens after the command line's parameter overrides.
pub struct ModelSpec<M> {
    about: String,
    presets: Vec<Preset<M>>,
    after_overrides: Option<AfterFn<M>>,
    special: Option<SpecialFn>,
}

impl<M> fmt::Debug for ModelSpec<M> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ModelSpec")
            .field("about", &self.about)
            .field(
                "presets",
                &self.presets.iter().map(|p| &p.name).collect::<Vec<_>>(),
            )
            .finish_non_exhaustive()
    }
}

impl<M: Default + 'static> Default for ModelSpec<M> {
    fn default() -> Self {
        Self::new()
    }
}

impl<M: Default + 'static> ModelSpec<M> {
    /// A model with the preset `default` (its declared parameter values).
    pub fn new() -> Self {
        Self {
            about: String::new(),
            presets: vec![Preset {
                name: "default".into(),
                build: Arc::new(|| Ok(M::default())),
            }],
            after_overrides: None,
            special: None,
        }
    }
}

impl<M: 'static> ModelSpec<M> {
    /// A one-line description, shown by `--help` beside the model name.
    #[must_use]
    pub fn about(mut self, about: impl Into<String>) -> Self {
        self.about = about.into();
        self
    }

    /// Adds (or replaces) the preset `name`, built by `build`; an error
    /// message from `build` fails the command with exit code 1.
    #[must_use]
    pub fn preset<F>(mut self, name: impl Into<String>, build: F) -> Self
    where
        F: Fn() -> Result<M, String> + Send + Sync + 'static,
    {
        let name = name.into();
        let build: BuildFn<M> = Arc::new(move || build().map_err(CliError::Failed));
        match self.presets.iter_mut().find(|p| p.name == name) {
            Some(p) => p.build = build,
            None => self.presets.push(Preset { name, build }),
        }
        self
    }

    /// Runs `f(model, preset, overrides)` after the `--params`/`--set`
    /// overrides (e.g. to solve a tuned parameter again).
    #[must_use]
    pub fn after_overrides<F>(mut self, f: F) -> Self
    where
        F: Fn(&mut M, &str, &[(String, f64)]) -> Result<(), String> + Send + Sync + 'static,
    {
        self.after_overrides = Some(Arc::new(move |m: &mut M, p: &str, o: &[(String, f64)]| {
            f(m, p, o).map_err(CliError::Failed)
        }));
        self
    }

    /// The model's own implementation of some subcommands (the paper's
    /// models keep their track excitations and JSON contracts).
    #[must_use]
    pub(crate) fn special(mut self, f: SpecialFn) -> Self {
        self.special = Some(f);
        self
    }
}

/// A model registered with its sizes known: the generic subcommands.
struct Runner<M, const NQ: usize, const NX: usize, const NU: usize> {
    spec: ModelSpec<M>,
}

/// What the registry keeps of a model, its sizes erased.
trait Entry: Send + Sync {
    fn run(&self, cmd: &ModelCommand) -> Result<(), CliError>;
    fn presets(&self) -> Vec<String>;
    fn about(&self) -> String;
}

impl<M, const NQ: usize, const NX: usize, const NU: usize> Runner<M, NQ, NX, NU>
where
    M: Model<NQ, NX, NU> + Clone + Default + Send + 'static,
{
    fn build(&self, args: &ModelArgs) -> Result<Built<M>, CliError> {
        let preset = self
            .spec
            .presets
            .iter()
            .find(|p| p.name == args.preset)
            .ok_or_else(|| {
                CliError::BadInput(format!(
                    "unknown preset `{}` for model `{}`; valid: {}",
                    args.preset,
                    args.model,
                    self.spec
                        .presets
                        .iter()
                        .map(|p| p.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            })?;
        let mut model = (preset.build)()?;
        let ov = overrides(args)?;
        for (k, v) in &ov {
            model.set_param(k, *v)?;
        }
        if let Some(after) = &self.spec.after_overrides {
            after(&mut model, &args.preset, &ov)?;
        }
        Ok(Built {
            model,
            name: args.model.clone(),
            preset: args.preset.clone(),
        })
    }
}

impl<M, const NQ: usize, const NX: usize, const NU: usize> Entry for Runner<M, NQ, NX, NU>
where
    M: Model<NQ, NX, NU> + Clone + Default + Send + 'static,
    Const<NX>: DimMin<Const<NX>, Output = Const<NX>>,
{
    fn run(&self, cmd: &ModelCommand) -> Result<(), CliError> {
        if let Some(special) = &self.spec.special {
            if let Some(result) = special(cmd) {
                return result;
            }
        }
        super::generic::run(cmd, |args| self.build(args))
    }

    fn presets(&self) -> Vec<String> {
        self.spec.presets.iter().map(|p| p.name.clone()).collect()
    }

    fn about(&self) -> String {
        if self.spec.about.is_empty() {
            format!("{} ({NQ} DOFs, {NU} inputs)", M::NAME)
        } else {
            self.spec.about.clone()
        }
    }
}

/// The visitor that erases a registered model's sizes.
struct Register<M0> {
    spec: ModelSpec<M0>,
}

impl<M0: 'static> ModelVisitor for Register<M0> {
    type Output = Box<dyn Entry>;

    fn visit<M, const NQ: usize, const NX: usize, const NU: usize>(self) -> Self::Output
    where
        M: Model<NQ, NX, NU> + Clone + Default + Send + 'static,
        Const<NX>: DimMin<Const<NX>, Output = Const<NX>>,
    {
        let spec: Box<dyn Any> = Box::new(self.spec);
        match spec.downcast::<ModelSpec<M>>() {
            Ok(spec) => Box::new(Runner::<M, NQ, NX, NU> { spec: *spec }),
            // `DeclaredModel::accept` visits `Self`: the types agree.
            Err(_) => unreachable!("a model's visitor is called with the model itself"),
        }
    }
}

struct Registered {
    name: String,
    entry: Box<dyn Entry>,
}

/// A command line over a set of registered models.
pub struct App {
    name: String,
    about: Option<String>,
    models: Vec<Registered>,
    pub(super) paper: bool,
    pub(super) default_preset: String,
}

impl fmt::Debug for App {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("App")
            .field("name", &self.name)
            .field(
                "models",
                &self.models.iter().map(|m| &m.name).collect::<Vec<_>>(),
            )
            .finish_non_exhaustive()
    }
}

impl App {
    /// A command line called `name`, with no models yet.
    pub fn new(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            about: None,
            models: Vec::new(),
            paper: false,
            default_preset: "default".into(),
        }
    }

    /// The description `--help` shows.
    #[must_use]
    pub fn about(mut self, about: impl Into<String>) -> Self {
        self.about = Some(about.into());
        self
    }

    /// Registers the model type `M` under `name` with the preset
    /// `default` (its declared parameter values).
    #[must_use]
    pub fn model<M>(self, name: &str) -> Self
    where
        M: DeclaredModel + Default + 'static,
    {
        self.model_with::<M>(name, ModelSpec::new())
    }

    /// Registers the model type `M` under `name` with its presets.
    /// Registering a name again replaces the earlier model.
    #[must_use]
    pub fn model_with<M>(mut self, name: &str, spec: ModelSpec<M>) -> Self
    where
        M: DeclaredModel + 'static,
    {
        let entry = M::accept(Register { spec });
        self.models.retain(|m| m.name != name);
        self.models.push(Registered {
            name: name.to_owned(),
            entry,
        });
        self
    }

    /// The registered model names, in registration order.
    pub fn model_names(&self) -> Vec<String> {
        self.models.iter().map(|m| m.name.clone()).collect()
    }

    /// The clap command of this application.
    pub fn command(&self) -> clap::Command {
        let base = if self.paper {
            commands::Cli::command()
        } else {
            ModelCli::command()
        };
        let mut cmd = base.name(self.name.clone()).bin_name(self.name.clone());
        if let Some(about) = &self.about {
            cmd = cmd.about(about.clone());
        }
        let names = self.model_names();
        let listing = self
            .models
            .iter()
            .map(|m| {
                format!(
                    "  {:<16} {} [presets: {}]",
                    m.name,
                    m.entry.about(),
                    m.entry.presets().join(", ")
                )
            })
            .collect::<Vec<_>>()
            .join("\n");
        cmd = cmd.after_help(format!("Models (--model):\n{listing}"));
        let subs: Vec<String> = cmd
            .get_subcommands()
            .filter(|s| s.get_arguments().any(|a| a.get_id() == "model"))
            .map(|s| s.get_name().to_owned())
            .collect();
        for s in subs {
            let names = names.clone();
            let default_preset = self.default_preset.clone();
            cmd = cmd.mut_subcommand(s, move |sc| {
                let mut sc = sc.mut_arg("model", |a| {
                    let a = a.value_parser(PossibleValuesParser::new(names.clone()));
                    match names.first() {
                        Some(first) => a.default_value(first.clone()),
                        None => a,
                    }
                });
                if sc.get_arguments().any(|a| a.get_id() == "preset") {
                    sc = sc.mut_arg("preset", |a| a.default_value(default_preset.clone()));
                }
                sc
            });
        }
        cmd
    }

    /// Parses `std::env::args` and runs the command; the exit code.
    pub fn run(self) -> std::process::ExitCode {
        let code = self.run_from(std::env::args_os());
        std::process::ExitCode::from(u8::try_from(code).unwrap_or(1))
    }

    /// Parses `args` (the program name first) and runs the command;
    /// returns the exit code (0, 1 or 2). Errors go to stderr.
    pub fn run_from<I, T>(self, args: I) -> i32
    where
        I: IntoIterator<Item = T>,
        T: Into<OsString> + Clone,
    {
        let matches = match self.command().try_get_matches_from(args) {
            Ok(m) => m,
            Err(e) => {
                let _ = e.print();
                return e.exit_code();
            }
        };
        let result = if self.paper {
            commands::Cli::from_arg_matches(&matches)
                .map_err(|e| CliError::BadInput(e.to_string()))
                .and_then(|cli| match cli.command {
                    commands::Command::Model(c) => self.dispatch(&c),
                    other => commands::run_paper(other),
                })
        } else {
            ModelCli::from_arg_matches(&matches)
                .map_err(|e| CliError::BadInput(e.to_string()))
                .and_then(|cli| self.dispatch(&cli.command))
        };
        match result {
            Ok(()) => 0,
            Err(e) => {
                eprintln!("error: {e}");
                e.exit_code()
            }
        }
    }

    fn dispatch(&self, cmd: &ModelCommand) -> Result<(), CliError> {
        let Some(args) = cmd.model_args() else {
            return commands::run_tool(cmd);
        };
        let entry = self
            .models
            .iter()
            .find(|m| m.name == args.model)
            .ok_or_else(|| {
                CliError::BadInput(format!(
                    "unknown model `{}`; registered: {}",
                    args.model,
                    self.model_names().join(", ")
                ))
            })?;
        entry.entry.run(cmd)
    }
}
