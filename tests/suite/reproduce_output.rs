//! The reproduction's output directory and report (`carbody::reproduce`):
//! a foreign directory is refused unless forced, the lock of a live run
//! refuses a second one and a stale lock is taken over, tables render as
//! Markdown, and numbers keep their significant digits.

use carbody::reproduce::{
    prepare_dir, process_alive, sig, DirLock, ReproduceError, Table, LOCK, MARKER,
};

#[test]
fn a_foreign_directory_is_refused_unless_forced() {
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::write(dir.path().join("thesis.tex"), b"mine").expect("write");
    let err = prepare_dir(dir.path(), false).expect_err("refused");
    assert!(matches!(err, ReproduceError::NotOurs { .. }));
    assert!(!dir.path().join(MARKER).exists());
    prepare_dir(dir.path(), true).expect("forced");
    assert!(dir.path().join(MARKER).exists());
    // Once marked, a rerun is allowed.
    prepare_dir(dir.path(), false).expect("ours");
}

#[test]
fn a_second_run_is_refused_while_the_first_holds_the_lock() {
    let dir = tempfile::tempdir().expect("tempdir");
    let lock = DirLock::acquire(dir.path()).expect("first");
    let err = DirLock::acquire(dir.path()).expect_err("second");
    assert!(
        matches!(&err, ReproduceError::Locked { pid, .. } if *pid == std::process::id()),
        "{err}"
    );
    assert!(err.to_string().contains("another `carbody reproduce`"));
    drop(lock);
    assert!(!dir.path().join(LOCK).exists(), "removed at the end");
    let again = DirLock::acquire(dir.path()).expect("free again");
    drop(again);
}

#[test]
fn a_stale_lock_of_an_ended_process_is_taken_over() {
    let dir = tempfile::tempdir().expect("tempdir");
    // The id of a process that has ended (and been waited for).
    let mut child = std::process::Command::new("true").spawn().expect("spawn");
    let pid = child.id();
    child.wait().expect("wait");
    std::fs::write(dir.path().join(LOCK), format!("{pid}\n")).expect("write");
    if process_alive(pid) {
        // The id was reused at once (or no `/proc`): nothing to test.
        return;
    }
    let lock = DirLock::acquire(dir.path()).expect("stale lock taken over");
    let text = std::fs::read_to_string(dir.path().join(LOCK)).expect("read");
    assert_eq!(text.trim(), std::process::id().to_string());
    drop(lock);
    // A directory with only a lock left is not foreign.
    std::fs::write(dir.path().join(LOCK), b"1\n").expect("write");
    prepare_dir(dir.path(), false).expect("a lock alone is ours");
}

#[test]
fn tables_render_as_markdown_with_escaped_cells() {
    let mut t = Table::new("PD | Floquet", &["a", "b"]);
    t.row(vec!["1".into(), "x|y".into()]);
    assert_eq!(
        t.markdown(),
        "\n### PD \\| Floquet\n\n| a | b |\n|---|---|\n| 1 | x\\|y |\n"
    );
}

#[test]
fn significant_digits() {
    assert_eq!(sig(0.0031234, 2), "0.0031");
    assert_eq!(sig(28.74, 3), "28.7");
    assert_eq!(sig(574365.2, 4), "574365");
    assert_eq!(sig(2.15e-30, 3), "2.15e-30");
}
