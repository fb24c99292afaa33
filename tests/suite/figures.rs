//! The figures (`carbody::figures`): branches split at stability changes,
//! heat map cells and contours, tick labels, and SVG and PNG files written
//! atomically and deterministically.

use carbody::figures::{
    branch_series, cell_edges, tick_label, Figure, FigureError, HeatMap, LinePlot, Series,
    SeriesStyle,
};

#[test]
fn branch_series_split_at_stability_changes() {
    let t = |x: f64, s: bool| (x, 10.0 * x, s);
    let [stable, unstable] = branch_series(
        "b",
        &[
            t(0.0, true),
            t(1.0, true),
            t(2.0, false),
            t(3.0, false),
            t(4.0, true),
        ],
    );
    let finite = |s: &Series| -> Vec<Option<f64>> {
        s.points
            .iter()
            .map(|p| p.0.is_finite().then_some(p.0))
            .collect()
    };
    // The segment 1-2 is stable (closing at 2), 3-4 unstable.
    assert_eq!(
        finite(&stable),
        [Some(0.0), Some(1.0), Some(2.0), None, Some(4.0)]
    );
    assert_eq!(finite(&unstable), [Some(2.0), Some(3.0), Some(4.0), None]);
    assert_eq!(stable.label, "b, stable");
    assert_eq!(unstable.style, SeriesStyle::Dashed);
    assert!(stable
        .points
        .iter()
        .all(|p| !p.0.is_finite() || p.1 == 10.0 * p.0));
}

fn map(values: Vec<Option<f64>>) -> HeatMap {
    HeatMap::new("t", "x", "y", vec![0.0, 1.0, 2.0], vec![10.0, 20.0], values)
}

#[test]
fn cell_edges_reach_halfway() {
    assert_eq!(
        cell_edges(&[1.0, 2.0, 4.0]),
        vec![(0.5, 1.5), (1.5, 3.0), (3.0, 5.0)]
    );
    assert_eq!(cell_edges(&[4.0, 2.0]), vec![(3.0, 5.0), (1.0, 3.0)]);
    assert_eq!(cell_edges(&[2.0]), vec![(1.9, 2.1)]);
}

#[test]
fn contour_crosses_where_the_level_is_met() {
    // Value = x / 2 at every point: the level 0.75 is the line x = 1.5.
    let m = map(vec![
        Some(0.0),
        Some(0.0),
        Some(0.5),
        Some(0.5),
        Some(1.0),
        Some(1.0),
    ]);
    let s = m.contour_segments(0.75);
    assert_eq!(s.len(), 1, "{s:?}");
    let ((x0, _), (x1, _)) = s[0];
    assert!((x0 - 1.5).abs() < 1e-12 && (x1 - 1.5).abs() < 1e-12);
    // A missing corner drops that square.
    let mut m = m;
    m.values[4] = None;
    assert!(m.contour_segments(0.75).is_empty());
}

#[test]
fn tick_labels_are_short() {
    assert_eq!(tick_label(0.25), "0.25");
    assert_eq!(tick_label(2.0), "2");
    assert_eq!(tick_label(1e-5), "1.0e-5");
    assert_eq!(tick_label(-120.0), "-120");
}

#[test]
fn figures_are_written_atomically_and_deterministically() {
    let dir = tempfile::tempdir().expect("tempdir");
    let m = map(vec![
        Some(0.9),
        None,
        Some(1.0),
        Some(1.1),
        Some(1.2),
        Some(f64::NAN),
    ])
    .value_label("max |mu|")
    .contour(1.0, "|mu| = 1")
    .size(400, 300);
    let [svg, png] = m.write(&dir.path().join("map")).expect("write");
    assert!(svg.ends_with("map.svg") && png.ends_with("map.png"));
    let text = std::fs::read_to_string(&svg).expect("svg");
    assert!(text.starts_with("<svg") && text.contains("|mu| = 1"));
    let bytes = std::fs::read(&png).expect("png");
    assert_eq!(&bytes[1..4], b"PNG");
    let again = m.to_svg().expect("svg");
    assert_eq!(again, text);
    let plot = LinePlot::new("lines", "f [Hz]", "|H|")
        .series(Series::line(
            "a",
            vec![(0.1, 1.0), (1.0, f64::NAN), (2.0, 0.5), (3.0, 0.2)],
        ))
        .series(Series::points("b", vec![(0.5, 2.0), (1.5, -1.0)]))
        .log_y(true)
        .size(400, 300);
    plot.write(&dir.path().join("lines")).expect("write");
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .expect("ls")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 4, "no temporary file left: {names:?}");
    let names_before = names.len() + 1;
    // Nothing to draw is an error, not an empty figure.
    let empty = LinePlot::new("empty", "x", "y").series(Series::line("n", vec![(1.0, f64::NAN)]));
    assert!(matches!(empty.to_svg(), Err(FigureError::Data { .. })));
    let wrong = map(vec![Some(1.0)]);
    assert!(matches!(wrong.to_svg(), Err(FigureError::Data { .. })));
    // A parent that is a file cannot be a directory.
    std::fs::write(dir.path().join("file"), b"").expect("write");
    let r = LinePlot::new("a", "x", "y")
        .series(Series::line("s", vec![(0.0, 1.0), (1.0, 2.0)]))
        .write(&dir.path().join("file/x"));
    assert!(matches!(r, Err(FigureError::Io { .. })), "{r:?}");
    assert_eq!(
        std::fs::read_dir(dir.path()).expect("ls").count(),
        names_before
    );
}
