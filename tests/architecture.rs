//! Architecture rules of the repository, checked on every `cargo test`:
//!
//! 1. dependencies between modules of `src/` go one way: among the children of every module (the top-level
//!    modules of the crate, the submodules of `law`, …) the graph of `crate::…` and `super::…` references
//!    has no cycle;
//! 2. no date (`20NN-NN-NN`) in `src/`: code comments say what and why, never when;
//! 3. every Markdown file cited in `src/` comments, `docs/` and `README.md` exists in the repository;
//! 4. no absolute path of a development machine in any tracked text file.
//!
//! Each checker is a pure function on strings, tested below on planted examples so that a rule that cannot
//! fail would show up as a failing unit test.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

// ---------------------------------------------------------------------------------------------------------
// Source text without comments and literals

/// Rust source split into code (comments and string/char literals blanked out) and comment text.
struct Stripped {
    code: String,
    comments: String,
}

/// Blanks comments and literals out of Rust source (keeping newlines, so line numbers survive); the comment
/// text is kept apart for the citation check.
fn strip_rust(src: &str) -> Stripped {
    let c: Vec<char> = src.chars().collect();
    let mut code = String::with_capacity(src.len());
    let mut comments = String::new();
    let mut i = 0;
    let is_ident = |ch: char| ch.is_alphanumeric() || ch == '_';
    while i < c.len() {
        let ch = c[i];
        let next = c.get(i + 1).copied();
        if ch == '/' && next == Some('/') {
            while i < c.len() && c[i] != '\n' {
                comments.push(c[i]);
                i += 1;
            }
            comments.push('\n');
        } else if ch == '/' && next == Some('*') {
            let mut depth = 0usize;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                    continue;
                }
                if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                    continue;
                }
                comments.push(c[i]);
                if c[i] == '\n' {
                    code.push('\n');
                }
                i += 1;
            }
            comments.push('\n');
        } else if (ch == 'r' || (ch == 'b' && next == Some('r')))
            && (i == 0 || !is_ident(c[i - 1]))
            && {
                let mut j = i + if ch == 'b' { 2 } else { 1 };
                while c.get(j) == Some(&'#') {
                    j += 1;
                }
                c.get(j) == Some(&'"')
            }
        {
            // raw string r#"…"#
            let mut j = i + if ch == 'b' { 2 } else { 1 };
            let mut hashes = 0;
            while c[j] == '#' {
                hashes += 1;
                j += 1;
            }
            j += 1;
            loop {
                if j >= c.len() {
                    break;
                }
                if c[j] == '"' && (1..=hashes).all(|k| c.get(j + k) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                if c[j] == '\n' {
                    code.push('\n');
                }
                j += 1;
            }
            code.push_str("\"\"");
            i = j;
        } else if ch == '"' {
            let mut j = i + 1;
            while j < c.len() && c[j] != '"' {
                if c[j] == '\\' {
                    j += 1;
                }
                if c.get(j) == Some(&'\n') {
                    code.push('\n');
                }
                j += 1;
            }
            code.push_str("\"\"");
            i = j + 1;
        } else if ch == '\'' {
            // char literal or lifetime
            if next == Some('\\') {
                let mut j = i + 2;
                while j < c.len() && c[j] != '\'' {
                    j += 1;
                }
                code.push_str("' '");
                i = j + 1;
            } else if c.get(i + 2) == Some(&'\'') {
                code.push_str("' '");
                i += 3;
            } else {
                code.push('\'');
                i += 1;
            }
        } else {
            code.push(ch);
            i += 1;
        }
    }
    Stripped { code, comments }
}

// ---------------------------------------------------------------------------------------------------------
// Rule 1: the module graph

/// Module path of a source file relative to `src/` (`law/gbk/mod.rs` → `["law", "gbk"]`, `lib.rs` → `[]`).
fn module_of(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    let file = parts.pop().unwrap_or_default();
    let stem = file.trim_end_matches(".rs");
    if stem != "mod" && stem != "lib" && stem != "main" {
        parts.push(stem.to_string());
    }
    parts
}

fn is_ident_char(ch: char) -> bool {
    ch.is_alphanumeric() || ch == '_'
}

/// Reads `a::b::{c, d::e}` starting at `i` (just after a `crate::`/`super::` prefix), appending every full
/// path (relative to the prefix) to `out`.
fn read_paths(c: &[char], mut i: usize, prefix: &[String], out: &mut Vec<Vec<String>>) -> usize {
    let mut path = prefix.to_vec();
    loop {
        while i < c.len() && c[i].is_whitespace() {
            i += 1;
        }
        if i < c.len() && c[i] == '{' {
            i += 1;
            loop {
                i = read_paths(c, i, &path, out);
                while i < c.len() && c[i].is_whitespace() {
                    i += 1;
                }
                match c.get(i) {
                    Some(',') => i += 1,
                    Some('}') => {
                        i += 1;
                        return i;
                    }
                    _ => return i,
                }
                while i < c.len() && c[i].is_whitespace() {
                    i += 1;
                }
                if c.get(i) == Some(&'}') {
                    return i + 1;
                }
            }
        }
        let start = i;
        while i < c.len() && is_ident_char(c[i]) {
            i += 1;
        }
        if i > start {
            path.push(c[start..i].iter().collect());
        }
        if c.get(i) == Some(&':') && c.get(i + 1) == Some(&':') {
            i += 2;
        } else {
            out.push(path);
            return i;
        }
    }
}

/// Every module path a file refers to through `crate::…` or `super::…` (resolved against the file's own
/// module `here`, following inline `mod name { … }` blocks so that `super::` in a `mod tests` is the file).
fn references(code: &str, here: &[String]) -> Vec<Vec<String>> {
    let c: Vec<char> = code.chars().collect();
    let mut out = Vec::new();
    // stack of (module path, brace depth at which the inline module's block closes)
    let mut scopes: Vec<(Vec<String>, usize)> = vec![(here.to_vec(), usize::MAX)];
    let mut depth = 0usize;
    let mut pending_mod: Option<String> = None;
    let mut i = 0;
    while i < c.len() {
        let ch = c[i];
        if ch == '{' {
            depth += 1;
            if let Some(name) = pending_mod.take() {
                let mut m = scopes.last().unwrap().0.clone();
                m.push(name);
                scopes.push((m, depth));
            }
            i += 1;
            continue;
        }
        if ch == '}' {
            if scopes.last().unwrap().1 == depth {
                scopes.pop();
            }
            depth = depth.saturating_sub(1);
            i += 1;
            continue;
        }
        if ch == ';' {
            pending_mod = None;
        }
        if is_ident_char(ch) && (i == 0 || !is_ident_char(c[i - 1])) {
            let start = i;
            while i < c.len() && is_ident_char(c[i]) {
                i += 1;
            }
            let word: String = c[start..i].iter().collect();
            let current = &scopes.last().unwrap().0;
            if word == "mod" {
                let mut j = i;
                while j < c.len() && c[j].is_whitespace() {
                    j += 1;
                }
                let s = j;
                while j < c.len() && is_ident_char(c[j]) {
                    j += 1;
                }
                pending_mod = Some(c[s..j].iter().collect());
                i = j;
                continue;
            }
            if (word == "crate" || word == "super")
                && c.get(i) == Some(&':')
                && c.get(i + 1) == Some(&':')
            {
                let mut base: Vec<String> = if word == "crate" {
                    Vec::new()
                } else {
                    let mut b = current.clone();
                    b.pop();
                    b
                };
                let mut j = i + 2;
                // super::super::…
                while word == "super" && c[j..].starts_with(&['s', 'u', 'p', 'e', 'r', ':', ':']) {
                    base.pop();
                    j += 7;
                }
                i = read_paths(&c, j, &base, &mut out);
            }
            continue;
        }
        i += 1;
    }
    out
}

/// Dependency edges between sibling modules: for a reference from module `from` to path `to` (resolved to
/// the longest known module prefix), the edge joins the two children of their deepest common ancestor.
/// References to one's own ancestors or descendants are not edges (a parent re-exports its children).
fn sibling_edges(
    modules: &BTreeSet<Vec<String>>,
    refs: &[(Vec<String>, Vec<String>)],
) -> BTreeSet<(Vec<String>, Vec<String>)> {
    let mut edges = BTreeSet::new();
    for (from, to) in refs {
        let mut target = to.clone();
        while !target.is_empty() && !modules.contains(&target) {
            target.pop();
        }
        let common = from.iter().zip(&target).take_while(|(a, b)| a == b).count();
        if common == from.len() || common == target.len() {
            continue;
        }
        edges.insert((from[..=common].to_vec(), target[..=common].to_vec()));
    }
    edges
}

/// A cycle in a directed graph, as the list of its nodes (first repeated at the end), if there is one.
fn find_cycle(edges: &BTreeSet<(Vec<String>, Vec<String>)>) -> Option<Vec<Vec<String>>> {
    let mut adj: BTreeMap<&Vec<String>, Vec<&Vec<String>>> = BTreeMap::new();
    for (a, b) in edges {
        adj.entry(a).or_default().push(b);
    }
    // 0 = unvisited, 1 = on the stack, 2 = done
    let mut state: BTreeMap<&Vec<String>, u8> = BTreeMap::new();
    fn visit<'a>(
        n: &'a Vec<String>,
        adj: &BTreeMap<&'a Vec<String>, Vec<&'a Vec<String>>>,
        state: &mut BTreeMap<&'a Vec<String>, u8>,
        stack: &mut Vec<&'a Vec<String>>,
    ) -> Option<Vec<Vec<String>>> {
        state.insert(n, 1);
        stack.push(n);
        for &m in adj.get(n).map(|v| v.as_slice()).unwrap_or(&[]) {
            match state.get(m).copied().unwrap_or(0) {
                1 => {
                    let pos = stack.iter().position(|&s| s == m).unwrap();
                    let mut cycle: Vec<Vec<String>> =
                        stack[pos..].iter().map(|s| (*s).clone()).collect();
                    cycle.push(m.clone());
                    return Some(cycle);
                }
                0 => {
                    if let Some(c) = visit(m, adj, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(n, 2);
        None
    }
    let nodes: Vec<&Vec<String>> = adj.keys().copied().collect();
    for n in nodes {
        if state.get(n).copied().unwrap_or(0) == 0 {
            let mut stack = Vec::new();
            if let Some(c) = visit(n, &adj, &mut state, &mut stack) {
                return Some(c);
            }
        }
    }
    None
}

fn show(m: &[String]) -> String {
    if m.is_empty() {
        "crate".into()
    } else {
        m.join("::")
    }
}

/// The cycles (each as `a -> b -> a`) in a crate given as `(file path relative to src/, source)` pairs:
/// one cycle is found, its closing edge set aside, and the search repeated, so every cycle shows up.
fn module_cycles(files: &[(PathBuf, String)]) -> Vec<String> {
    let modules: BTreeSet<Vec<String>> = files.iter().map(|(p, _)| module_of(p)).collect();
    let mut refs = Vec::new();
    for (p, src) in files {
        let here = module_of(p);
        for r in references(&strip_rust(src).code, &here) {
            refs.push((here.clone(), r));
        }
    }
    let mut edges = sibling_edges(&modules, &refs);
    let mut cycles = Vec::new();
    while let Some(c) = find_cycle(&edges) {
        edges.remove(&(c[c.len() - 2].clone(), c[c.len() - 1].clone()));
        cycles.push(c.iter().map(|m| show(m)).collect::<Vec<_>>().join(" -> "));
    }
    cycles
}

/// The first cycle [`module_cycles`] finds, if any.
fn module_cycle(files: &[(PathBuf, String)]) -> Option<String> {
    module_cycles(files).into_iter().next()
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// `src/` as `(path relative to src/, source)`, without the binary's `main.rs` (its own crate).
fn src_files() -> Vec<(PathBuf, String)> {
    let src = repo().join("src");
    let mut paths = Vec::new();
    rust_files(&src, &mut paths);
    paths
        .into_iter()
        .filter(|p| p != &src.join("main.rs"))
        .map(|p| {
            let text = fs::read_to_string(&p).unwrap();
            (p.strip_prefix(&src).unwrap().to_path_buf(), text)
        })
        .collect()
}

#[test]
fn no_import_cycle_in_src() {
    let files = src_files();
    assert!(files.len() > 20, "found only {} files in src/", files.len());
    let cycles = module_cycles(&files);
    assert!(
        cycles.is_empty(),
        "import cycles in src/:\n{}",
        cycles.join("\n")
    );
}

fn file(path: &str, src: &str) -> (PathBuf, String) {
    (PathBuf::from(path), src.to_string())
}

#[test]
fn cycle_checker_finds_planted_cycles() {
    // a ↔ b through crate:: paths, one in a use group
    let files = [
        file("lib.rs", "pub mod a; pub mod b;"),
        file("a.rs", "use crate::{b::Thing, c};"),
        file("b.rs", "fn f() { crate::a::g(); }"),
    ];
    assert_eq!(module_cycle(&files).as_deref(), Some("a -> b -> a"));
    // law::spec ↔ law::gbk through super:: in a submodule's file
    let files = [
        file("law/mod.rs", "pub mod gbk; pub mod spec;"),
        file("law/spec.rs", "use super::gbk::params::minimum_stiffness;"),
        file("law/gbk/mod.rs", "pub mod params;"),
        file(
            "law/gbk/params.rs",
            "use crate::law::spec::{CohesiveSpec, LawKind};",
        ),
    ];
    assert_eq!(
        module_cycle(&files).as_deref(),
        Some("law::gbk -> law::spec -> law::gbk")
    );
    // a three-module cycle
    let files = [
        file("a.rs", "use crate::b::X;"),
        file("b.rs", "use crate::c::Y;"),
        file("c.rs", "use crate::a::Z;"),
    ];
    assert_eq!(module_cycle(&files).as_deref(), Some("a -> b -> c -> a"));
}

#[test]
fn cycle_checker_accepts_one_way_and_ignores_comments_strings_and_tests_scope() {
    let files = [
        file("lib.rs", "pub mod a; pub mod b;"),
        // `super::*` in an inline test module is the file itself, not its parent
        file(
            "a.rs",
            "use crate::b::X;\n#[cfg(test)]\nmod tests {\n    use super::*;\n}\n",
        ),
        // a doc link, a comment and a string naming `crate::a` are no dependency
        file(
            "b.rs",
            "//! See [`crate::a::f`].\n/* crate::a::g */\nconst S: &str = \"crate::a::h\";\nlet c = 'x';\nfn f<'a>(x: &'a str) {}\nconst R: &str = r#\"crate::a\"#;",
        ),
        // parent → child and child → parent (re-exports) are not sibling edges
        file("law/mod.rs", "pub use self::gbk::X; use crate::law::gbk::Y;"),
        file("law/gbk.rs", "use super::X; use crate::law::Z;"),
    ];
    assert_eq!(module_cycle(&files), None);
}

// ---------------------------------------------------------------------------------------------------------
// Rule 2: no dates in src/

/// `(line, date)` of every `20NN-NN-NN` in `text`.
fn dates(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let b = line.as_bytes();
        for i in 0..b.len().saturating_sub(9) {
            let w = &b[i..i + 10];
            let digit = |k: usize| w[k].is_ascii_digit();
            if w[0] == b'2'
                && w[1] == b'0'
                && digit(2)
                && digit(3)
                && w[4] == b'-'
                && digit(5)
                && digit(6)
                && w[7] == b'-'
                && digit(8)
                && digit(9)
            {
                out.push((n + 1, String::from_utf8_lossy(w).into_owned()));
            }
        }
    }
    out
}

#[test]
fn no_date_in_src() {
    let mut found = Vec::new();
    let mut paths = Vec::new();
    rust_files(&repo().join("src"), &mut paths);
    for p in paths {
        for (line, date) in dates(&fs::read_to_string(&p).unwrap()) {
            found.push(format!("src/{}:{line}: {date}", rel(&p, "src")));
        }
    }
    assert!(found.is_empty(), "dates in src/:\n{}", found.join("\n"));
}

#[test]
fn date_checker_finds_planted_dates() {
    assert_eq!(
        dates("// ok\n/// measured on 2026-12-15 on the 2-core machine\n"),
        vec![(2, "2026-12-15".to_string())]
    );
    assert!(dates("let x = 2026; // 20-26-12, 1.2e-10, 202-12-150").is_empty());
}

fn rel(p: &Path, base: &str) -> String {
    p.strip_prefix(repo().join(base))
        .unwrap_or(p)
        .display()
        .to_string()
}

// ---------------------------------------------------------------------------------------------------------
// Rule 3: cited Markdown files exist

/// Every `….md` file name cited in `text` (not the tail of a URL).
fn md_citations(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let name_char = |ch: char| ch.is_ascii_alphanumeric() || "_./-".contains(ch);
    for (n, line) in text.lines().enumerate() {
        let c: Vec<char> = line.chars().collect();
        let mut i = 0;
        while i < c.len() {
            if !name_char(c[i]) {
                i += 1;
                continue;
            }
            let start = i;
            while i < c.len() && name_char(c[i]) {
                i += 1;
            }
            let mut word: String = c[start..i].iter().collect();
            while word.ends_with('.') {
                word.pop();
            }
            let url = start > 0 && c[start - 1] == ':' || word.starts_with("//");
            if !url && word.ends_with(".md") && word.len() > 3 {
                out.push((n + 1, word));
            }
        }
    }
    out
}

/// Whether a cited file exists: relative to the citing file's directory or to the repository root.
fn citation_exists(root: &Path, citing_dir: &Path, cited: &str) -> bool {
    root.join(citing_dir).join(cited).is_file() || root.join(cited).is_file()
}

/// `file:line: cited` for every citation in `(path relative to root, text)` that does not resolve.
fn missing_citations(root: &Path, files: &[(PathBuf, String)]) -> Vec<String> {
    let mut missing = Vec::new();
    for (path, text) in files {
        let dir = path.parent().unwrap_or(Path::new(""));
        for (line, cited) in md_citations(text) {
            if !citation_exists(root, dir, &cited) {
                missing.push(format!("{}:{line}: {cited}", path.display()));
            }
        }
    }
    missing
}

fn tracked_files() -> Vec<PathBuf> {
    let out = Command::new("git")
        .args(["ls-files", "-z"])
        .current_dir(repo())
        .output()
        .expect("tests/architecture.rs needs git to list the tracked files");
    assert!(out.status.success(), "git ls-files failed");
    String::from_utf8(out.stdout)
        .unwrap()
        .split('\0')
        .filter(|s| !s.is_empty())
        .map(PathBuf::from)
        .collect()
}

#[test]
fn cited_markdown_files_exist() {
    let root = repo();
    let mut files = Vec::new();
    let mut rs = Vec::new();
    rust_files(&root.join("src"), &mut rs);
    for p in rs {
        // in src/ only comments cite; string literals name files czfem writes
        let text = strip_rust(&fs::read_to_string(&p).unwrap()).comments;
        files.push((p.strip_prefix(&root).unwrap().to_path_buf(), text));
    }
    for p in tracked_files() {
        let is_doc = p.starts_with("docs") && p.extension().is_some_and(|e| e == "md");
        // case files, tests, examples and validation scripts cite too (comments and messages); this file
        // is left out because its checker tests plant missing names on purpose
        let elsewhere = ["cases", "tests", "examples", "validation"]
            .iter()
            .any(|d| p.starts_with(d))
            && p.extension()
                .is_some_and(|e| ["toml", "rs", "py", "md"].iter().any(|x| e == *x))
            && p != Path::new("tests/architecture.rs");
        if is_doc || elsewhere || p == Path::new("README.md") {
            files.push((p.clone(), fs::read_to_string(root.join(&p)).unwrap()));
        }
    }
    let missing = missing_citations(&root, &files);
    assert!(
        missing.is_empty(),
        "cited Markdown files missing from the repository:\n{}",
        missing.join("\n")
    );
}

#[test]
fn citation_checker_finds_planted_missing_files() {
    let root = repo();
    let files = [
        file(
            "src/law/gbk/mod.rs",
            "// the guard of no_such_note.md §3, see docs/cohesive_law.md\n",
        ),
        file(
            "docs/x.md",
            "see [notes](notes_not_here.md), [law](cohesive_law.md), README.md and\n\
             https://github.com/o/r/blob/main/NOT_HERE.md",
        ),
    ];
    assert_eq!(
        missing_citations(&root, &files),
        vec![
            "src/law/gbk/mod.rs:1: no_such_note.md".to_string(),
            "docs/x.md:1: notes_not_here.md".to_string(),
        ]
    );
}

// ---------------------------------------------------------------------------------------------------------
// Rule 4: no machine paths

/// Machine directories that must not appear in committed files (built here so this file does not name them).
fn machine_dirs() -> Vec<String> {
    ["work", "root", "home"]
        .iter()
        .map(|d| format!("/{d}/"))
        .collect()
}

/// Tracked files allowed to contain a machine directory, each with its reason. Empty: none needs one.
const MACHINE_PATH_EXCEPTIONS: &[(&str, &str)] = &[];

/// `(line, needle)` of every machine path in `text`.
fn machine_paths(text: &str) -> Vec<(usize, String)> {
    let dirs = machine_dirs();
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        for d in &dirs {
            if line.contains(d.as_str()) {
                out.push((n + 1, d.clone()));
            }
        }
    }
    out
}

#[test]
fn no_machine_path_in_tracked_files() {
    let root = repo();
    let mut found = Vec::new();
    for p in tracked_files() {
        let name = p.to_string_lossy();
        if MACHINE_PATH_EXCEPTIONS.iter().any(|(f, _)| *f == name) {
            continue;
        }
        let bytes = fs::read(root.join(&p)).unwrap();
        // binary files (meshes in binary format, PNG figures) hold no text to check
        let Ok(text) = String::from_utf8(bytes) else {
            continue;
        };
        if text.contains('\0') {
            continue;
        }
        for (line, dir) in machine_paths(&text) {
            found.push(format!("{name}:{line}: {dir}"));
        }
    }
    assert!(
        found.is_empty(),
        "machine paths in tracked files:\n{}",
        found.join("\n")
    );
}

#[test]
fn machine_path_checker_finds_planted_paths() {
    let dirs = machine_dirs();
    let planted = format!(
        "run_dir,step\n{}x/runs/a,1\nok /tmp-like /workshop\n",
        dirs[0]
    );
    assert_eq!(machine_paths(&planted), vec![(2, dirs[0].clone())]);
    let home = format!("see {}me/src", dirs[2]);
    assert_eq!(machine_paths(&home), vec![(1, dirs[2].clone())]);
    assert!(machine_paths("cargo run -- run cases/brazilian.toml --out runs/disc").is_empty());
}
