//! Figures as SVG and PNG: line plots with several series and heat maps
//! with a contour line, for the paper's figures and the analysis
//! commands.
//!
//! Every figure is written twice from one description: `<stem>.svg` (text
//! as SVG `<text>`, scalable) and `<stem>.png` (rasterized). Text is laid
//! out and rasterized with the DejaVu Sans font compiled into the binary
//! (from the `dejavu` crate), so neither backend needs system fonts or
//! libraries and the output does not depend on the fonts a machine has.
//! Both files are written atomically (a temporary file in the target's
//! directory, then a rename): a failed run leaves no partial figure.
//!
//! ```no_run
//! use carbody::figures::{Figure, LinePlot, Series};
//!
//! let plot = LinePlot::new("Bounce transmissibility", "frequency [Hz]", "|H| [m/m]")
//!     .series(Series::line("z_c / z0", vec![(0.1, 1.0), (1.0, 2.6), (2.0, 0.4)]))
//!     .log_y(true);
//! plot.write(std::path::Path::new("out/transmissibility"))?;
//! # Ok::<(), carbody::figures::FigureError>(())
//! ```

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;

use crate::output::write_atomic;

/// Default figure size in pixels (width, height).
pub const DEFAULT_SIZE: (u32, u32) = (960, 680);

/// Font family under which the embedded font is registered: the family
/// to name in the text styles of a custom [`Figure`].
pub const FONT: &str = "sans-serif";

/// A figure could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FigureError {
    /// The embedded font could not be loaded.
    #[error("cannot load the embedded font")]
    Font,
    /// The data cannot be drawn (no finite point, mismatched sizes, ...).
    #[error("cannot draw `{title}`: {reason}")]
    Data {
        /// The figure's title.
        title: String,
        /// What is wrong with the data.
        reason: String,
    },
    /// The plotting backend failed.
    #[error("cannot render `{title}`: {reason}")]
    Render {
        /// The figure's title.
        title: String,
        /// The backend's message.
        reason: String,
    },
    /// A file could not be written.
    #[error("cannot write `{}`: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// Registers the embedded font once per process.
fn ensure_font() -> Result<(), FigureError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(FigureError::Font)
    }
}

/// A figure that can be drawn on any plotters backend, and so written as
/// SVG and PNG from one description.
///
/// [`LinePlot`] and [`HeatMap`] implement it; a figure of another kind
/// implements [`Figure::draw`] and gets [`Figure::to_svg`] and
/// [`Figure::write`].
pub trait Figure {
    /// Caption, also used in error messages.
    fn title(&self) -> &str;

    /// Size in pixels (width, height).
    fn size(&self) -> (u32, u32);

    /// Draws the whole figure on `root` and presents it.
    ///
    /// # Errors
    /// [`FigureError::Data`] when the data cannot be drawn,
    /// [`FigureError::Render`] when the backend fails.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError>;

    /// The figure as an SVG document.
    ///
    /// The default (and [`Figure::write`]'s) is generic over `Self`: a
    /// crate calling it instantiates all of the drawing code again. The
    /// figures of this crate implement both with non-generic bodies that
    /// call the same defaults' helpers, so the drawing is compiled here
    /// once and code generic over a user's models only calls it.
    ///
    /// # Errors
    /// Those of [`Figure::draw`], and [`FigureError::Font`].
    fn to_svg(&self) -> Result<String, FigureError>
    where
        Self: Sized,
    {
        svg_string(self)
    }

    /// Writes `<stem>.svg` and `<stem>.png`, each atomically, and returns
    /// their paths.
    ///
    /// # Errors
    /// Those of [`Figure::to_svg`], and [`FigureError::Io`].
    fn write(&self, stem: &Path) -> Result<[PathBuf; 2], FigureError>
    where
        Self: Sized,
    {
        write_both(self, stem)
    }
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum SeriesStyle {
    /// A polyline through the points in order.
    Line,
    /// A marker at each point.
    Points,
    /// A polyline and a marker at each point.
    LinePoints,
    /// A dashed polyline through the points in order (e.g. the unstable
    /// part of a branch).
    Dashed,
}

/// One labelled series of `(x, y)` points. Non-finite points (and, on a
/// log axis, non-positive ones) are skipped; a line is broken there.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// The points, in drawing order.
    pub points: Vec<(f64, f64)>,
    /// Line, markers or both.
    pub style: SeriesStyle,
}

impl Series {
    /// A series drawn as a line.
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            style: SeriesStyle::Line,
        }
    }

    /// A series drawn as markers.
    pub fn points(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            style: SeriesStyle::Points,
        }
    }

    /// Sets [`Self::style`].
    #[must_use]
    pub fn style(mut self, style: SeriesStyle) -> Self {
        self.style = style;
        self
    }
}

/// A branch of solutions `(x, y, stable)` in its order along the branch
/// as two series: the stable runs solid (`"<label>, stable"`), the
/// unstable runs dashed (`"<label>, unstable"`). Where the stability
/// changes between two points, the segment between them is drawn in the
/// style of the first, so the curve stays connected; each run is broken
/// (a non-finite point) where the other takes over.
pub fn branch_series(label: &str, points: &[(f64, f64, bool)]) -> [Series; 2] {
    let mut stable: Vec<(f64, f64)> = Vec::new();
    let mut unstable: Vec<(f64, f64)> = Vec::new();
    let mut previous: Option<bool> = None;
    let gap = (f64::NAN, f64::NAN);
    for &(x, y, s) in points {
        if let Some(p) = previous.filter(|p| *p != s) {
            let closing = if p { &mut stable } else { &mut unstable };
            closing.push((x, y));
            closing.push(gap);
        }
        let run = if s { &mut stable } else { &mut unstable };
        run.push((x, y));
        previous = Some(s);
    }
    [
        Series::line(format!("{label}, stable"), stable),
        Series::line(format!("{label}, unstable"), unstable).style(SeriesStyle::Dashed),
    ]
}

/// A line plot of several series on common axes.
#[derive(Debug, Clone, PartialEq)]
pub struct LinePlot {
    /// Caption above the plot.
    pub title: String,
    /// x axis description, with its unit.
    pub x_label: String,
    /// y axis description, with its unit.
    pub y_label: String,
    /// The series, drawn in order with colours of a fixed palette.
    pub series: Vec<Series>,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// Axis ranges; `None` fits the data.
    pub x_range: Option<(f64, f64)>,
    /// See [`Self::x_range`].
    pub y_range: Option<(f64, f64)>,
    /// Size in pixels (width, height).
    pub size: (u32, u32),
}

impl LinePlot {
    /// An empty plot with a title and axis descriptions.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            log_x: false,
            log_y: false,
            x_range: None,
            y_range: None,
            size: DEFAULT_SIZE,
        }
    }

    /// Adds a series.
    #[must_use]
    pub fn series(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    /// Sets [`Self::log_x`].
    #[must_use]
    pub fn log_x(mut self, on: bool) -> Self {
        self.log_x = on;
        self
    }

    /// Sets [`Self::log_y`].
    #[must_use]
    pub fn log_y(mut self, on: bool) -> Self {
        self.log_y = on;
        self
    }

    /// Sets [`Self::x_range`] (in data units, also on a log axis).
    #[must_use]
    pub fn x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }

    /// Sets [`Self::y_range`] (in data units, also on a log axis).
    #[must_use]
    pub fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }

    /// Sets [`Self::size`].
    #[must_use]
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.size = (width, height);
        self
    }
}

impl Figure for LinePlot {
    fn title(&self) -> &str {
        &self.title
    }

    // Non-generic, see the trait's docs.
    fn to_svg(&self) -> Result<String, FigureError> {
        svg_string(self)
    }

    fn write(&self, stem: &Path) -> Result<[PathBuf; 2], FigureError> {
        write_both(self, stem)
    }

    fn size(&self) -> (u32, u32) {
        self.size
    }

    /// # Errors
    /// [`FigureError::Data`] when no series has a drawable point;
    /// [`FigureError::Render`].
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        let ok_x = |v: f64| v.is_finite() && (!self.log_x || v > 0.0);
        let ok_y = |v: f64| v.is_finite() && (!self.log_y || v > 0.0);
        let data: Vec<Vec<Option<(f64, f64)>>> = self
            .series
            .iter()
            .map(|s| {
                s.points
                    .iter()
                    .map(|&(x, y)| (ok_x(x) && ok_y(y)).then_some((x, y)))
                    .collect::<Vec<_>>()
            })
            .collect();
        let all = || data.iter().flatten().flatten();
        let fitted = |pick: fn(&(f64, f64)) -> f64| bounds(all().map(pick));
        let given = |r: Option<(f64, f64)>, ok: &dyn Fn(f64) -> bool| {
            r.filter(|(lo, hi)| ok(*lo) && ok(*hi) && hi > lo)
        };
        let x = match self.x_range {
            Some(r) => given(Some(r), &ok_x),
            None => fitted(|p| p.0).map(|(lo, hi)| axis_span(lo, hi, self.log_x, false)),
        };
        let y = match self.y_range {
            Some(r) => given(Some(r), &ok_y),
            None => fitted(|p| p.1).map(|(lo, hi)| axis_span(lo, hi, self.log_y, true)),
        };
        let (Some((x0, x1)), Some((y0, y1))) = (x, y) else {
            return Err(FigureError::Data {
                title: self.title.clone(),
                reason: "no drawable point (finite, and positive on a log axis), or an empty \
                         or invalid axis range"
                    .into(),
            });
        };
        root.fill(&WHITE)
            .map_err(|e| render_error(&self.title, &e))?;
        match (self.log_x, self.log_y) {
            (false, false) => self.draw_on(root, &data, x0..x1, y0..y1),
            (true, false) => self.draw_on(root, &data, (x0..x1).log_scale(), y0..y1),
            (false, true) => self.draw_on(root, &data, x0..x1, (y0..y1).log_scale()),
            (true, true) => self.draw_on(root, &data, (x0..x1).log_scale(), (y0..y1).log_scale()),
        }
    }
}

impl LinePlot {
    /// Draws the axes, series and legend in the coordinates `x` by `y`
    /// (linear or logarithmic).
    fn draw_on<DB, X, Y>(
        &self,
        root: &DrawingArea<DB, Shift>,
        data: &[Vec<Option<(f64, f64)>>],
        x: X,
        y: Y,
    ) -> Result<(), FigureError>
    where
        DB: DrawingBackend,
        X: AsRangedCoord<Value = f64>,
        Y: AsRangedCoord<Value = f64>,
        X::CoordDescType: ValueFormatter<f64>,
        Y::CoordDescType: ValueFormatter<f64>,
    {
        let fail = |e: &dyn std::fmt::Display| render_error(&self.title, e);
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, (FONT, 22))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(78)
            .build_cartesian_2d(x, y)
            .map_err(|e| fail(&e))?;
        let fmt = |v: &f64| tick_label(*v);
        chart
            .configure_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .x_label_formatter(&fmt)
            .y_label_formatter(&fmt)
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| fail(&e))?;
        let mut labelled = false;
        for (k, (s, pts)) in self.series.iter().zip(data).enumerate() {
            let colour = Palette99::pick(k).to_rgba();
            let style = colour.stroke_width(2);
            let dashed = s.style == SeriesStyle::Dashed;
            let lines = matches!(s.style, SeriesStyle::Line | SeriesStyle::LinePoints);
            let marks = matches!(s.style, SeriesStyle::Points | SeriesStyle::LinePoints);
            if dashed {
                for run in pts.split(|p| p.is_none()) {
                    let run: Vec<(f64, f64)> = run.iter().flatten().copied().collect();
                    if run.len() >= 2 {
                        chart
                            .draw_series(DashedLineSeries::new(run, 8, 6, style))
                            .map_err(|e| fail(&e))?;
                    }
                }
            }
            if lines {
                // One polyline per run of drawable points.
                for run in pts.split(|p| p.is_none()) {
                    let run: Vec<(f64, f64)> = run.iter().flatten().copied().collect();
                    if run.len() >= 2 {
                        chart
                            .draw_series(std::iter::once(PathElement::new(run, style)))
                            .map_err(|e| fail(&e))?;
                    }
                }
            }
            if marks {
                chart
                    .draw_series(
                        pts.iter()
                            .flatten()
                            .map(|&p| Circle::new(p, 3, colour.filled())),
                    )
                    .map_err(|e| fail(&e))?;
            }
            if !s.label.is_empty() {
                // An empty series carries the legend entry.
                chart
                    .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                    .map_err(|e| fail(&e))?
                    .label(s.label.as_str())
                    .legend(move |(x, y)| {
                        // Invisible parts for the style's missing line or marker.
                        let line = if lines {
                            style
                        } else {
                            colour.mix(0.0).stroke_width(0)
                        };
                        let mark = if marks { colour } else { colour.mix(0.0) };
                        let dash = if dashed {
                            style
                        } else {
                            colour.mix(0.0).stroke_width(0)
                        };
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(0, 0), (24, 0)], line)
                            + DashedPathElement::new(vec![(0, 0), (24, 0)], 6, 3, dash)
                            + Circle::new((12, 0), 3, mark.filled())
                    });
                labelled = true;
            }
        }
        if labelled {
            chart
                .configure_series_labels()
                .label_font((FONT, 14))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(|e| fail(&e))?;
        }
        root.present().map_err(|e| fail(&e))?;
        Ok(())
    }
}

/// A heat map of values on a rectangular grid, with a colour bar and
/// optionally the contour line of one level (e.g. a stability boundary).
///
/// The grid is `x` by `y`, the value at `(x[i], y[j])` at
/// `values[i * y.len() + j]` (x-major); `None` marks a point without a
/// value (drawn grey). Each point fills the cell reaching halfway to its
/// neighbours; the contour is traced by marching squares on the points
/// (linear interpolation along the cell edges; saddles resolved by the
/// mean of the four corners).
#[derive(Debug, Clone, PartialEq)]
pub struct HeatMap {
    /// Caption above the map.
    pub title: String,
    /// x axis description, with its unit.
    pub x_label: String,
    /// y axis description, with its unit.
    pub y_label: String,
    /// Grid x values (sorted, ascending or descending).
    pub x: Vec<f64>,
    /// Grid y values (sorted, ascending or descending).
    pub y: Vec<f64>,
    /// Values, x-major.
    pub values: Vec<Option<f64>>,
    /// Colour bar description.
    pub value_label: String,
    /// Colour range; `None` spans the finite values.
    pub value_range: Option<(f64, f64)>,
    /// Level of the contour line, with its legend text.
    pub contour: Option<(f64, String)>,
    /// Legend text of the grey cells without a value.
    pub missing_label: String,
    /// Size in pixels (width, height).
    pub size: (u32, u32),
}

impl HeatMap {
    /// A heat map of `values` (x-major) over `x` by `y`.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
        x: Vec<f64>,
        y: Vec<f64>,
        values: Vec<Option<f64>>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x,
            y,
            values,
            value_label: String::new(),
            value_range: None,
            contour: None,
            missing_label: "no value".into(),
            size: DEFAULT_SIZE,
        }
    }

    /// Sets [`Self::value_label`].
    #[must_use]
    pub fn value_label(mut self, label: impl Into<String>) -> Self {
        self.value_label = label.into();
        self
    }

    /// Sets [`Self::value_range`].
    #[must_use]
    pub fn value_range(mut self, lo: f64, hi: f64) -> Self {
        self.value_range = Some((lo, hi));
        self
    }

    /// Sets [`Self::contour`].
    #[must_use]
    pub fn contour(mut self, level: f64, label: impl Into<String>) -> Self {
        self.contour = Some((level, label.into()));
        self
    }

    /// Sets [`Self::missing_label`].
    #[must_use]
    pub fn missing_label(mut self, label: impl Into<String>) -> Self {
        self.missing_label = label.into();
        self
    }

    /// Sets [`Self::size`].
    #[must_use]
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.size = (width, height);
        self
    }

    /// The value at grid point `(i, j)`.
    fn value(&self, i: usize, j: usize) -> Option<f64> {
        self.values
            .get(i * self.y.len() + j)
            .copied()
            .flatten()
            .filter(|v| v.is_finite())
    }

    fn data_error(&self, reason: &str) -> FigureError {
        FigureError::Data {
            title: self.title.clone(),
            reason: reason.into(),
        }
    }

    /// Segments of the contour `value = level` (marching squares).
    pub fn contour_segments(&self, level: f64) -> Vec<((f64, f64), (f64, f64))> {
        let (nx, ny) = (self.x.len(), self.y.len());
        let mut out = Vec::new();
        if nx < 2 || ny < 2 {
            return out;
        }
        for i in 0..nx - 1 {
            for j in 0..ny - 1 {
                let corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
                let mut vals = [0.0; 4];
                let mut complete = true;
                for (k, &(a, b)) in corners.iter().enumerate() {
                    match self.value(a, b) {
                        Some(v) => vals[k] = v,
                        None => complete = false,
                    }
                }
                if !complete {
                    continue;
                }
                // Crossings on the edges 0-1, 1-2, 2-3, 3-0, in order.
                let mut points = Vec::with_capacity(4);
                for k in 0..4 {
                    let (p, q) = (k, (k + 1) % 4);
                    let (vp, vq) = (vals[p], vals[q]);
                    if (vp > level) != (vq > level) {
                        let t = (level - vp) / (vq - vp);
                        let (pa, pb) = corners[p];
                        let (qa, qb) = corners[q];
                        let x = self.x[pa] + t * (self.x[qa] - self.x[pa]);
                        let y = self.y[pb] + t * (self.y[qb] - self.y[pb]);
                        points.push((x, y));
                    }
                }
                match points.len() {
                    2 => out.push((points[0], points[1])),
                    4 => {
                        // Saddle: the centre's side decides which corners connect.
                        let centre = vals.iter().sum::<f64>() / 4.0;
                        if (centre > level) == (vals[0] > level) {
                            // Corners 0 and 2 join through the centre: cut off 1 and 3.
                            out.push((points[0], points[1]));
                            out.push((points[2], points[3]));
                        } else {
                            out.push((points[3], points[0]));
                            out.push((points[1], points[2]));
                        }
                    }
                    _ => {}
                }
            }
        }
        out
    }
}

impl Figure for HeatMap {
    fn title(&self) -> &str {
        &self.title
    }

    // Non-generic, see the trait's docs.
    fn to_svg(&self) -> Result<String, FigureError> {
        svg_string(self)
    }

    fn write(&self, stem: &Path) -> Result<[PathBuf; 2], FigureError> {
        write_both(self, stem)
    }

    fn size(&self) -> (u32, u32) {
        self.size
    }

    /// # Errors
    /// [`FigureError::Data`] for an empty grid, a value count other than
    /// `x.len() * y.len()`, non-finite grid values or no finite value;
    /// [`FigureError::Render`].
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        let fail = |e: &dyn std::fmt::Display| render_error(&self.title, e);
        let (nx, ny) = (self.x.len(), self.y.len());
        if nx == 0 || ny == 0 {
            return Err(self.data_error("empty grid"));
        }
        if self.values.len() != nx * ny {
            return Err(self.data_error(&format!(
                "{} values for a {nx} x {ny} grid",
                self.values.len()
            )));
        }
        if self.x.iter().chain(&self.y).any(|v| !v.is_finite()) {
            return Err(self.data_error("non-finite grid value"));
        }
        let (vmin, vmax) = match self.value_range {
            Some(r) => r,
            None => bounds(self.values.iter().flatten().copied())
                .ok_or_else(|| self.data_error("no finite value"))?,
        };
        let (vmin, vmax) = if vmax > vmin {
            (vmin, vmax)
        } else {
            pad(vmin, vmax)
        };
        let colour = |v: f64| -> RGBColor {
            let t = ((v - vmin) / (vmax - vmin)).clamp(0.0, 1.0);
            ViridisRGB::get_color(if t.is_finite() { t } else { 0.0 })
        };
        let grey = RGBColor(190, 190, 190);
        let xe = cell_edges(&self.x);
        let ye = cell_edges(&self.y);
        let x_span = span(&xe);
        let y_span = span(&ye);

        root.fill(&WHITE).map_err(|e| fail(&e))?;
        let bar_width = 130;
        let (main, bar) = root.split_horizontally(self.size.0.saturating_sub(bar_width));
        let mut chart = ChartBuilder::on(&main)
            .caption(&self.title, (FONT, 22))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(84)
            .build_cartesian_2d(range(x_span), range(y_span))
            .map_err(|e| fail(&e))?;
        let fmt = |v: &f64| tick_label(*v);
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .x_label_formatter(&fmt)
            .y_label_formatter(&fmt)
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(|e| fail(&e))?;
        let mut cells = Vec::with_capacity(nx * ny);
        let mut missing = false;
        for (i, (x0, x1)) in xe.iter().enumerate() {
            for (j, (y0, y1)) in ye.iter().enumerate() {
                let fill = match self.value(i, j) {
                    Some(v) => colour(v),
                    None => {
                        missing = true;
                        grey
                    }
                };
                cells.push(Rectangle::new([(*x0, *y0), (*x1, *y1)], fill.filled()));
            }
        }
        chart.draw_series(cells).map_err(|e| fail(&e))?;
        if missing && !self.missing_label.is_empty() {
            chart
                .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())
                .map_err(|e| fail(&e))?
                .label(self.missing_label.as_str())
                .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 16, y + 6)], grey.filled()));
        }
        if let Some((level, label)) = &self.contour {
            let style = BLACK.stroke_width(2);
            let segments = self.contour_segments(*level);
            chart
                .draw_series(
                    segments
                        .into_iter()
                        .map(|(a, b)| PathElement::new(vec![a, b], style)),
                )
                .map_err(|e| fail(&e))?;
            chart
                .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                .map_err(|e| fail(&e))?
                .label(label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
        }
        if missing || self.contour.is_some() {
            chart
                .configure_series_labels()
                .label_font((FONT, 14))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperLeft)
                .draw()
                .map_err(|e| fail(&e))?;
        }

        // Colour bar.
        let mut scale = ChartBuilder::on(&bar)
            .margin_top(56)
            .margin_bottom(64)
            .margin_right(8)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..1.0, vmin..vmax)
            .map_err(|e| fail(&e))?;
        scale
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(self.value_label.as_str())
            .y_label_formatter(&fmt)
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 15))
            .draw()
            .map_err(|e| fail(&e))?;
        let steps = 128;
        let dv = (vmax - vmin) / steps as f64;
        scale
            .draw_series((0..steps).map(|k| {
                let v0 = vmin + k as f64 * dv;
                Rectangle::new([(0.0, v0), (1.0, v0 + dv)], colour(v0 + 0.5 * dv).filled())
            }))
            .map_err(|e| fail(&e))?;
        if let Some((level, _)) = &self.contour {
            if (vmin..=vmax).contains(level) {
                scale
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(0.0, *level), (1.0, *level)],
                        BLACK.stroke_width(2),
                    )))
                    .map_err(|e| fail(&e))?;
            }
        }
        root.present().map_err(|e| fail(&e))?;
        Ok(())
    }
}

fn render_error(title: &str, e: &dyn std::fmt::Display) -> FigureError {
    FigureError::Render {
        title: title.to_owned(),
        reason: e.to_string(),
    }
}

/// A short tick label. An implementation detail of the axes; public for
/// the crate's tests.
#[doc(hidden)]
pub fn tick_label(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{x:.1e}")
    } else {
        // Enough digits to tell neighbouring ticks apart, no trailing zeros.
        let s = format!("{x:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_owned()
    }
}

/// The axis range fitted to data from `lo` to `hi`: 5 % head room on a
/// linear value axis (`pad`), none on an abscissa; on a log axis the
/// padding is in decades. Never empty.
fn axis_span(lo: f64, hi: f64, log: bool, pad_ends: bool) -> (f64, f64) {
    if log {
        let (a, b) = (lo.log10(), hi.log10());
        let (a, b) = if pad_ends || b <= a {
            pad(a, b)
        } else {
            (a, b)
        };
        (10f64.powf(a), 10f64.powf(b))
    } else if pad_ends || hi <= lo {
        pad(lo, hi)
    } else {
        (lo, hi)
    }
}

fn bounds(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// A range with 5 % head room, never empty.
fn pad(lo: f64, hi: f64) -> (f64, f64) {
    if hi > lo {
        let d = 0.05 * (hi - lo);
        (lo - d, hi + d)
    } else {
        let d = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
        (lo - d, hi + d)
    }
}

fn range((lo, hi): (f64, f64)) -> Range<f64> {
    if hi > lo {
        lo..hi
    } else {
        let (a, b) = pad(lo, hi);
        a..b
    }
}

/// Cell extents of grid values: halfway to each neighbour (in sorted
/// order), half the nearest spacing beyond the ends. An implementation
/// detail of [`HeatMap`]'s drawing; public for the crate's tests.
#[doc(hidden)]
pub fn cell_edges(values: &[f64]) -> Vec<(f64, f64)> {
    let n = values.len();
    if n == 1 {
        let (lo, hi) = pad(values[0], values[0]);
        return vec![(lo, hi)];
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|a, b| values[*a].total_cmp(&values[*b]));
    let mut edges = vec![(0.0, 0.0); n];
    for (rank, &i) in order.iter().enumerate() {
        let v = values[i];
        let below = (rank > 0).then(|| values[order[rank - 1]]);
        let above = order.get(rank + 1).map(|k| values[*k]);
        let lo = match (below, above) {
            (Some(b), _) => 0.5 * (b + v),
            (None, Some(a)) => v - 0.5 * (a - v),
            (None, None) => v,
        };
        let hi = match (above, below) {
            (Some(a), _) => 0.5 * (a + v),
            (None, Some(b)) => v + 0.5 * (v - b),
            (None, None) => v,
        };
        edges[i] = (lo, hi);
    }
    edges
}

fn span(edges: &[(f64, f64)]) -> (f64, f64) {
    let lo = edges.iter().map(|e| e.0).fold(f64::INFINITY, f64::min);
    let hi = edges.iter().map(|e| e.1).fold(f64::NEG_INFINITY, f64::max);
    (lo, hi)
}

fn svg_string<F: Figure>(figure: &F) -> Result<String, FigureError> {
    ensure_font()?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, figure.size()).into_drawing_area();
        figure.draw(&root)?;
    }
    if svg.is_empty() {
        return Err(render_error(
            figure.title(),
            &"the SVG backend produced nothing",
        ));
    }
    Ok(svg)
}

fn with_extension(stem: &Path, ext: &str) -> PathBuf {
    let mut name = stem
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    name.push(".");
    name.push(ext);
    stem.with_file_name(name)
}

/// Draws both files before either is put in place: the SVG in memory and
/// the PNG into a temporary file beside its target. Only when both are
/// drawn are they moved onto their paths, so a figure whose drawing
/// fails part-way (on either backend) leaves no file at `<stem>.svg` or
/// `<stem>.png`, nor a temporary one.
fn write_both<F: Figure>(figure: &F, stem: &Path) -> Result<[PathBuf; 2], FigureError> {
    let svg_path = with_extension(stem, "svg");
    let png_path = with_extension(stem, "png");
    let svg = svg_string(figure)?;
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| FigureError::Io { path, source }
    };
    if let Some(dir) = png_path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
    }
    let png_tmp = render_png(figure, &png_path)?;
    let placed = write_atomic(&svg_path, svg.as_bytes())
        .map_err(io(&svg_path))
        .and_then(|()| {
            std::fs::rename(&png_tmp, &png_path).map_err(|e| {
                // The pair is incomplete: take the new SVG away again.
                let _ = std::fs::remove_file(&svg_path);
                io(&png_path)(e)
            })
        });
    if placed.is_err() {
        let _ = std::fs::remove_file(&png_tmp);
    }
    placed.map(|()| [svg_path, png_path])
}

/// The 8-bit RGB `pixels` of a `w x h` image as PNG bytes.
fn encode_png(pixels: &[u8], w: u32, h: u32) -> Result<Vec<u8>, png::EncodingError> {
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        // Each row's filter chosen by the encoder: plots are mostly flat
        // colour, which this compresses well.
        encoder.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(pixels)?;
        writer.finish()?;
    }
    Ok(out)
}

/// Renders the figure into an RGB buffer, encodes it as PNG into a
/// temporary file beside `path` and returns the temporary path; on
/// failure the temporary file is removed.
fn render_png<F: Figure>(figure: &F, path: &Path) -> Result<PathBuf, FigureError> {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    ensure_font()?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "figure.png".into());
    let tmp = path.with_file_name(format!(
        ".{name}.tmp-{}-{}.png",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let result = (|| {
        let (w, h) = figure.size();
        let mut pixels = vec![0u8; w as usize * h as usize * 3];
        {
            let root = BitMapBackend::with_buffer(&mut pixels, (w, h)).into_drawing_area();
            figure.draw(&root)?;
        }
        let png = encode_png(&pixels, w, h).map_err(|e| render_error(figure.title(), &e))?;
        std::fs::write(&tmp, png).map_err(|source| FigureError::Io {
            path: tmp.clone(),
            source,
        })
    })();
    match result {
        Ok(()) => Ok(tmp),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}
