//! A figure is written whole or not at all: when drawing fails part-way
//! on either backend, no file stands at `<stem>.svg` or `<stem>.png`, and
//! no temporary file is left beside them.

use std::sync::atomic::{AtomicUsize, Ordering};

use carbody::figures::{Figure, FigureError, LinePlot, Series};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::cli_support::{files, tempdir};

/// A figure that fills its background, draws a line and then fails on
/// the `fail_on`-th call of `draw` (counting from 0): `Figure::write`
/// draws the SVG first, then the PNG.
#[derive(Debug)]
struct FailsPartWay {
    calls: AtomicUsize,
    fail_on: usize,
}

impl FailsPartWay {
    fn new(fail_on: usize) -> Self {
        Self {
            calls: AtomicUsize::new(0),
            fail_on,
        }
    }
}

impl Figure for FailsPartWay {
    fn title(&self) -> &str {
        "fails part-way"
    }

    fn size(&self) -> (u32, u32) {
        (64, 48)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        let render = |e: &dyn std::fmt::Display| FigureError::Render {
            title: self.title().to_owned(),
            reason: e.to_string(),
        };
        root.fill(&WHITE).map_err(|e| render(&e))?;
        root.draw(&PathElement::new(vec![(0, 0), (63, 47)], BLACK))
            .map_err(|e| render(&e))?;
        if self.calls.fetch_add(1, Ordering::SeqCst) == self.fail_on {
            return Err(render(&"the data ran out half-way"));
        }
        root.present().map_err(|e| render(&e))
    }
}

#[test]
fn a_figure_that_fails_part_way_leaves_no_file() {
    for fail_on in [0, 1] {
        let dir = tempdir();
        let figure = FailsPartWay::new(fail_on);
        let r = figure.write(&dir.path().join("fig"));
        assert!(
            matches!(r, Err(FigureError::Render { .. })),
            "failing on draw {fail_on}: {r:?}"
        );
        // Both backends were tried when the second draw fails, so the SVG
        // had been drawn completely before the PNG failed.
        assert_eq!(figure.calls.load(Ordering::SeqCst), fail_on + 1);
        assert_eq!(
            files(dir.path()),
            Vec::<String>::new(),
            "failing on draw {fail_on}"
        );
    }
    // The same figure drawn without failing gives both files and nothing else.
    let dir = tempdir();
    let figure = FailsPartWay::new(usize::MAX);
    figure.write(&dir.path().join("fig")).expect("written");
    assert_eq!(files(dir.path()), ["fig.png", "fig.svg"]);
}

#[test]
fn a_figure_into_an_impossible_directory_is_a_typed_error_and_leaves_nothing() {
    let dir = tempdir();
    std::fs::write(dir.path().join("plain"), b"a file, not a directory").expect("write");
    let plot = LinePlot::new("a line", "x", "y")
        .series(Series::line("s", vec![(0.0, 1.0), (1.0, 2.0)]))
        .size(64, 48);
    let r = plot.write(&dir.path().join("plain/sub/fig"));
    assert!(matches!(r, Err(FigureError::Io { .. })), "{r:?}");
    assert_eq!(files(dir.path()), ["plain"]);
}
