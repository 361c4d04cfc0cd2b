//! The house rules, checked on the tree itself: files of a crate import each other without
//! cycles, no source file grows past ~600 lines without saying why at its top, nothing refers to
//! notes outside the repository or to a tracker's issue numbers, and every file that
//! ARCHITECTURE.md names exists.
//!
//! The import graph is read from the source text (`use crate::…`, `use super::…`, and paths
//! written inline), which is what a reader follows; `mod` declarations are not imports.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The tree to check: this checkout, or another one named by `ILLUM_HOUSE_ROOT` (to see what
/// these checks say about an older commit's tree).
fn root() -> PathBuf {
    std::env::var_os("ILLUM_HOUSE_ROOT")
        .map_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")), PathBuf::from)
}

/// Files below `dir` (recursively) whose name ends with one of `exts`, skipping build output,
/// fuzzing corpora and version control.
fn files(dir: &Path, exts: &[&str], out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<_> = entries.flatten().map(|e| e.path()).collect();
    entries.sort();
    for p in entries {
        let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if p.is_dir() {
            if !matches!(
                name,
                "target" | ".git" | "corpus" | "artifacts" | "node_modules"
            ) {
                files(&p, exts, out);
            }
        } else if exts.iter().any(|e| name.ends_with(e)) {
            out.push(p);
        }
    }
}

fn rel(p: &Path) -> String {
    p.strip_prefix(root())
        .unwrap_or(p)
        .to_string_lossy()
        .into_owned()
}

/// The source directories of the workspace's crates: (name, directory, root file).
fn crates() -> Vec<(String, PathBuf, PathBuf)> {
    let mut out = Vec::new();
    let Ok(entries) = std::fs::read_dir(root().join("crates")) else {
        return out;
    };
    let mut dirs: Vec<_> = entries.flatten().map(|e| e.path()).collect();
    dirs.sort();
    for d in dirs {
        let name = d.file_name().unwrap().to_string_lossy().into_owned();
        let src = if d.join("src").is_dir() {
            d.join("src")
        } else {
            d.clone()
        };
        let lib = ["lib.rs", "main.rs"]
            .iter()
            .map(|f| src.join(f))
            .find(|p| p.is_file());
        if let Some(lib) = lib {
            out.push((name, src, lib));
        }
    }
    out
}

/// Source text with comments and string literals blanked out (so paths in docs do not count).
fn code_only(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i..].starts_with(b"/*") {
            let mut depth = 0;
            while i < b.len() {
                if b[i..].starts_with(b"/*") {
                    depth += 1;
                    i += 2;
                } else if b[i..].starts_with(b"*/") {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
        } else if b[i] == b'"' {
            // A raw string r#"…"# would fool this; the crates use none in import-like positions.
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else if b[i] == b'\'' && i + 2 < b.len() && (b[i + 2] == b'\'' || b[i + 1] == b'\\') {
            // A char literal ('x', '\n', '\''); lifetimes ('a) have no closing quote here.
            let end = text[i + 1..].find('\'').map_or(b.len(), |e| i + 2 + e);
            let end = if b[i + 1] == b'\\' {
                text[i + 3..].find('\'').map_or(b.len(), |e| i + 4 + e)
            } else {
                end
            };
            out.push_str("' '");
            i = end;
        } else {
            let c = text[i..].chars().next().unwrap();
            out.push(c);
            i += c.len_utf8();
        }
    }
    out
}

/// Expands `a::{b, c::{d, e}}` into `a::b`, `a::c::d`, `a::c::e`.
fn expand_use(tree: &str, prefix: &str, out: &mut Vec<String>) {
    let tree = tree.trim();
    if let Some(open) = tree.find('{') {
        let head = tree[..open].trim().trim_end_matches("::");
        let close = tree.rfind('}').unwrap_or(tree.len());
        let inner = &tree[open + 1..close];
        let mut depth = 0;
        let mut start = 0;
        let base = join(prefix, head);
        for (i, c) in inner.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    expand_use(&inner[start..i], &base, out);
                    start = i + 1;
                }
                _ => {}
            }
        }
        expand_use(&inner[start..], &base, out);
    } else {
        let path = tree.split(" as ").next().unwrap_or("").trim();
        if !path.is_empty() {
            out.push(join(prefix, path));
        }
    }
}

fn join(a: &str, b: &str) -> String {
    match (a.is_empty(), b.is_empty()) {
        (true, _) => b.to_string(),
        (_, true) => a.to_string(),
        _ => format!("{a}::{b}"),
    }
}

/// Byte ranges of the inline modules (`mod tests { … }`) of a file.
fn inline_modules(code: &str) -> Vec<(usize, usize)> {
    let b = code.as_bytes();
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(p) = find_word(&code[from..], "mod") {
        let at = from + p;
        from = at + 3;
        let rest = &code[at + 3..];
        let name_len = rest
            .trim_start()
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .unwrap_or(0);
        let ws = rest.len() - rest.trim_start().len();
        let after = rest[ws + name_len..].trim_start();
        if name_len == 0 || !after.starts_with('{') {
            continue;
        }
        let open = at + 3 + (rest.len() - after.len());
        let mut depth = 0;
        for (i, &c) in b.iter().enumerate().skip(open) {
            match c {
                b'{' => depth += 1,
                b'}' => {
                    depth -= 1;
                    if depth == 0 {
                        out.push((open, i));
                        break;
                    }
                }
                _ => {}
            }
        }
    }
    out
}

/// Every path a file mentions that may name one of its crate's modules, as written, with the
/// number of inline modules it stands in (their `super::` stays inside the file).
fn paths_in(code: &str) -> Vec<(String, usize)> {
    let inline = inline_modules(code);
    let depth_at = |pos: usize| inline.iter().filter(|(a, b)| *a < pos && pos < *b).count();
    let mut found: Vec<(String, usize)> = Vec::new();
    let mut out = Vec::new();
    // `use` statements (with their brace groups).
    let mut rest = code;
    while let Some(pos) = find_word(rest, "use") {
        let after = &rest[pos + 3..];
        let Some(end) = after.find(';') else { break };
        let stmt = after[..end].trim();
        // Every `use`: those naming another crate resolve to nothing below.
        let at = code.len() - rest.len() + pos;
        expand_use(stmt, "", &mut out);
        found.extend(out.drain(..).map(|p| (p, depth_at(at))));
        rest = &after[end..];
    }
    // Paths written inline (`crate::a::f()`, and `a::f()` for a child module `a`, which
    // `resolve` keeps only when `a` is one).
    let bytes = code.as_bytes();
    let mut from = 0;
    while let Some(p) = code[from..].find("::") {
        let at = from + p;
        from = at + 2;
        let start = code[..at]
            .rfind(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .map_or(0, |s| s + 1);
        if start == at || (start >= 1 && bytes[start - 1] == b':') {
            continue;
        }
        let head = &code[start..at];
        if matches!(head, "crate" | "super" | "self") {
            continue; // read below, with their whole path
        }
        let end = code[at + 2..]
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == ':'))
            .map_or(code.len(), |e| at + 2 + e);
        if code[start..end].ends_with("::") {
            continue;
        }
        found.push((code[start..end].to_string(), depth_at(start)));
    }
    for start in ["crate::", "super::", "self::"] {
        let mut from = 0;
        while let Some(p) = code[from..].find(start) {
            let at = from + p;
            from = at + start.len();
            if at > 0 && (bytes[at - 1].is_ascii_alphanumeric() || bytes[at - 1] == b'_') {
                continue;
            }
            if at > 0 && bytes[at - 1] == b':' {
                continue; // `super::super::x` is read from its first segment
            }
            let end = code[at..]
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == ':'))
                .map_or(code.len(), |e| at + e);
            if code[at..end].ends_with("::") {
                continue; // `super::{a, b}`: a group, read with its `use` statement
            }
            found.push((code[at..end].to_string(), depth_at(at)));
        }
    }
    found
}

fn find_word(s: &str, w: &str) -> Option<usize> {
    let b = s.as_bytes();
    let mut from = 0;
    while let Some(p) = s[from..].find(w) {
        let at = from + p;
        let before = at == 0 || !(b[at - 1].is_ascii_alphanumeric() || b[at - 1] == b'_');
        let after = b
            .get(at + w.len())
            .is_none_or(|c| c.is_ascii_whitespace() || *c == b'{');
        if before && after {
            return Some(at);
        }
        from = at + w.len();
    }
    None
}

/// Module path of a file (`a/b.rs` and `a/b/mod.rs` → ["a", "b"]; the root file → []).
fn module_of(src: &Path, lib: &Path, file: &Path) -> Vec<String> {
    if file == lib {
        return Vec::new();
    }
    let r = file.strip_prefix(src).unwrap();
    let mut parts: Vec<String> = r
        .iter()
        .map(|c| c.to_string_lossy().trim_end_matches(".rs").to_string())
        .collect();
    if parts.last().is_some_and(|p| p == "mod") {
        parts.pop();
    }
    parts
}

/// `pub use` re-exports of each module: module → (name → the path it re-exports, as written).
type Reexports = BTreeMap<Vec<String>, BTreeMap<String, String>>;

/// Resolves a path written in module `here` to the file of the module that defines the item it
/// names: the deepest module it names, following `pub use` re-exports (`crate::Ray` and
/// `super::Triangle` lead to the files that define them, not to the file that re-exports them).
fn resolve(
    path: &str,
    inline_depth: usize,
    here: &[String],
    modules: &BTreeMap<Vec<String>, PathBuf>,
    reexports: &Reexports,
    hops: u32,
) -> Option<PathBuf> {
    let mut segs: Vec<&str> = path.split("::").filter(|s| !s.is_empty()).collect();
    // Inside `mod tests { … }` the first `super` is the file's own module.
    for _ in 0..inline_depth {
        match segs.first().copied() {
            Some("super") => {
                segs[0] = "self";
                if segs.get(1) == Some(&"super") {
                    segs.remove(0);
                }
            }
            Some("crate") => break,
            _ => return None,
        }
    }
    let mut base: Vec<String> = match segs.first().copied() {
        Some("crate") => Vec::new(),
        Some("super") => {
            let mut b = here.to_vec();
            while segs.first() == Some(&"super") {
                b.pop();
                segs.remove(0);
            }
            segs.insert(0, "super");
            b
        }
        Some("self") => here.to_vec(),
        Some(first) => {
            // A path relative to this module: only a child module counts.
            let mut child = here.to_vec();
            child.push(first.to_string());
            if !modules.contains_key(&child) {
                return None;
            }
            segs.insert(0, "self");
            here.to_vec()
        }
        None => return None,
    };
    segs.remove(0);
    for s in segs {
        let mut child = base.clone();
        child.push(s.to_string());
        if modules.contains_key(&child) {
            base = child;
            continue;
        }
        // Not a module: an item of `base`, defined there or re-exported from elsewhere.
        if hops < 8
            && let Some(target) = reexports.get(&base).and_then(|r| r.get(s))
        {
            return resolve(target, 0, &base, modules, reexports, hops + 1)
                .or_else(|| modules.get(&base).cloned());
        }
        break;
    }
    modules.get(&base).cloned()
}

/// `pub use a::b::{X, Y};` in a module: X → "a::b::X", Y → "a::b::Y" (paths as written there).
fn module_reexports(code: &str) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    let mut rest = code;
    while let Some(pos) = rest.find("pub use ") {
        let after = &rest[pos + 8..];
        let Some(end) = after.find(';') else { break };
        let mut paths = Vec::new();
        expand_use(&after[..end], "", &mut paths);
        for p in paths {
            let full = after[..end].contains(" as ");
            let name = p.rsplit("::").next().unwrap_or("").to_string();
            if !full && !name.is_empty() && name != "*" && name != "self" {
                out.insert(name, p);
            }
        }
        rest = &after[end..];
    }
    out
}

/// File-level import edges of one crate.
fn import_graph(src: &Path, lib: &Path) -> BTreeMap<PathBuf, BTreeSet<PathBuf>> {
    let mut all = Vec::new();
    files(src, &[".rs"], &mut all);
    let modules: BTreeMap<Vec<String>, PathBuf> = all
        .iter()
        .map(|f| (module_of(src, lib, f), f.clone()))
        .collect();
    let reexports: Reexports = all
        .iter()
        .map(|f| {
            let code = code_only(&std::fs::read_to_string(f).unwrap());
            (module_of(src, lib, f), module_reexports(&code))
        })
        .collect();
    let mut graph = BTreeMap::new();
    for f in &all {
        let code = code_only(&std::fs::read_to_string(f).unwrap());
        let here = module_of(src, lib, f);
        let mut edges = BTreeSet::new();
        for (p, inline) in paths_in(&code) {
            if let Some(target) = resolve(&p, inline, &here, &modules, &reexports, 0)
                && &target != f
            {
                edges.insert(target);
            }
        }
        graph.insert(f.clone(), edges);
    }
    graph
}

/// One cycle of the graph, if any (depth-first search).
fn find_cycle(graph: &BTreeMap<PathBuf, BTreeSet<PathBuf>>) -> Option<Vec<PathBuf>> {
    fn visit(
        n: &PathBuf,
        graph: &BTreeMap<PathBuf, BTreeSet<PathBuf>>,
        state: &mut BTreeMap<PathBuf, u8>,
        stack: &mut Vec<PathBuf>,
    ) -> Option<Vec<PathBuf>> {
        state.insert(n.clone(), 1);
        stack.push(n.clone());
        for m in graph.get(n).into_iter().flatten() {
            match state.get(m).copied().unwrap_or(0) {
                1 => {
                    let start = stack.iter().position(|s| s == m).unwrap();
                    let mut c = stack[start..].to_vec();
                    c.push(m.clone());
                    return Some(c);
                }
                0 => {
                    if let Some(c) = visit(m, graph, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(n.clone(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for n in graph.keys() {
        if state.get(n).copied().unwrap_or(0) == 0
            && let Some(c) = visit(n, graph, &mut state, &mut Vec::new())
        {
            return Some(c);
        }
    }
    None
}

#[test]
fn the_cycle_finder_finds_a_cycle_through_a_reexport_and_none_in_a_tree() {
    let dir = std::env::temp_dir().join(format!("illum-house-{}", std::process::id()));
    let src = dir.join("src");
    std::fs::create_dir_all(src.join("a")).unwrap();
    std::fs::write(
        src.join("lib.rs"),
        "mod a; mod b; pub use b::Thing;\n// crate::a::x in a comment is no import\n",
    )
    .unwrap();
    std::fs::write(src.join("a/mod.rs"), "mod c;\nuse crate::Thing;\n").unwrap();
    std::fs::write(
        src.join("a/c.rs"),
        "fn f() { let s = \"crate::b\"; super::super::b::g(); }\n",
    )
    .unwrap();
    std::fs::write(src.join("b.rs"), "pub struct Thing;\npub fn g() {}\n").unwrap();
    let lib = src.join("lib.rs");
    let g = import_graph(&src, &lib);
    assert_eq!(
        g[&src.join("a/mod.rs")],
        BTreeSet::from([src.join("b.rs")]),
        "a re-export at the root resolves to the module that defines the name"
    );
    assert_eq!(g[&src.join("a/c.rs")], BTreeSet::from([src.join("b.rs")]));
    assert!(
        g[&lib].contains(&src.join("b.rs")),
        "pub use at the root imports"
    );
    assert_eq!(find_cycle(&g), None);
    // Now b uses a: a → b → a.
    std::fs::write(
        src.join("b.rs"),
        "use crate::a::{self as m};\npub struct Thing;\npub fn g() {}\n",
    )
    .unwrap();
    let g = import_graph(&src, &lib);
    let c = find_cycle(&g).expect("a ↔ b is a cycle");
    assert!(c.contains(&src.join("a/mod.rs")) && c.contains(&src.join("b.rs")));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn no_file_of_a_crate_imports_a_file_that_imports_it_back() {
    let mut found = Vec::new();
    for (name, src, lib) in crates() {
        let graph = import_graph(&src, &lib);
        if let Some(c) = find_cycle(&graph) {
            let names: Vec<String> = c.iter().map(|p| rel(p)).collect();
            found.push(format!("{name}: {}", names.join(" → ")));
        }
    }
    assert!(found.is_empty(), "import cycles:\n{}", found.join("\n"));
}

/// What a file over the limit must say at its top (within its first five lines).
const LONG_FILE_MARK: &str = "Longer than 600 lines because";

#[test]
fn no_source_file_passes_600_lines_without_a_reason_at_its_top() {
    let mut long = Vec::new();
    for (_, src, _) in crates() {
        let mut all = Vec::new();
        files(&src, &[".rs"], &mut all);
        for f in all {
            let text = std::fs::read_to_string(&f).unwrap();
            let lines = text.lines().count();
            let reason = text.lines().take(5).any(|l| l.contains(LONG_FILE_MARK));
            if lines > 600 && !reason {
                long.push(format!("{} ({lines} lines)", rel(&f)));
            }
        }
    }
    assert!(
        long.is_empty(),
        "files over 600 lines without a `{LONG_FILE_MARK} …` line at the top:\n{}",
        long.join("\n")
    );
}

/// Tracked-looking text files of the repository (sources, docs, scripts, scenes).
fn repo_text_files() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for d in [
        "crates", "tests", "benches", "docs", "scripts", "scenes", "fuzz", ".ci",
    ] {
        files(
            &root().join(d),
            &[".rs", ".md", ".toml", ".sh", ".py", ".html", ""],
            &mut out,
        );
    }
    for f in ["README.md", "ARCHITECTURE.md", "Cargo.toml"] {
        out.push(root().join(f));
    }
    out.retain(|p| {
        p.is_file()
            && std::fs::read(p).is_ok_and(|b| !b.contains(&0) && b.len() < 4 << 20)
            && !p.ends_with("tests/house.rs")
    });
    out
}

/// Names of notes that exist outside the repository; the repository's own `docs/` copies may be
/// named as `docs/NAME`.
const OUTSIDE_NOTES: [&str; 6] = [
    "obvhs.md",
    "robustness.md",
    "anchors.md",
    "path-tracing.md",
    "dependencies.md",
    "lecture-phong-lighting",
];

#[test]
fn nothing_refers_to_notes_outside_the_repository_or_to_tracker_issue_numbers() {
    let mut bad = Vec::new();
    for f in repo_text_files() {
        let text = std::fs::read_to_string(&f).unwrap_or_default();
        for (i, line) in text.lines().enumerate() {
            let lower = line.to_lowercase();
            let mut why = None;
            // Spelled in two pieces so that this file does not match its own check.
            let outside = [["..", "/shared"].concat(), ["shared", "/notes"].concat()];
            if outside.iter().any(|o| lower.contains(o.as_str())) {
                why = Some("a path outside the repository");
            }
            for note in OUTSIDE_NOTES {
                let mut from = 0;
                while let Some(p) = lower[from..].find(note) {
                    let at = from + p;
                    from = at + note.len();
                    let in_docs = lower[..at].ends_with("docs/")
                        || (f.starts_with(root().join("docs")) && lower[..at].ends_with("]("))
                        || (f.starts_with(root().join("docs"))
                            && root().join("docs").join(note).is_file());
                    if !in_docs {
                        why = Some("a note that is not in the repository");
                    }
                }
            }
            if tracker_number(&lower) {
                why = Some("an issue-tracker number");
            }
            if let Some(why) = why {
                bad.push(format!("{}:{}: {why}: {}", rel(&f), i + 1, line.trim()));
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

/// "issue 13", "issue #8", "issues 4-7", "(#12)": references to a tracker a clone does not have.
fn tracker_number(lower: &str) -> bool {
    let b = lower.as_bytes();
    for word in ["issue ", "issues ", "issue #", "task #"] {
        let mut from = 0;
        while let Some(p) = lower[from..].find(word) {
            let at = from + p + word.len();
            from = at;
            let rest = lower[at..].trim_start_matches('#');
            if rest.starts_with(|c: char| c.is_ascii_digit()) {
                return true;
            }
        }
    }
    for (i, w) in b.windows(3).enumerate() {
        if w[0] == b'(' && w[1] == b'#' && w[2].is_ascii_digit() {
            let _ = i;
            return true;
        }
    }
    false
}

#[test]
fn the_tracker_number_check_knows_what_to_flag() {
    assert!(tracker_number("fixed in issue 13"));
    assert!(tracker_number("see issue #8 for"));
    assert!(tracker_number("the plan (#12) said"));
    assert!(!tracker_number("an issue with 3 parts"));
    assert!(!tracker_number("color = #ff0000, #[derive]"));
}

#[test]
fn every_file_architecture_md_names_exists() {
    let text = std::fs::read_to_string(root().join("ARCHITECTURE.md")).unwrap();
    let mut all = Vec::new();
    files(
        &root(),
        &[".rs", ".md", ".toml", ".pov", ".obj", ".mtl", ".py", ""],
        &mut all,
    );
    let all: Vec<String> = all.iter().map(|p| rel(p)).collect();
    let mut missing = Vec::new();
    let mut named = 0;
    for token in text.split(|c: char| c.is_whitespace() || "`()[],;:*|".contains(c)) {
        let token = token.trim_end_matches(['.', '—']);
        let is_file = [".rs", ".md", ".toml", ".pov", ".obj"]
            .iter()
            .any(|e| token.ends_with(e))
            && !token.starts_with('.')
            && !token.starts_with("*.")
            && !token.contains("::");
        let is_dir = token.ends_with('/') && token.len() > 1 && !token.starts_with("http");
        if !(is_file || is_dir) {
            continue;
        }
        named += 1;
        let t = token.trim_end_matches('/');
        let found = all.iter().any(|f| {
            f == t
                || f.ends_with(&format!("/{t}"))
                || (is_dir && (f.starts_with(&format!("{t}/")) || f.contains(&format!("/{t}/"))))
        });
        if !found {
            missing.push(token.to_string());
        }
    }
    assert!(named > 20, "ARCHITECTURE.md names only {named} files");
    assert!(
        missing.is_empty(),
        "ARCHITECTURE.md names files that do not exist: {missing:?}"
    );
}
