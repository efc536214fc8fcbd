//! The shape of `src/`: no cycles among the library's top-level modules,
//! none among the files of any module folder (its parent file, `mod.rs`
//! or `x.rs` for `x/`, is the driver on top: no child uses it), the files
//! of `record/` layered one way, the agent knows no simulator, and no file
//! is too long to see whole.
//!
//! What went wrong before: `config` imported the agent's and the
//! world's configs while both took their range checks from `config`;
//! `agent/goals.rs` implemented its goal image for `sim::ChangeMap`; `diff`,
//! `replay` and `record` took the record comparison and the report helpers
//! from each other; `record` and `export` called each other. Nothing failed,
//! but no module could be read (or tested, or replaced) without the others.
//!
//! A reference is a path in code (comments, doc links and string literals
//! do not count) that names another top-level module: `crate::x::...`,
//! `crate::{x::..., y}`, a root re-export such as `crate::Error` (resolved
//! through `src/lib.rs`'s `pub use` lines), or a `super::` chain that climbs
//! to the crate root. A folder (`src/agent/`) is one module. The binary
//! (`src/main.rs`, `src/cli/`) is left out: it reaches the library only as
//! `cgrail::`, from above.
//!
//! Inside a module folder the same is asked of its files
//! ([`folder_graph`]), `src/cli/` included: issue #31 found children that
//! took their types from the parent that calls them
//! (`record/assemble/*.rs` used `super::Assembly`, `record/scan/parse.rs`
//! `super::{DATA_END_LEN, Guess, ...}`), so no file could be read first;
//! what they share now lies in a leaf file that both import.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The longest a file in `src/` may be, in lines.
const MAX_LINES: usize = 700;

/// Every `.rs` file under `dir`, sorted.
fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// `text` with comments, string literals and char literals blanked out
/// (replaced by spaces, newlines kept, so byte offsets and line numbers
/// stay where they were).
fn code_only(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = b.to_vec();
    let blank = |out: &mut Vec<u8>, from: usize, to: usize| {
        for c in &mut out[from..to] {
            if *c != b'\n' {
                *c = b' ';
            }
        }
    };
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'/' if b.get(i + 1) == Some(&b'/') => {
                let end = text[i..].find('\n').map_or(b.len(), |n| i + n);
                blank(&mut out, i, end);
                i = end;
            }
            b'/' if b.get(i + 1) == Some(&b'*') => {
                let (mut depth, mut j) = (1, i + 2);
                while j < b.len() && depth > 0 {
                    if b[j] == b'/' && b.get(j + 1) == Some(&b'*') {
                        depth += 1;
                        j += 2;
                    } else if b[j] == b'*' && b.get(j + 1) == Some(&b'/') {
                        depth -= 1;
                        j += 2;
                    } else {
                        j += 1;
                    }
                }
                blank(&mut out, i, j);
                i = j;
            }
            b'r' if (b.get(i + 1) == Some(&b'"') || b.get(i + 1) == Some(&b'#'))
                && (i == 0
                    || !is_ident(b[i - 1])
                    || (b[i - 1] == b'b' && (i < 2 || !is_ident(b[i - 2])))) =>
            {
                // A raw string r"..." or r#"..."#.
                let hashes = b[i + 1..].iter().take_while(|&&c| c == b'#').count();
                if b.get(i + 1 + hashes) != Some(&b'"') {
                    i += 1;
                    continue;
                }
                let close = format!("\"{}", "#".repeat(hashes));
                let start = i + 2 + hashes;
                let end = text[start..]
                    .find(&close)
                    .map_or(b.len(), |n| start + n + close.len());
                blank(&mut out, i, end);
                i = end;
            }
            b'"' => {
                let mut j = i + 1;
                while j < b.len() && b[j] != b'"' {
                    j += if b[j] == b'\\' { 2 } else { 1 };
                }
                blank(&mut out, i, (j + 1).min(b.len()));
                i = j + 1;
            }
            b'\'' => {
                // A char literal ('x', '\n', '\u{1F600}'), or a lifetime.
                let end = if b.get(i + 1) == Some(&b'\\') {
                    text[i + 2..].find('\'').map(|n| i + 2 + n + 1)
                } else {
                    let c = text[i + 1..].chars().next().map_or(0, char::len_utf8);
                    (b.get(i + 1 + c) == Some(&b'\'')).then_some(i + 2 + c)
                };
                match end {
                    Some(e) => {
                        blank(&mut out, i, e);
                        i = e;
                    }
                    None => i += 1,
                }
            }
            _ => i += 1,
        }
    }
    String::from_utf8(out).unwrap()
}

fn is_ident(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

fn ident_at(s: &str, i: usize) -> &str {
    let n = s[i..].bytes().take_while(|&c| is_ident(c)).count();
    &s[i..i + n]
}

fn skip_ws(s: &str, mut i: usize) -> usize {
    while s.as_bytes().get(i).is_some_and(|c| c.is_ascii_whitespace()) {
        i += 1;
    }
    i
}

/// The first segments of the paths in a `{...}` group that starts at `i`
/// (just after `{`): `{a::X, b, c::{D, E}}` gives `a`, `b`, `c`.
fn group_heads(s: &str, mut i: usize) -> Vec<String> {
    let mut heads = Vec::new();
    let mut depth = 1;
    let mut expect_head = true;
    while i < s.len() && depth > 0 {
        let c = s.as_bytes()[i];
        match c {
            b'{' => depth += 1,
            b'}' => depth -= 1,
            b',' if depth == 1 => expect_head = true,
            _ if is_ident(c) && expect_head && depth == 1 => {
                let id = ident_at(s, i);
                heads.push(id.to_string());
                expect_head = false;
                i += id.len();
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    heads
}

/// The module depth of a file below the crate root: `src/x.rs` and
/// `src/x/mod.rs` are 1, `src/x/y.rs` 2.
fn file_depth(rel: &Path) -> usize {
    let n = rel.components().count();
    if rel.file_name().is_some_and(|f| f == "mod.rs") {
        n - 1
    } else {
        n
    }
}

/// The names that code in `text` (a file at module depth `depth`) reaches
/// at the crate root, with the line of each: the segment after `crate::`
/// (each head of a `crate::{...}` group), and the segment after a
/// `super::` chain that climbs to the root (inline `mod x { ... }` blocks
/// count as one level each).
fn root_references(text: &str, depth: usize) -> Vec<(String, usize)> {
    references_under(text, depth, &[])
}

/// As [`root_references`], inside the folder module whose path below the
/// crate root is `under` (`["record"]` for `src/record/`), for a file at
/// module depth `depth` below that folder: the segment after
/// `crate::record::` and after a `super::` chain that climbs exactly to
/// the folder.
fn references_under(text: &str, depth: usize, under: &[&str]) -> Vec<(String, usize)> {
    let s = code_only(text);
    let b = s.as_bytes();
    let line_of = |i: usize| s[..i].bytes().filter(|&c| c == b'\n').count() + 1;
    let mut refs = Vec::new();
    let mut braces = 0usize;
    // Brace depths at which inline modules opened.
    let mut inline: Vec<usize> = Vec::new();
    let mut pending_mod = false;
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c == b'{' {
            braces += 1;
            if pending_mod {
                inline.push(braces);
                pending_mod = false;
            }
            i += 1;
            continue;
        }
        if c == b'}' {
            if inline.last() == Some(&braces) {
                inline.pop();
            }
            braces = braces.saturating_sub(1);
            i += 1;
            continue;
        }
        if c == b';' {
            pending_mod = false;
        }
        if !is_ident(c) || (i > 0 && (is_ident(b[i - 1]) || b[i - 1] == b'$')) {
            i += 1;
            continue;
        }
        let id = ident_at(&s, i);
        let after = skip_ws(&s, i + id.len());
        let path_follows = s[after..].starts_with("::");
        match id {
            "mod" => pending_mod = true,
            "crate" if path_follows => {
                let mut j = skip_ws(&s, after + 2);
                let mut inside = true;
                for seg in under {
                    let k = skip_ws(&s, j + seg.len());
                    if ident_at(&s, j) != *seg || !s[k..].starts_with("::") {
                        inside = false;
                        break;
                    }
                    j = skip_ws(&s, k + 2);
                }
                if !inside {
                    i = j.max(i + id.len());
                    continue;
                }
                if b.get(j) == Some(&b'{') {
                    for h in group_heads(&s, j + 1) {
                        refs.push((h, line_of(i)));
                    }
                } else {
                    refs.push((ident_at(&s, j).to_string(), line_of(i)));
                }
            }
            "super" if path_follows => {
                let mut ups = 1;
                let mut j = skip_ws(&s, after + 2);
                while ident_at(&s, j) == "super" {
                    let k = skip_ws(&s, j + 5);
                    if !s[k..].starts_with("::") {
                        break;
                    }
                    ups += 1;
                    j = skip_ws(&s, k + 2);
                }
                let up = depth + inline.len();
                if ups == up || (under.is_empty() && ups > up) {
                    if b.get(j) == Some(&b'{') {
                        for h in group_heads(&s, j + 1) {
                            refs.push((h, line_of(i)));
                        }
                    } else {
                        refs.push((ident_at(&s, j).to_string(), line_of(i)));
                    }
                }
                i = j;
                continue;
            }
            _ => {}
        }
        i += id.len();
    }
    refs
}

/// Root re-exports of `src/lib.rs`: `pub use config::Config;` maps
/// `Config` to `config`.
fn root_reexports(lib: &str) -> BTreeMap<String, String> {
    let mut map = BTreeMap::new();
    for statement in code_only(lib).split(';') {
        let Some(at) = statement.rfind("pub use ") else {
            continue;
        };
        let rest = statement[at + "pub use ".len()..].trim();
        let rest = rest.trim_end_matches(';');
        let Some((module, items)) = rest.split_once("::") else {
            continue;
        };
        let items = items.trim_start_matches('{').trim_end_matches('}');
        for item in items.split(',') {
            let name = item.split(" as ").last().unwrap().trim();
            if !name.is_empty() {
                map.insert(name.to_string(), module.trim().to_string());
            }
        }
    }
    map
}

/// An edge of the module graph, with where it was first seen.
type Graph = BTreeMap<String, BTreeMap<String, String>>;

/// The module graph of the library in `src` (see the module doc).
fn module_graph(src: &Path) -> Graph {
    let lib = std::fs::read_to_string(src.join("lib.rs")).unwrap();
    let reexports = root_reexports(&lib);
    let mut tops = BTreeSet::new();
    for e in std::fs::read_dir(src).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_stem().unwrap().to_string_lossy().to_string();
        if p.is_dir() || p.extension().is_some_and(|x| x == "rs") {
            tops.insert(name);
        }
    }
    let mut graph = Graph::new();
    for path in rust_files(src) {
        let rel = path.strip_prefix(src).unwrap();
        let top = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy()
            .trim_end_matches(".rs")
            .to_string();
        if top == "main" || top == "cli" || top == "lib" {
            continue;
        }
        graph.entry(top.clone()).or_default();
        let text = std::fs::read_to_string(&path).unwrap();
        for (name, line) in root_references(&text, file_depth(rel)) {
            let target = if tops.contains(&name) {
                name.clone()
            } else if let Some(m) = reexports.get(&name) {
                m.clone()
            } else {
                panic!(
                    "src/{}:{line}: `{name}` at the crate root is neither a module nor a \
                     re-export of src/lib.rs; teach tests/modules.rs what it is",
                    rel.display()
                );
            };
            if target != top {
                graph
                    .entry(top.clone())
                    .or_default()
                    .entry(target)
                    .or_insert_with(|| format!("src/{}:{line}", rel.display()));
            }
        }
    }
    graph
}

/// Every module folder below `src` (`src/record/`, `src/record/scan/`,
/// `src/cli/`, ...), as its module path (`["record", "scan"]`), sorted.
fn module_folders(src: &Path) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut stack = vec![Vec::<String>::new()];
    while let Some(path) = stack.pop() {
        let dir = path.iter().fold(src.to_path_buf(), |d, s| d.join(s));
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                let mut sub = path.clone();
                sub.push(p.file_name().unwrap().to_string_lossy().to_string());
                out.push(sub.clone());
                stack.push(sub);
            }
        }
    }
    out.sort();
    out
}

/// The file that declares the folder module `dir`: `dir/mod.rs`, or
/// `dir.rs` beside it.
fn parent_file(dir: &Path) -> PathBuf {
    let inside = dir.join("mod.rs");
    if inside.exists() {
        inside
    } else {
        dir.with_extension("rs")
    }
}

/// The node of a folder graph that stands for the folder's parent file:
/// `mod.rs`, or `scan.rs` for `src/record/scan.rs` (the children's nodes
/// are their names, without `.rs`, so none is the same).
fn parent_node(dir: &Path) -> String {
    parent_file(dir)
        .file_name()
        .unwrap()
        .to_string_lossy()
        .to_string()
}

/// The names that a file at module depth `depth` below a folder re-exports
/// from the folder's own children (`pub use super::damage::{Damage, X}` in
/// `src/record/reader.rs`, `pub use reader::{..}` in `src/record/mod.rs`,
/// at depth 0), each with the child it comes from; a re-export from
/// anywhere else maps to `None`.
fn child_reexports(
    text: &str,
    depth: usize,
    under: &[String],
    children: &BTreeSet<String>,
) -> BTreeMap<String, Option<String>> {
    let crate_path: String = std::iter::once("crate".to_string())
        .chain(under.iter().cloned())
        .map(|s| s + "::")
        .collect();
    let ups = "super::".repeat(depth);
    reexport_sources(text)
        .into_iter()
        .map(|(name, from)| {
            let rest = if let Some(r) = from.strip_prefix(crate_path.as_str()) {
                Some(r)
            } else if depth > 0 {
                from.strip_prefix(ups.as_str())
            } else {
                Some(from.strip_prefix("self::").unwrap_or(&from))
            };
            let head = rest.and_then(|r| r.split("::").next()).map(str::to_string);
            (name, head.filter(|h| children.contains(h)))
        })
        .collect()
}

/// Each name a `pub use` (or `pub(super)`, `pub(crate)`) statement of
/// `text` brings in, with the path before it: `pub use super::damage::{A,
/// B as C};` gives `A` and `C`, both from `super::damage`.
fn reexport_sources(text: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for statement in code_only(text).split(';') {
        let Some(at) = ["pub use ", "pub(super) use ", "pub(crate) use "]
            .iter()
            .filter_map(|p| statement.rfind(p).map(|i| i + p.len()))
            .max()
        else {
            continue;
        };
        let rest: String = statement[at..]
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ");
        let (prefix, items) = match rest.find('{') {
            Some(b) => (
                rest[..b].to_string(),
                rest[b + 1..].trim_end_matches('}').to_string(),
            ),
            None => match rest.rfind("::") {
                Some(c) => (rest[..c + 2].to_string(), rest[c + 2..].to_string()),
                None => continue,
            },
        };
        for item in items.split(',') {
            let item = item.trim();
            let name = item.split(" as ").last().unwrap().trim();
            let name = name.rsplit("::").next().unwrap().trim();
            let path = item.split(" as ").next().unwrap().trim();
            let inner = path.rsplit_once("::").map_or("", |(p, _)| p);
            if !name.is_empty() && name != "self" {
                let from = if inner.is_empty() {
                    prefix.clone()
                } else {
                    format!("{prefix}{inner}::")
                };
                out.push((name.to_string(), from));
            }
        }
    }
    out
}

/// The children that the parent file of a folder names as a relative
/// path (`parse::open_chunk`, `use walk::Walk`, `self::flip::X`, `use
/// self::{a, b::C}`), with the line of each.
fn relative_child_references(text: &str, children: &BTreeSet<String>) -> Vec<(String, usize)> {
    let s = code_only(text);
    let b = s.as_bytes();
    let line_of = |i: usize| s[..i].bytes().filter(|&c| c == b'\n').count() + 1;
    let mut refs = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if !is_ident(b[i]) || (i > 0 && (is_ident(b[i - 1]) || b[i - 1] == b'$')) {
            i += 1;
            continue;
        }
        let id = ident_at(&s, i);
        let after = skip_ws(&s, i + id.len());
        let before = s[..i].trim_end();
        let qualified = before.ends_with("::") || before.ends_with('.');
        if !qualified && s[after..].starts_with("::") {
            if id == "self" {
                let j = skip_ws(&s, after + 2);
                let heads = if b.get(j) == Some(&b'{') {
                    group_heads(&s, j + 1)
                } else {
                    vec![ident_at(&s, j).to_string()]
                };
                for h in heads.into_iter().filter(|h| children.contains(h)) {
                    refs.push((h, line_of(i)));
                }
            } else if children.contains(id) {
                refs.push((id.to_string(), line_of(i)));
            }
        }
        i += id.len();
    }
    refs
}

/// The children that `text` declares (`mod x;`, `pub mod x;`), with the
/// line of each.
fn declared_children(text: &str, children: &BTreeSet<String>) -> Vec<(String, usize)> {
    let s = code_only(text);
    let mut out = Vec::new();
    for (n, line) in s.lines().enumerate() {
        let words: Vec<&str> = line
            .trim()
            .trim_end_matches(';')
            .split_whitespace()
            .collect();
        if line.trim().ends_with(';')
            && words.len() >= 2
            && words[words.len() - 2] == "mod"
            && children.contains(words[words.len() - 1])
        {
            out.push((words[words.len() - 1].to_string(), n + 1));
        }
    }
    out
}

/// A folder module of `src/`, read for its [`folder_graph`].
struct Folder {
    /// Its module path below the crate root (`["record", "scan"]`).
    under: Vec<String>,
    dir: PathBuf,
    /// Its parent file's node ([`parent_node`]), path and text.
    parent: String,
    parent_rel: String,
    parent_text: String,
    /// Its children's nodes: `x` for `x.rs` and for `x/`.
    children: BTreeSet<String>,
    /// What the parent re-exports from its children ([`child_reexports`]).
    parent_reexports: BTreeMap<String, Option<String>>,
}

impl Folder {
    fn read(src: &Path, under: &[&str]) -> Folder {
        let under: Vec<String> = under.iter().map(|s| s.to_string()).collect();
        let dir = under.iter().fold(src.to_path_buf(), |d, s| d.join(s));
        let mut children = BTreeSet::new();
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_stem().unwrap().to_string_lossy().to_string();
            if name != "mod" && (p.is_dir() || p.extension().is_some_and(|x| x == "rs")) {
                children.insert(name);
            }
        }
        let parent_text = std::fs::read_to_string(parent_file(&dir)).unwrap();
        let parent_reexports = child_reexports(&parent_text, 0, &under, &children);
        Folder {
            parent: parent_node(&dir),
            parent_rel: from_root(src, &parent_file(&dir)),
            parent_text,
            parent_reexports,
            children,
            under,
            dir,
        }
    }

    fn under(&self) -> Vec<&str> {
        self.under.iter().map(String::as_str).collect()
    }

    /// The text of child `c` (`c.rs`, or `c/mod.rs`).
    fn child_text(&self, c: &str) -> String {
        let file = self.dir.join(format!("{c}.rs"));
        let file = if file.exists() {
            file
        } else {
            self.dir.join(c).join("mod.rs")
        };
        std::fs::read_to_string(file).unwrap_or_default()
    }

    /// The child a name re-exported by the parent comes from: the child
    /// the parent takes it from, and that child's own re-export from a
    /// sibling, and so on; `None` when it is not a re-export of a child.
    fn origin(&self, name: &str) -> Option<String> {
        let mut at = self.parent_reexports.get(name)?.clone()?;
        for _ in 0..self.children.len() {
            match child_reexports(&self.child_text(&at), 1, &self.under, &self.children).get(name) {
                Some(Some(next)) if *next != at => at = next.clone(),
                _ => break,
            }
        }
        Some(at)
    }

    /// The parent's edges: the children it names, and every child it
    /// declares but `tests`. The parent drives every child it declares,
    /// also where it only calls the methods that a child's `impl` block
    /// adds to the parent's types (which no path names): so a child never
    /// uses its parent. Its tests do.
    fn parent_edges(&self, graph: &mut Graph) {
        graph.entry(self.parent.clone()).or_default();
        let named = relative_child_references(&self.parent_text, &self.children)
            .into_iter()
            .chain(references_under(&self.parent_text, 0, &self.under()))
            .map(|(name, line)| (name, format!("{}:{line}", self.parent_rel)));
        let declared = declared_children(&self.parent_text, &self.children)
            .into_iter()
            .filter(|(name, _)| name != "tests")
            .map(|(name, line)| {
                let at = format!("{}:{line} (mod {name})", self.parent_rel);
                (name, at)
            });
        for (name, at) in named.chain(declared) {
            if self.children.contains(&name) {
                add_edge(graph, &self.parent, name, at);
            }
        }
    }

    /// The edges of the child file at `path` (below [`Folder::dir`]).
    fn child_edges(&self, src: &Path, graph: &mut Graph, path: &Path) {
        let rel = path.strip_prefix(&self.dir).unwrap();
        let node = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        let node = node.trim_end_matches(".rs").to_string();
        graph.entry(node.clone()).or_default();
        let text = std::fs::read_to_string(path).unwrap();
        for (name, line) in references_under(&text, file_depth(rel), &self.under()) {
            let target = if self.children.contains(&name) {
                name.clone()
            } else {
                self.origin(&name).unwrap_or_else(|| self.parent.clone())
            };
            add_edge(
                graph,
                &node,
                target,
                format!("{}:{line}", from_root(src, path)),
            );
        }
    }
}

/// `path` (below `src`) as the repository names it: `src/record/scan.rs`.
fn from_root(src: &Path, path: &Path) -> String {
    path.strip_prefix(src.parent().unwrap())
        .unwrap()
        .display()
        .to_string()
}

/// The edge `from -> to` first seen `at`, unless it is a loop.
fn add_edge(graph: &mut Graph, from: &str, to: String, at: String) {
    if to != from {
        graph
            .entry(from.to_string())
            .or_default()
            .entry(to)
            .or_insert(at);
    }
}

/// The graph of the files of the folder module `src/<under...>/`: one
/// node for its parent file (`mod.rs`, or `scan.rs` for `src/record/scan/`:
/// see [`parent_node`]) and one for each child file or sub-folder (a
/// child `x.rs` and its folder `x/` are one node, `x`). A child references
/// what [`references_under`] finds, a name re-exported by the parent
/// resolved to the child it comes from ([`Folder::origin`]), anything else
/// the parent holds or imports (and `super::*`) to the parent; the parent
/// references the children it names ([`relative_child_references`], and
/// `crate::` paths into the folder) and every child it declares but
/// `tests` ([`declared_children`]).
fn folder_graph(src: &Path, under: &[&str]) -> Graph {
    let folder = Folder::read(src, under);
    let mut graph = Graph::new();
    folder.parent_edges(&mut graph);
    for path in rust_files(&folder.dir) {
        if path != parent_file(&folder.dir) {
            folder.child_edges(src, &mut graph, &path);
        }
    }
    graph
}

/// The file (or folder) of `src/<under...>/` that a node of its
/// [`folder_graph`] stands for.
fn node_file(src: &Path, under: &[String], node: &str) -> String {
    let dir = under.iter().fold(src.to_path_buf(), |d, s| d.join(s));
    let path = if node.ends_with(".rs") {
        parent_file(&dir)
    } else if dir.join(format!("{node}.rs")).exists() {
        dir.join(format!("{node}.rs"))
    } else {
        dir.join(node).join("")
    };
    from_root(src, &path)
}

/// A cycle of `graph` (its modules in order, the first repeated at the
/// end), if there is one.
fn find_cycle(graph: &Graph) -> Option<Vec<String>> {
    fn visit(
        n: &str,
        graph: &Graph,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(n.to_string(), 1);
        stack.push(n.to_string());
        for m in graph.get(n).into_iter().flat_map(|e| e.keys()) {
            match state.get(m.as_str()).copied().unwrap_or(0) {
                1 => {
                    let at = stack.iter().position(|x| x == m).unwrap();
                    let mut cycle = stack[at..].to_vec();
                    cycle.push(m.clone());
                    return Some(cycle);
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
        state.insert(n.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for n in graph.keys() {
        if state.get(n.as_str()).copied().unwrap_or(0) == 0 {
            let mut stack = Vec::new();
            if let Some(c) = visit(n, graph, &mut state, &mut stack) {
                return Some(c);
            }
        }
    }
    None
}

/// Every module `from` reaches through the graph (itself excluded).
fn reachable(graph: &Graph, from: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut todo = vec![from.to_string()];
    while let Some(n) = todo.pop() {
        for m in graph.get(&n).into_iter().flat_map(|e| e.keys()) {
            if seen.insert(m.clone()) {
                todo.push(m.clone());
            }
        }
    }
    seen.remove(from);
    seen
}

fn show(graph: &Graph, cycle: &[String]) -> String {
    cycle
        .windows(2)
        .map(|w| format!("  {} -> {} ({})", w[0], w[1], graph[&w[0]][&w[1]]))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn the_reference_scanner_sees_code_and_only_code() {
    let text = r##"
//! [`crate::doc_link`] is a doc link, not a reference.
use crate::alpha::Thing;
use crate::{beta::B, gamma, delta::{D1, D2}};
fn f() {
    let s = "crate::in_a_string";
    let c = '"'; let t = crate::epsilon::T;
    /* crate::in_a_block /* nested crate::x */ */
    let r = r#"crate::raw"#;
    let l: &'static str = super::super::zeta::Z;
    let m = $crate::in_a_macro;
    let n = mycrate::not_ours;
}
mod tests {
    use super::*;
    use super::super::super::eta;
}
"##;
    // The file is `src/a/b.rs` (depth 2): `super::super::zeta` climbs to
    // the root; in the inline `mod tests`, `super::*` stays in `a::b` and
    // three `super`s reach the root.
    let refs: Vec<String> = root_references(text, 2)
        .into_iter()
        .map(|(n, _)| n)
        .collect();
    assert_eq!(
        refs,
        ["alpha", "beta", "gamma", "delta", "epsilon", "zeta", "eta"]
    );
    let lines: Vec<usize> = root_references(text, 2)
        .into_iter()
        .map(|(_, l)| l)
        .collect();
    assert_eq!(lines, [3, 4, 4, 4, 7, 10, 16]);
    // At depth 1 (`src/a.rs`) a single `super::` reaches the root.
    let refs = root_references("use super::theta;\nmod t { use super::x; }", 1);
    assert_eq!(refs, [("theta".to_string(), 1)]);
    let re = root_reexports("pub use config::Config;\npub use error::{Error, Result};\n");
    assert_eq!(re["Config"], "config");
    assert_eq!(re["Result"], "error");
    let re = root_reexports("pub use reader::{\n    Damage,\n    read,\n};\nmod a;");
    assert_eq!(
        (re["Damage"].as_str(), re["read"].as_str()),
        ("reader", "reader")
    );
    // Inside `src/record/`, from `src/record/x.rs` (depth 1 below it).
    let text = "use super::scan::Scan;\nuse crate::record::{schema, caps::Kind};\n\
                use crate::error::Error;\nuse super::super::sim::X;\nuse crate::recorder::Y;";
    let refs: Vec<String> = references_under(text, 1, &["record"])
        .into_iter()
        .map(|(n, _)| n)
        .collect();
    assert_eq!(refs, ["scan", "schema", "caps"]);
}

#[test]
fn the_cycle_finder_finds_cycles() {
    let edge = |a: &str, b: &str, g: &mut Graph| {
        g.entry(a.into())
            .or_default()
            .insert(b.into(), "here".into());
        g.entry(b.into()).or_default();
    };
    let mut g = Graph::new();
    edge("a", "b", &mut g);
    edge("b", "c", &mut g);
    edge("a", "c", &mut g);
    assert_eq!(find_cycle(&g), None);
    assert_eq!(
        reachable(&g, "a"),
        ["b", "c"].map(String::from).into_iter().collect()
    );
    edge("c", "a", &mut g);
    let cycle = find_cycle(&g).unwrap();
    assert_eq!(cycle.first(), cycle.last());
    assert_eq!(cycle.len(), 4, "{cycle:?}");
}

#[test]
fn the_library_modules_form_no_cycle() {
    let graph = module_graph(&src());
    // The scanner sees the real tree: edges that must exist do.
    for (from, to) in [
        ("experiment", "agent"),
        ("experiment", "sim"),
        ("config", "agent"),
        ("config", "sim"),
        ("agent", "percept"),
        ("sim", "percept"),
        ("replay", "compare"),
        ("diff", "compare"),
        ("record", "compare"),
        ("export", "record"),
        ("agent", "error"),
    ] {
        assert!(
            graph.get(from).is_some_and(|e| e.contains_key(to)),
            "{from} -> {to} not found: the scanner is broken"
        );
    }
    if let Some(cycle) = find_cycle(&graph) {
        panic!(
            "the top-level modules of src/ form a cycle:\n{}",
            show(&graph, &cycle)
        );
    }
}

/// The modules that `lib`'s doc lists, in order, with the line of each:
/// the `` [`x`] `` that starts each of its `//! - ` items.
fn documented_modules(lib: &str) -> Vec<(String, usize)> {
    lib.lines()
        .enumerate()
        .filter_map(|(n, line)| {
            let rest = line.strip_prefix("//! - [`")?;
            let name = &rest[..rest.find("`]")?];
            Some((name.to_string(), n + 1))
        })
        .collect()
}

/// The modules that `lib` declares `pub mod`.
fn public_modules(lib: &str) -> BTreeSet<String> {
    code_only(lib)
        .lines()
        .filter_map(|l| l.trim().strip_prefix("pub mod ")?.strip_suffix(';'))
        .map(|m| m.trim().to_string())
        .collect()
}

#[test]
fn the_crate_doc_names_every_module_lowest_first() {
    let lib = std::fs::read_to_string(src().join("lib.rs")).unwrap();
    let listed = documented_modules(&lib);
    let public = public_modules(&lib);
    assert!(
        public.contains("record") && public.contains("agent"),
        "{public:?}"
    );
    let names: BTreeSet<String> = listed.iter().map(|(m, _)| m.clone()).collect();
    let missing: Vec<&String> = public.difference(&names).collect();
    let unknown: Vec<&String> = names.difference(&public).collect();
    assert!(
        missing.is_empty() && unknown.is_empty() && names.len() == listed.len(),
        "src/lib.rs's doc must list every `pub mod` once, one `//! - [`x`]: ...` item each \
         (missing: {missing:?}; not a module: {unknown:?}; listed: {listed:?})"
    );
    let at = |m: &str| {
        listed
            .iter()
            .find(|(x, _)| x == m)
            .map(|(_, l)| *l)
            .unwrap()
    };
    let graph = module_graph(&src());
    for (m, uses) in &graph {
        if !public.contains(m) {
            continue;
        }
        for (u, here) in uses {
            assert!(
                at(u) < at(m),
                "src/lib.rs's doc lists `{m}` (line {}) before `{u}` (line {}), which it uses \
                 ({here}): list the modules lowest layer first",
                at(m),
                at(u)
            );
        }
    }
}

#[test]
fn the_agent_knows_no_simulator() {
    let graph = module_graph(&src());
    let reach = reachable(&graph, "agent");
    for world in ["sim", "experiment", "config"] {
        assert!(
            !reach.contains(world),
            "agent reaches {world} (agent -> {:?}); it should depend only on what it \
             perceives (percept) and the base (error, rng, validate)",
            graph["agent"].keys().collect::<Vec<_>>()
        );
    }
    let base: BTreeSet<String> = ["percept", "error", "rng", "validate"]
        .map(String::from)
        .into_iter()
        .collect();
    assert!(reach.is_subset(&base), "agent reaches {reach:?}");
    // Nor does the percept know the world that makes it.
    assert!(!reachable(&graph, "percept").contains("sim"));
}

/// The files of `src/record/`, lowest layer first: each uses only those
/// before it (the reading order of the folder). Issue #31: they imported
/// each other in circles (reader <-> index, reader <-> checkpoint, and
/// scan -> caps -> writer -> reader -> scan), so none could be read alone.
const RECORD_LAYERS: [&str; 15] = [
    "open_trial", // an outside agent's trial record
    "schema",     // names, versions, the record schemas, the header
    "caps",       // what the writer can write, derived from the schema
    "scan",       // MCAP regions, checked
    "damage",     // what is damaged, and the one name of a region
    "checkpoint", // a stored checkpoint
    "assemble",   // the reading rules
    "index",      // a recording read for streaming
    "reader",     // a recording read whole
    "restore",    // a checkpoint restored, checked
    "doctor",     // `doctor`: what is intact and what is damaged
    "writer",     // the MCAP writer
    "outside",    // recording an outside agent
    "recorder",   // `record`, `record --resume`
    "repair",     // `repair`
];

#[test]
fn the_files_of_record_are_layered_one_way() {
    let graph = folder_graph(&src(), &["record"]);
    // The scanner sees the real folder: edges that must exist do.
    for (from, to) in [
        ("reader", "assemble"),
        ("assemble", "scan"),
        ("damage", "scan"),
        ("scan", "caps"),
        ("repair", "writer"),
        ("doctor", "restore"),
        ("restore", "reader"),
    ] {
        assert!(
            graph.get(from).is_some_and(|e| e.contains_key(to)),
            "record/{from} -> {to} not found: the scanner is broken"
        );
    }
    if let Some(cycle) = find_cycle(&graph) {
        panic!(
            "the files of src/record/ form a cycle:\n{}",
            show(&graph, &cycle)
        );
    }
    let layer = |m: &str| RECORD_LAYERS.iter().position(|x| *x == m);
    // `mod.rs` is the driver on top (it re-exports); no file uses it.
    for (m, uses) in graph.iter().filter(|(m, _)| *m != "mod.rs") {
        let Some(i) = layer(m) else {
            panic!("src/record/{m} is in no layer: place it in RECORD_LAYERS");
        };
        for (u, at) in uses {
            assert!(
                layer(u).is_some_and(|j| j < i),
                "record/{m} uses record/{u} ({at}), which is not below it in RECORD_LAYERS"
            );
        }
    }
}

#[test]
fn no_module_folder_has_files_that_use_each_other_in_a_circle() {
    let src = src();
    let folders = module_folders(&src);
    // The walk sees the real tree, and the scanner its real edges: a
    // parent's relative path to a child, a child's `super::` to a sibling
    // and to the parent, a name the parent re-exports resolved to its
    // child, and a sub-folder as one node.
    for f in [
        &["record"][..],
        &["record", "scan"],
        &["cli"],
        &["agent", "expert"],
    ] {
        assert!(
            folders.iter().any(|x| x == f),
            "{f:?} not found: the walk is broken"
        );
    }
    for (under, from, to) in [
        (&["record", "scan"][..], "scan.rs", "parse"),
        (&["record", "scan"], "walk", "parse"),
        (&["record", "scan"], "tests", "scan.rs"),
        (&["record"], "mod.rs", "reader"),
        (&["record"], "reader", "assemble"),
        (&["agent"], "mod.rs", "trial"),
        (&["agent"], "trial", "expert"),
        (&["agent"], "tests", "mod.rs"),
    ] {
        let graph = folder_graph(&src, under);
        assert!(
            graph.get(from).is_some_and(|e| e.contains_key(to)),
            "{under:?}: {from} -> {to} not found: the scanner is broken ({graph:?})"
        );
    }
    let mut circles = Vec::new();
    for under in &folders {
        let refs: Vec<&str> = under.iter().map(String::as_str).collect();
        let graph = folder_graph(&src, &refs);
        if let Some(cycle) = find_cycle(&graph) {
            let steps: Vec<String> = cycle
                .windows(2)
                .map(|w| {
                    format!(
                        "  {} -> {} ({})",
                        node_file(&src, under, &w[0]),
                        node_file(&src, under, &w[1]),
                        graph[&w[0]][&w[1]]
                    )
                })
                .collect();
            circles.push(format!("src/{}/:\n{}", under.join("/"), steps.join("\n")));
        }
    }
    assert!(
        circles.is_empty(),
        "files of one module folder use each other in a circle (move what they share \
         into a leaf file that both import; the parent file is the driver on top):\n{}",
        circles.join("\n")
    );
}

#[test]
fn no_source_file_is_too_long_to_read_whole() {
    let long: Vec<String> = rust_files(&src())
        .into_iter()
        .filter_map(|p| {
            let n = std::fs::read_to_string(&p).unwrap().lines().count();
            (n > MAX_LINES).then(|| format!("{} ({n} lines)", p.display()))
        })
        .collect();
    assert!(
        long.is_empty(),
        "files over {MAX_LINES} lines (split them along their concepts; long tests \
         go in a tests.rs of their own): {long:?}"
    );
}
