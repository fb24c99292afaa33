//! The result of a time integration.

use nalgebra::SVector;

use crate::number::Shortest;

/// How an integration ended. Running out of step attempts is no outcome
/// but the error [`crate::IntegrationError::StepLimit`]; `StepLimit` is
/// kept for matching code written against earlier versions and is never
/// produced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Outcome {
    /// The end time was reached.
    Reached,
    /// Never produced: the step limit is an error.
    StepLimit,
}

/// Work counters of an integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps (adaptive methods).
    pub rejected: usize,
    /// Right-hand-side evaluations.
    pub rhs_evals: usize,
    /// Jacobian evaluations (implicit methods).
    pub jacobian_evals: usize,
    /// LU factorizations (implicit methods).
    pub factorizations: usize,
}

/// Sampled states of an integration, with the names of the state components.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory<const NX: usize> {
    /// Name of each state component (the model's `STATE_NAMES`).
    pub names: [&'static str; NX],
    /// Sample times (s), increasing.
    pub t: Vec<f64>,
    /// State at each sample time.
    pub x: Vec<SVector<f64, NX>>,
    /// How the integration ended.
    pub outcome: Outcome,
    /// Work counters.
    pub stats: Stats,
}

impl<const NX: usize> Trajectory<NX> {
    /// An empty trajectory for states with these names.
    pub fn new(names: [&'static str; NX]) -> Self {
        Self {
            names,
            t: Vec::new(),
            x: Vec::new(),
            outcome: Outcome::Reached,
            stats: Stats::default(),
        }
    }

    /// Appends one sample.
    pub fn push(&mut self, t: f64, x: SVector<f64, NX>) {
        self.t.push(t);
        self.x.push(x);
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True when there is no sample.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Index of the state component called `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| *n == name)
    }

    /// The time history of the component called `name`.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.index_of(name)?;
        Some(self.x.iter().map(|x| x[i]).collect())
    }

    /// The last sample, if any.
    pub fn last(&self) -> Option<(f64, &SVector<f64, NX>)> {
        Some((*self.t.last()?, self.x.last()?))
    }

    /// Writes the trajectory as CSV: a header `t,<names...>` and one row
    /// per sample, numbers in shortest round-trip form with an exponent
    /// where that is shorter ([`Shortest`]): they read back bit for bit.
    ///
    /// # Errors
    /// Any error of the writer.
    pub fn write_csv<W: std::io::Write>(&self, mut w: W) -> std::io::Result<()> {
        write!(w, "t")?;
        for n in &self.names {
            write!(w, ",{n}")?;
        }
        writeln!(w)?;
        for (t, x) in self.t.iter().zip(&self.x) {
            write!(w, "{}", Shortest(*t))?;
            for v in x.iter() {
                write!(w, ",{}", Shortest(*v))?;
            }
            writeln!(w)?;
        }
        Ok(())
    }
}
