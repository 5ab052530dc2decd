//! Every shell command in the docs stays true: each fenced `sh` / `bash` / `console` block of
//! README.md, docs/, results/README.md, scripts/cluster/README.md, python/ and the crates'
//! READMEs is read line by line, and
//! - an `incal SUB ...` line (also `cargo run --release -- SUB ...`) names a subcommand of
//!   the real binary, and every `--flag` it uses is in that subcommand's `--help`;
//! - a `cargo ... -p CRATE [--example E | --bench B | --test T]` line names a crate of the
//!   workspace and a file of it that exists;
//! - every repository path a line reads (`experiments/...`, `scripts/...`, ...) exists
//!   (outputs, after `--out`, and placeholders in capitals excepted).
//!
//! The README's tour is also run as written (`readme_tour.rs`); the other blocks need a
//! cluster, pip or minutes of benchmarks, so their commands are checked, not run.

use assert_cmd::Command;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn docs() -> Vec<PathBuf> {
    let r = root();
    let mut v = vec![
        r.join("README.md"),
        r.join("results/README.md"),
        r.join("scripts/cluster/README.md"),
    ];
    for dir in ["docs", "crates", "python"] {
        let mut stack = vec![r.join(dir)];
        while let Some(d) = stack.pop() {
            let Ok(entries) = std::fs::read_dir(&d) else {
                continue;
            };
            for e in entries.flatten() {
                let p = e.path();
                let name = e.file_name().to_string_lossy().into_owned();
                if p.is_dir() {
                    // the docs, the crates' READMEs and the Python package's, not build output
                    if !matches!(name.as_str(), "target" | "src" | "tests" | ".venv") {
                        stack.push(p);
                    }
                } else if name.ends_with(".md") {
                    v.push(p);
                }
            }
        }
    }
    v.retain(|p| p.exists());
    v.sort();
    v
}

/// The shell lines of a Markdown text: (line number, command), continuation lines joined
/// and comments cut.
fn shell_lines(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut in_block = false;
    let mut pending: Option<(usize, String)> = None;
    for (i, line) in text.lines().enumerate() {
        let t = line.trim_start();
        if let Some(lang) = t.strip_prefix("```") {
            in_block = !in_block && matches!(lang.trim(), "sh" | "bash" | "console" | "shell");
            continue;
        }
        if !in_block {
            continue;
        }
        let code = match t.find(" #") {
            Some(k) => &t[..k],
            None if t.starts_with('#') => "",
            None => t,
        };
        let code = code.trim().trim_start_matches("$ ");
        let (start, mut acc) = pending.take().unwrap_or((i + 1, String::new()));
        match code.strip_suffix('\\') {
            Some(head) => {
                acc.push_str(head);
                acc.push(' ');
                pending = Some((start, acc));
            }
            None => {
                acc.push_str(code);
                let words: Vec<&str> = acc.split_whitespace().collect();
                if !words.is_empty() {
                    out.push((start, words.join(" ")));
                }
            }
        }
    }
    out
}

/// The commands quoted inline outside the blocks: code spans that start with `incal ` or
/// `cargo `.
fn inline_commands(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut in_block = false;
    for (i, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            in_block = !in_block;
            continue;
        }
        if in_block {
            continue;
        }
        for (k, span) in line.split('`').enumerate() {
            if k % 2 == 1 && (span.starts_with("incal ") || span.starts_with("cargo ")) {
                out.push((i + 1, span.split_whitespace().collect::<Vec<_>>().join(" ")));
            }
        }
    }
    out
}

fn is_placeholder(word: &str) -> bool {
    word.contains('$')
        || word.contains("...")
        || word.contains('<')
        || word.split(['/', '.', '_', '-']).any(|p| {
            p.len() >= 2
                && p.chars()
                    .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit())
        })
}

/// Repository paths a command reads.
fn paths_read(words: &[&str]) -> Vec<String> {
    const TOP: [&str; 8] = [
        "experiments/",
        "scripts/",
        "crates/",
        "results/",
        "data/",
        "python/",
        "docs/",
        "examples/",
    ];
    let mut v = Vec::new();
    for (k, w) in words.iter().enumerate() {
        if k > 0 && words[k - 1] == "--out" {
            continue;
        }
        let w = w.trim_matches(|c| matches!(c, '[' | ']' | '"' | '\'' | '(' | ')' | '`'));
        let w = w.rsplit('=').next().unwrap_or(w);
        let w = w.strip_prefix("./").unwrap_or(w);
        if TOP.iter().any(|t| w.starts_with(t)) && !is_placeholder(w) {
            v.push(w.to_string());
        }
    }
    v
}

struct Cli {
    help: BTreeMap<String, String>,
}

impl Cli {
    fn help(&mut self, sub: &str) -> Option<&str> {
        if !self.help.contains_key(sub) {
            let out = Command::cargo_bin("incal")
                .unwrap()
                .args([sub, "--help"])
                .output()
                .unwrap();
            if !out.status.success() {
                return None;
            }
            self.help.insert(
                sub.into(),
                String::from_utf8_lossy(&out.stdout).into_owned(),
            );
        }
        self.help.get(sub).map(String::as_str)
    }
}

fn check_incal(cli: &mut Cli, words: &[&str]) -> Result<(), String> {
    let Some(sub) = words.first() else {
        return Ok(());
    };
    if sub.starts_with(['<', '-']) || is_placeholder(sub) {
        return Ok(());
    }
    let help = cli
        .help(sub)
        .ok_or_else(|| format!("`incal {sub}` is not a subcommand"))?
        .to_string();
    for w in &words[1..] {
        let w = w.trim_matches(|c| matches!(c, '[' | ']'));
        if let Some(flag) = w.strip_prefix("--") {
            let flag = flag.split('=').next().unwrap_or(flag);
            if flag.is_empty() {
                continue;
            }
            let shown = format!("--{flag}");
            let found = help.match_indices(&shown).any(|(i, _)| {
                let after = help[i + shown.len()..].chars().next();
                !after.is_some_and(|c| c.is_ascii_alphanumeric() || c == '-')
            });
            if !found {
                return Err(format!("`incal {sub}` has no flag {shown}"));
            }
        }
    }
    Ok(())
}

fn check_cargo(words: &[&str]) -> Result<(), String> {
    let arg = |name: &str| {
        words
            .iter()
            .position(|w| *w == name)
            .and_then(|i| words.get(i + 1).copied())
    };
    let Some(krate) = arg("-p") else {
        return Ok(());
    };
    let dir = root().join("crates").join(krate);
    if !dir.join("Cargo.toml").exists() {
        return Err(format!("no crate `{krate}` (crates/{krate}/Cargo.toml)"));
    }
    for (flag, sub) in [
        ("--example", "examples"),
        ("--bench", "benches"),
        ("--test", "tests"),
    ] {
        if let Some(name) = arg(flag) {
            let file = dir.join(sub).join(format!("{name}.rs"));
            if !file.exists() && !dir.join(sub).join(name).join("main.rs").exists() {
                return Err(format!("crate `{krate}` has no {sub}/{name}.rs"));
            }
        }
    }
    Ok(())
}

#[test]
fn every_shell_command_in_the_docs_names_real_subcommands_flags_and_files() {
    let mut cli = Cli {
        help: BTreeMap::new(),
    };
    let mut problems = Vec::new();
    let mut checked = 0;
    for doc in docs() {
        let text = std::fs::read_to_string(&doc).unwrap();
        let rel = doc
            .strip_prefix(root())
            .unwrap_or(&doc)
            .display()
            .to_string();
        let mut lines = shell_lines(&text);
        lines.extend(inline_commands(&text));
        for (line, cmd) in lines {
            let words: Vec<&str> = cmd.split_whitespace().collect();
            let mut result = Ok(());
            // `a && b`: each part
            for part in words.split(|w| *w == "&&" || *w == "|" || *w == ";") {
                if result.is_err() || part.is_empty() {
                    continue;
                }
                let r = match part[0] {
                    "incal" => check_incal(&mut cli, &part[1..]),
                    "cargo" => check_cargo(part).and_then(|()| {
                        match part.iter().position(|w| *w == "--") {
                            Some(i) if part.contains(&"run") && !part.contains(&"-p") => {
                                check_incal(&mut cli, &part[i + 1..])
                            }
                            _ => Ok(()),
                        }
                    }),
                    _ => Ok(()),
                };
                result = r.and_then(|()| {
                    for p in paths_read(part) {
                        if !root().join(&p).exists() {
                            return Err(format!("{p} does not exist"));
                        }
                    }
                    Ok(())
                });
            }
            checked += 1;
            if let Err(e) = result {
                problems.push(format!("{rel}:{line}: `{cmd}`: {e}"));
            }
        }
    }
    assert!(checked > 40, "only {checked} commands found");
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn the_checks_catch_a_wrong_flag_file_and_crate() {
    let mut cli = Cli {
        help: BTreeMap::new(),
    };
    assert!(
        check_incal(
            &mut cli,
            &["sweep", "experiments/paper.toml", "--trials", "3"]
        )
        .is_ok()
    );
    assert!(check_incal(&mut cli, &["sweep", "--trial", "3"]).is_err());
    assert!(check_incal(&mut cli, &["sweeps"]).is_err());
    assert!(check_cargo(&["cargo", "bench", "-p", "harness", "--bench", "trial"]).is_ok());
    assert!(check_cargo(&["cargo", "bench", "-p", "incal", "--bench", "trial"]).is_err());
    assert!(check_cargo(&["cargo", "run", "-p", "nope"]).is_err());
    let lines = shell_lines("```sh\nincal a \\\n  --b c   # note\n```\n```text\nincal x\n```\n");
    assert_eq!(lines, vec![(2, "incal a --b c".to_string())]);
    assert_eq!(
        inline_commands("run `cargo bench -p x` or `incal` and `incal y --z`\n"),
        vec![
            (1, "cargo bench -p x".to_string()),
            (1, "incal y --z".to_string())
        ]
    );
    assert_eq!(
        paths_read(&[
            "incal",
            "x",
            "experiments/a.toml",
            "--out",
            "results/b",
            "DIR/EXP.toml"
        ]),
        vec!["experiments/a.toml".to_string()]
    );
}
