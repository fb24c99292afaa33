//! The checks of the command line's argument values (`carbody::cli`):
//! ranges `START:END:COUNT`, a number or a range of the air spring's
//! frequencies and amplitudes, bounded counts with their estimates, and
//! numbers in shortest form in the messages.

use carbody::cli::{
    airspring_values as values, bounded, parse_range, positive, CliError, MAX_RANGE_COUNT,
    MAX_ROWS, MAX_STEPS,
};

#[test]
fn ranges_are_inclusive_and_exact_at_the_ends() {
    let r = parse_range("0.5:2.5:5", "--f").expect("range");
    assert_eq!(r, vec![0.5, 1.0, 1.5, 2.0, 2.5]);
    assert_eq!(parse_range("3:7:1", "--f").expect("one"), vec![3.0]);
    let down = parse_range("1:-1:3", "--f").expect("down");
    assert_eq!(down, vec![1.0, 0.0, -1.0]);
    let r = parse_range("0.1:0.7:7", "--f").expect("range");
    assert_eq!(r.last(), Some(&0.7));
    for bad in [
        "1:2",
        "1:2:3:4",
        "a:2:3",
        "1:b:3",
        "1:2:0",
        "1:2:-1",
        "1:2:2.5",
        "1:1:3",
        "inf:2:3",
        "NaN:2:3",
        "",
        "0:0.01:100001",
        "0:0.01:100000000000",
    ] {
        let e = parse_range(bad, "--f");
        assert!(
            matches!(&e, Err(CliError::BadInput(m)) if m.contains("`--f`")),
            "{bad}: {e:?}"
        );
    }
    let e = parse_range("0:0.01:100000000000", "--amplitude-m");
    assert!(
        matches!(&e, Err(CliError::BadInput(m)) if m.contains("above the limit of 100000")),
        "{e:?}"
    );
    assert_eq!(
        parse_range("0:1:100000", "--f").map(|v| v.len()).ok(),
        Some(MAX_RANGE_COUNT)
    );
}

#[test]
fn counts_are_bounded_with_the_limit_and_an_estimate() {
    assert!(bounded("steps", 1e9, MAX_STEPS, 0.0).is_ok());
    let e = bounded(
        "time steps (`--duration-s` / `--dt-s`)",
        1e12,
        MAX_STEPS,
        0.0,
    );
    assert!(
        matches!(&e, Err(CliError::BadInput(m)) if m.contains("1e12 requested") && m.contains("limit of 1e9")),
        "{e:?}"
    );
    let e = bounded("rows", 3e6, MAX_ROWS, 200.0);
    assert!(
        matches!(&e, Err(CliError::BadInput(m)) if m.contains("about 1 GB")),
        "{e:?}"
    );
    assert!(bounded("rows", f64::INFINITY, MAX_ROWS, 8.0).is_err());
}

#[test]
fn messages_give_numbers_in_shortest_form() {
    let e = positive("--dt-s", -1e-300);
    assert!(
        matches!(&e, Err(CliError::BadInput(m)) if m.ends_with("got -1e-300")),
        "{e:?}"
    );
}

#[test]
fn values_take_a_number_or_a_range() {
    assert_eq!(values("2", "--f", false).ok(), Some(vec![2.0]));
    assert_eq!(
        values("1:3:3", "--f", false).ok(),
        Some(vec![1.0, 2.0, 3.0])
    );
    let log = values("0.1:10:3", "--f", true).unwrap_or_default();
    assert_eq!(log.len(), 3);
    assert!((log[1] - 1.0).abs() < 1e-12 && log[0] == 0.1 && log[2] == 10.0);
    for bad in ["0", "-1", "x", "0:1:3", "1:2", "inf"] {
        assert!(
            matches!(values(bad, "--f", false), Err(CliError::BadInput(_))),
            "{bad}"
        );
    }
}
