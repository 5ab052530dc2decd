//! The README's tour runs as written: every line of its `mkdir -p scratch` block, in a
//! temporary copy of the repository's experiments, through the real binary.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &to.join(e.file_name()));
        } else {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

#[test]
fn every_command_of_the_readme_tour_runs() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let start = readme
        .find("```sh\nmkdir -p scratch\n")
        .expect("the tour block starts with `mkdir -p scratch`");
    let block = &readme[start + 6..];
    let block = &block[..block.find("```").expect("the block ends")];
    let lines: Vec<&str> = block.lines().filter(|l| !l.trim().is_empty()).collect();
    assert!(lines.len() > 10, "{lines:?}");
    let dir = tempfile::tempdir().unwrap();
    copy_dir(&root().join("experiments"), &dir.path().join("experiments"));
    for line in lines {
        let words: Vec<&str> = line.split_whitespace().collect();
        match words[0] {
            "mkdir" => std::fs::create_dir_all(dir.path().join(words[2])).unwrap(),
            "incal" => {
                // the tour has no quoting, brackets or pipes: words are arguments
                assert!(!line.contains(['"', '\'', '[', '|', '>']), "{line}");
                let out = Command::cargo_bin("incal")
                    .unwrap()
                    .current_dir(dir.path())
                    .env("RAYON_NUM_THREADS", "2")
                    .args(&words[1..])
                    .output()
                    .unwrap();
                assert!(
                    out.status.success(),
                    "`{line}` failed:\n{}",
                    String::from_utf8_lossy(&out.stderr)
                );
            }
            other => panic!("the tour has a command the test does not know: {other}"),
        }
    }
    assert!(dir.path().join("scratch/paper/table.md").exists());
    assert!(dir.path().join("scratch/sweep_noise/summary.md").exists());
}
