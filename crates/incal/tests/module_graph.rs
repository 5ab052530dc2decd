//! No module of a crate imports another module of the same crate that imports it back:
//! each crate's internal module graph is acyclic (a layering that `docs/ARCHITECTURE.md`
//! describes). The graph is read from the sources: every `crate::a::b` and `super::a` path
//! outside comments and `#[cfg(test)]` code is an edge to the deepest module it names.
//! Paths through the crate root's re-exports (`crate::Error`) are not edges: the root is
//! every module's parent.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The `.rs` files under `dir`.
fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a source file relative to `src` (`a/b.rs` and `a/b/mod.rs` are
/// `a::b`; `lib.rs` and `main.rs` are the root, empty).
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).expect("under src");
    let mut parts: Vec<String> = rel
        .iter()
        .map(|c| c.to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().expect("a file name");
    let stem = last.trim_end_matches(".rs").to_string();
    if !(stem == "mod" || ((stem == "lib" || stem == "main") && parts.is_empty())) {
        parts.push(stem);
    }
    parts
}

/// The code of a file without comments, string literals and `#[cfg(test)]` items from the
/// first one on (test modules are at the end of a file by the project's style).
fn code(text: &str) -> String {
    let text = match text.find("#[cfg(test)]") {
        Some(i) => &text[..i],
        None => text,
    };
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i..].starts_with(b"/*") {
            i += 2;
            while i + 1 < b.len() && !b[i..].starts_with(b"*/") {
                i += 1;
            }
            i += 2;
        } else if b[i] == b'"' && (i == 0 || b[i - 1] != b'\'') {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                if b[i] == b'\\' {
                    i += 1;
                }
                i += 1;
            }
            i += 1;
            out.push_str("\"\"");
        } else {
            out.push(b[i] as char);
            i += 1;
        }
    }
    out
}

fn ident_at(s: &[u8], mut i: usize) -> (String, usize) {
    let start = i;
    while i < s.len() && (s[i].is_ascii_alphanumeric() || s[i] == b'_') {
        i += 1;
    }
    (String::from_utf8_lossy(&s[start..i]).into_owned(), i)
}

/// Every path `head::a::b...` in `code` whose head is `crate` or `super`, as (head, rest);
/// a brace group right after the head (`crate::{a::X, b}`) gives one path per member.
fn paths(code: &str) -> Vec<(String, Vec<String>)> {
    let s = code.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < s.len() {
        let boundary = i == 0 || !(s[i - 1].is_ascii_alphanumeric() || s[i - 1] == b'_');
        let head = ["crate::", "super::"]
            .into_iter()
            .find(|h| boundary && s[i..].starts_with(h.as_bytes()));
        let Some(head) = head else {
            i += 1;
            continue;
        };
        let mut j = i + head.len();
        let mut prefix = Vec::new();
        loop {
            if s.get(j) == Some(&b'{') {
                // one level of braces: each member's leading path
                let end = s[j..]
                    .iter()
                    .position(|&c| c == b'}')
                    .map_or(s.len(), |p| j + p);
                let group = String::from_utf8_lossy(&s[j + 1..end]).into_owned();
                for member in group.split(',') {
                    let mut p = prefix.clone();
                    p.extend(
                        member
                            .trim()
                            .split("::")
                            .map(|x| x.trim().to_string())
                            .take_while(|x| !x.is_empty() && !x.contains(['{', ' '])),
                    );
                    out.push((head.trim_end_matches("::").to_string(), p));
                }
                j = end;
                break;
            }
            let (id, k) = ident_at(s, j);
            if id.is_empty() {
                out.push((head.trim_end_matches("::").to_string(), prefix.clone()));
                break;
            }
            prefix.push(id);
            j = k;
            if s[j..].starts_with(b"::") {
                j += 2;
            } else {
                out.push((head.trim_end_matches("::").to_string(), prefix.clone()));
                break;
            }
        }
        i = j.max(i + 1);
    }
    out
}

/// The module graph of one crate: module -> modules it imports.
fn graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    sources(src, &mut files);
    let modules: BTreeMap<String, (Vec<String>, PathBuf)> = files
        .iter()
        .map(|f| {
            let m = module_of(src, f);
            (m.join("::"), (m, f.clone()))
        })
        .collect();
    let mut g = BTreeMap::new();
    for (name, (module, file)) in &modules {
        let text = std::fs::read_to_string(file).expect("readable source");
        let mut edges = BTreeSet::new();
        for (head, rest) in paths(&code(&text)) {
            let target: Vec<String> = if head == "crate" {
                rest
            } else {
                let mut parent = module.clone();
                parent.pop();
                let ups = rest.iter().take_while(|x| *x == "super").count();
                for _ in 0..ups {
                    parent.pop();
                }
                parent.extend(rest.into_iter().skip(ups));
                parent
            };
            // the deepest module the path names
            for len in (1..=target.len()).rev() {
                let t = target[..len].join("::");
                if modules.contains_key(&t) {
                    let own = t == *name || name.starts_with(&format!("{t}::"));
                    if !own {
                        edges.insert(t);
                    }
                    break;
                }
            }
        }
        g.insert(name.clone(), edges);
    }
    g
}

/// The strongly connected components of more than one module (Tarjan).
fn cycles(g: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    struct State<'a> {
        g: &'a BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on: BTreeSet<&'a str>,
        next: usize,
        out: Vec<Vec<String>>,
    }
    fn visit<'a>(st: &mut State<'a>, v: &'a str) {
        st.index.insert(v, st.next);
        st.low.insert(v, st.next);
        st.next += 1;
        st.stack.push(v);
        st.on.insert(v);
        let g = st.g;
        for w in &g[v] {
            let w = w.as_str();
            if !st.index.contains_key(w) {
                visit(st, w);
                let lw = st.low[w];
                let lv = st.low.get_mut(v).expect("visited");
                *lv = (*lv).min(lw);
            } else if st.on.contains(w) {
                let iw = st.index[w];
                let lv = st.low.get_mut(v).expect("visited");
                *lv = (*lv).min(iw);
            }
        }
        if st.low[v] == st.index[v] {
            let mut comp = Vec::new();
            while let Some(w) = st.stack.pop() {
                st.on.remove(w);
                comp.push(w.to_string());
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                comp.sort();
                st.out.push(comp);
            }
        }
    }
    let mut st = State {
        g,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on: BTreeSet::new(),
        next: 0,
        out: Vec::new(),
    };
    for v in g.keys() {
        if !st.index.contains_key(v.as_str()) {
            visit(&mut st, v);
        }
    }
    st.out
}

#[test]
fn the_checker_finds_a_cycle_and_ignores_comments_and_tests() {
    let dir = std::env::temp_dir().join(format!("incal-module-graph-{}", std::process::id()));
    let src = dir.join("src");
    std::fs::create_dir_all(src.join("c")).unwrap();
    std::fs::write(src.join("lib.rs"), "mod a; mod b; mod c;").unwrap();
    std::fs::write(src.join("a.rs"), "use crate::b::X;\n// crate::c::Z\n").unwrap();
    std::fs::write(
        src.join("b.rs"),
        "use crate::{c::Y, a};\n#[cfg(test)]\nmod tests { use crate::c::d::W; }\n",
    )
    .unwrap();
    std::fs::write(
        src.join("c/mod.rs"),
        "pub mod d; const S: &str = \"crate::a\";",
    )
    .unwrap();
    std::fs::write(src.join("c/d.rs"), "use super::super::b::Q;").unwrap();
    let g = graph(&src);
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(g["a"], BTreeSet::from(["b".to_string()]));
    assert_eq!(g["b"], BTreeSet::from(["a".to_string(), "c".to_string()]));
    assert!(g["c"].is_empty(), "{:?}", g["c"]);
    assert_eq!(g["c::d"], BTreeSet::from(["b".to_string()]));
    assert_eq!(cycles(&g), vec![vec!["a".to_string(), "b".to_string()]]);
}

#[test]
fn no_crate_has_a_cycle_between_its_modules() {
    let crates = workspace().join("crates");
    let mut names: Vec<_> = std::fs::read_dir(&crates)
        .expect("crates/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.join("src").is_dir())
        .collect();
    names.sort();
    assert!(names.len() >= 10, "found only {names:?}");
    let mut found = Vec::new();
    for c in &names {
        for cycle in cycles(&graph(&c.join("src"))) {
            let crate_name = c.file_name().unwrap().to_string_lossy().into_owned();
            found.push(format!("{crate_name}: {}", cycle.join(" <-> ")));
        }
    }
    assert!(
        found.is_empty(),
        "module cycles (move the shared piece below both):\n{}",
        found.join("\n")
    );
}
