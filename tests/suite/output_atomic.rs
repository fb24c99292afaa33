//! Output files written atomically (`carbody::output::write_atomic`):
//! replaced whole, parent directories created, and nothing left behind
//! when the target cannot be written.

use carbody::output::write_atomic;

#[test]
fn writes_and_replaces() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = dir.path().join("a.csv");
    write_atomic(&p, b"one").expect("write");
    write_atomic(&p, b"two").expect("rewrite");
    assert_eq!(std::fs::read(&p).expect("read"), b"two");
    let left: Vec<_> = std::fs::read_dir(dir.path()).expect("ls").collect();
    assert_eq!(left.len(), 1, "no temporary file left");
}

#[test]
fn a_missing_directory_is_created() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = dir.path().join("new/dir/a.csv");
    write_atomic(&p, b"x").expect("write");
    assert_eq!(std::fs::read(&p).expect("read"), b"x");
}

#[test]
fn an_unwritable_target_is_an_error_and_leaves_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    // The target's parent is a file, so no directory can be made.
    let blocker = dir.path().join("file");
    std::fs::write(&blocker, b"x").expect("write");
    assert!(write_atomic(&blocker.join("a.csv"), b"y").is_err());
    let left: Vec<_> = std::fs::read_dir(dir.path()).expect("ls").collect();
    assert_eq!(left.len(), 1);
}
