//! The house's shape, read from the sources (comments left out):
//!
//! - the library's layer order (lib.rs, docs/design.md): every top-level
//!   module uses only the modules before it in `error, processing, output,
//!   signal, ode, sensor, ingest, model, analysis, synth, report`, so there
//!   is no import cycle; `signal`, `ode` and `sensor` use nothing but
//!   `error`;
//! - inside every folder of `src/` (the library's and each binary's), the
//!   files and subfolders import one another without a circle: a child's
//!   `crate::…`, `super::…` and `self::…` paths (groups `{a, b}` included)
//!   are resolved to the folder's children, through the folder's own
//!   re-exports where a child names one, and the children must form a DAG
//!   (the folder's own `mod.rs` re-exporting them is no edge); code under
//!   `#[cfg(test)]` is left out;
//! - `model/` imports nothing from `ingest/`;
//! - no source file is over 600 lines of code (non-blank, non-comment, its
//!   `#[cfg(test)]` items left out) and no function over 80 lines (from its
//!   `fn` line to its closing brace, as `tools/fn_lengths.py` counts).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const ORDER: [&str; 11] = [
    "error",
    "processing",
    "output",
    "signal",
    "ode",
    "sensor",
    "ingest",
    "model",
    "analysis",
    "synth",
    "report",
];

/// The most lines of code a source file may have, tests aside.
const MAX_FILE_LOC: usize = 600;
/// The most lines a function may span.
const MAX_FN_LINES: usize = 80;

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// `p` from the crate's folder, as messages show it.
fn shown(p: &Path) -> String {
    let p = p.strip_prefix(env!("CARGO_MANIFEST_DIR")).unwrap_or(p);
    p.display().to_string().trim_end_matches('/').to_string()
}

fn rust_files(p: &Path, out: &mut Vec<PathBuf>) {
    if p.is_dir() {
        let mut entries: Vec<_> = std::fs::read_dir(p)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        entries.sort();
        for e in entries {
            rust_files(&e, out);
        }
    } else if p.is_file() && p.extension().is_some_and(|e| e == "rs") {
        out.push(p.to_path_buf());
    }
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// The source with its comments removed and its string and character
/// literals blanked (each character of a string but whitespace becomes
/// `_`), so that a brace, a `//` or a `crate::` inside them is not code.
/// Every line stays on its line.
fn code(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let blank = |ch: char| if ch.is_whitespace() { ch } else { '_' };
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < c.len() {
        let (ch, next) = (c[i], c.get(i + 1).copied());
        if ch == '/' && next == Some('/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if ch == '/' && next == Some('*') {
            // Block comments nest.
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    if c[i] == '\n' {
                        out.push('\n');
                    }
                    i += 1;
                }
            }
        } else if let Some((open, hashes)) = raw_string_start(&c, i) {
            out.extend(&c[i..open + 1]);
            i = open + 1;
            let closes = |j: usize| c[j] == '"' && (1..=hashes).all(|h| c.get(j + h) == Some(&'#'));
            while i < c.len() && !closes(i) {
                out.push(blank(c[i]));
                i += 1;
            }
            out.extend(c[i..(i + 1 + hashes).min(c.len())].iter());
            i += 1 + hashes;
        } else if ch == '"' {
            out.push('"');
            i += 1;
            while i < c.len() && c[i] != '"' {
                let n = if c[i] == '\\' { 2 } else { 1 };
                for &x in &c[i..(i + n).min(c.len())] {
                    out.push(blank(x));
                }
                i += n;
            }
            out.push('"');
            i += 1;
        } else if ch == '\'' && next == Some('\\') {
            // An escaped character literal: `'\n'`, `'\''`, `'\u{..}'`.
            let mut j = i + 3;
            while j < c.len() && c[j] != '\'' {
                j += 1;
            }
            out.push_str("'_'");
            i = j + 1;
        } else if ch == '\'' && c.get(i + 2) == Some(&'\'') {
            out.push_str("'_'");
            i += 3;
        } else {
            // A lifetime's or a label's quote, or plain code.
            out.push(ch);
            i += 1;
        }
    }
    out
}

/// Where a raw string `r"`, `r#"`, `br"`, … starts at `i`: the index of
/// its opening quote and its number of hashes.
fn raw_string_start(c: &[char], i: usize) -> Option<(usize, usize)> {
    if i > 0 && is_ident(c[i - 1]) {
        return None;
    }
    let mut j = match (c[i], c.get(i + 1)) {
        ('r', _) => i + 1,
        ('b', Some('r')) => i + 2,
        _ => return None,
    };
    let start = j;
    while c.get(j) == Some(&'#') {
        j += 1;
    }
    (c.get(j) == Some(&'"')).then_some((j, j - start))
}

/// The end (exclusive) of the bracketed group that opens at `open`.
fn matching(c: &[char], open: usize) -> usize {
    let (o, cl) = match c[open] {
        '{' => ('{', '}'),
        '[' => ('[', ']'),
        _ => ('(', ')'),
    };
    let mut depth = 0;
    for (k, &x) in c.iter().enumerate().skip(open) {
        if x == o {
            depth += 1;
        } else if x == cl {
            depth -= 1;
            if depth == 0 {
                return k + 1;
            }
        }
    }
    c.len()
}

/// The end (exclusive) of the item that starts at `i`: its first `;` or
/// its braced body, whichever comes first outside brackets.
fn item_end(c: &[char], mut i: usize) -> usize {
    while i < c.len() {
        match c[i] {
            ';' => return i + 1,
            '{' => return matching(c, i),
            '(' | '[' => i = matching(c, i),
            _ => i += 1,
        }
    }
    c.len()
}

/// [`code`] without the items under `#[cfg(test)]` (the `mod tests` block
/// and any test-only function or import); their lines are kept empty.
fn without_tests(code: &str) -> String {
    let mut c: Vec<char> = code.chars().collect();
    let attr: Vec<char> = "#[cfg(test)]".chars().collect();
    let mut i = 0;
    while i + attr.len() <= c.len() {
        if c[i..i + attr.len()] != attr[..] {
            i += 1;
            continue;
        }
        let mut j = i + attr.len();
        loop {
            while j < c.len() && c[j].is_whitespace() {
                j += 1;
            }
            if c.get(j) == Some(&'#') && c.get(j + 1) == Some(&'[') {
                j = matching(&c, j + 1);
            } else {
                break;
            }
        }
        let end = item_end(&c, j);
        for x in &mut c[i..end] {
            if *x != '\n' {
                *x = ' ';
            }
        }
        i = end;
    }
    c.into_iter().collect()
}

// ---------------------------------------------------------------------
// Modules and the paths they name.

/// One module of a crate: its path from the crate root, its file, and its
/// code without comments or tests.
struct Module {
    path: Vec<String>,
    file: PathBuf,
    code: String,
}

/// The modules of the crate whose root file (`lib.rs` or `main.rs`) is in
/// `root`, by the file layout: `a.rs` or `a/mod.rs` is `a`, `a/b.rs` is
/// `a::b`. A `bin` folder beside a library's root holds other crates and is
/// left out.
fn modules(root: &Path) -> Vec<Module> {
    let mut files = Vec::new();
    rust_files(root, &mut files);
    let is_lib = root.join("lib.rs").is_file();
    let mut out = Vec::new();
    for file in files {
        let rel = file.strip_prefix(root).unwrap().with_extension("");
        let mut path: Vec<String> = rel
            .components()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .collect();
        if is_lib && path[0] == "bin" {
            continue;
        }
        if path.last().is_some_and(|l| l == "mod") {
            path.pop();
        }
        if path == ["lib"] || path == ["main"] {
            path.clear();
        }
        let text = std::fs::read_to_string(&file).unwrap();
        let code = without_tests(&code(&text));
        out.push(Module { path, file, code });
    }
    out
}

/// One path of a use tree (or of a path in an expression) as written, and
/// the name it brings in (its last segment, or its `as` alias).
struct Named {
    segs: Vec<String>,
    name: String,
}

fn skip_ws(c: &[char], i: &mut usize) {
    while *i < c.len() && c[*i].is_whitespace() {
        *i += 1;
    }
}

fn word(c: &[char], i: &mut usize) -> String {
    let s = *i;
    while *i < c.len() && is_ident(c[*i]) {
        *i += 1;
    }
    c[s..*i].iter().collect()
}

/// The paths of the use tree (or expression path) at `i`, after `prefix`:
/// a group `{a, b::{c, d}}` gives one path per leaf; `*` gives the prefix
/// with the name `*`.
fn tree(c: &[char], i: &mut usize, mut prefix: Vec<String>, out: &mut Vec<Named>) {
    loop {
        skip_ws(c, i);
        match c.get(*i) {
            Some('{') => {
                let end = matching(c, *i) - 1;
                *i += 1;
                while *i < end {
                    tree(c, i, prefix.clone(), out);
                    // Past an alias to the next item.
                    while *i < end && c[*i] != ',' {
                        *i = if c[*i] == '{' {
                            matching(c, *i)
                        } else {
                            *i + 1
                        };
                    }
                    *i += 1;
                }
                *i = end + 1;
                return;
            }
            Some('*') => {
                *i += 1;
                out.push(Named {
                    segs: prefix,
                    name: "*".into(),
                });
                return;
            }
            _ => {}
        }
        let w = word(c, i);
        if w.is_empty() {
            // A path that goes on with `::<…>` (a turbofish) ends here.
            if let Some(last) = prefix.last().cloned() {
                out.push(Named {
                    segs: prefix,
                    name: last,
                });
            }
            return;
        }
        prefix.push(w);
        if c.get(*i) == Some(&':') && c.get(*i + 1) == Some(&':') {
            *i += 2;
            continue;
        }
        let mut j = *i;
        skip_ws(c, &mut j);
        let mut name = prefix.last().unwrap().clone();
        if word(c, &mut j) == "as" {
            skip_ws(c, &mut j);
            name = word(c, &mut j);
            *i = j;
        }
        out.push(Named { segs: prefix, name });
        return;
    }
}

/// `segs` as a path from the crate root, seen from module `at`: `crate`,
/// `self` and `super` resolved; `None` for a path that starts elsewhere
/// (an external crate, or a name in scope).
fn resolve(at: &[String], segs: &[String]) -> Option<Vec<String>> {
    let mut path = match segs.first()?.as_str() {
        "crate" | "$crate" => Vec::new(),
        "self" | "super" => at.to_vec(),
        _ => return None,
    };
    for s in &segs[usize::from(segs[0] == "crate" || segs[0] == "$crate")..] {
        match s.as_str() {
            "super" => {
                path.pop()?;
            }
            "self" => {}
            _ => path.push(s.clone()),
        }
    }
    Some(path)
}

/// Every path module `m`'s code names from `crate::`, `super::` or
/// `self::`, resolved from the crate root.
fn references(m: &Module) -> Vec<Vec<String>> {
    let c: Vec<char> = m.code.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < c.len() {
        let before = if i > 0 { c[i - 1] } else { ' ' };
        if !is_ident(c[i]) || is_ident(before) || before == ':' {
            i += 1;
            continue;
        }
        let start = i;
        let w = word(&c, &mut i);
        let keyword = matches!(w.as_str(), "crate" | "super" | "self");
        if keyword && c.get(i) == Some(&':') && c.get(i + 1) == Some(&':') {
            let mut j = start;
            let mut named = Vec::new();
            tree(&c, &mut j, Vec::new(), &mut named);
            let dollar = before == '$';
            for n in named {
                let mut segs = n.segs;
                if dollar {
                    segs[0] = "$crate".into();
                }
                out.extend(resolve(&m.path, &segs));
            }
            i = j.max(i);
        }
    }
    out
}

/// The names module `m` brings into its scope by `use`, each with the
/// path it stands for (from the crate root): a folder's re-exports.
/// `children` are the folder's child modules, which a `use` may name bare.
fn imports(m: &Module, children: &BTreeSet<String>) -> BTreeMap<String, Vec<String>> {
    let c: Vec<char> = m.code.chars().collect();
    let mut out = BTreeMap::new();
    let mut i = 0;
    while i < c.len() {
        let before = if i > 0 { c[i - 1] } else { ' ' };
        if !is_ident(c[i]) || is_ident(before) {
            i += 1;
            continue;
        }
        if word(&c, &mut i) != "use" {
            continue;
        }
        let mut named = Vec::new();
        tree(&c, &mut i, Vec::new(), &mut named);
        for n in named {
            let path = if children.contains(&n.segs[0]) {
                Some([m.path.clone(), n.segs].concat())
            } else {
                resolve(&m.path, &n.segs)
            };
            if let Some(p) = path.filter(|_| n.name != "*" && n.name != "self") {
                out.insert(n.name, p);
            }
        }
    }
    out
}

/// A folder of a crate (a module with children): its children, and the
/// names its own file brings in by `use`, with the paths they stand for.
#[derive(Default)]
struct Folder {
    children: BTreeSet<String>,
    names: BTreeMap<String, Vec<String>>,
}

/// The import graph among the children of a folder: child → child it uses
/// → one file that uses it.
type Graph = BTreeMap<String, BTreeMap<String, PathBuf>>;

/// A crate's modules and its folders.
struct Tree {
    modules: Vec<Module>,
    folders: BTreeMap<Vec<String>, Folder>,
}

impl Tree {
    fn new(root: &Path) -> Self {
        let modules = modules(root);
        let mut folders: BTreeMap<Vec<String>, Folder> = BTreeMap::new();
        for m in &modules {
            if let Some((last, parent)) = m.path.split_last() {
                folders
                    .entry(parent.to_vec())
                    .or_default()
                    .children
                    .insert(last.clone());
            }
        }
        for m in &modules {
            if let Some(f) = folders.get_mut(&m.path) {
                f.names = imports(m, &f.children);
            }
        }
        Self { modules, folders }
    }

    /// The child of `folder` that path `r` lands in, through the folder's
    /// own `use` of a child's item where `r` names one.
    fn child_of(&self, folder: &[String], r: &[String]) -> Option<String> {
        if r.len() <= folder.len() || r[..folder.len()] != *folder {
            return None;
        }
        let Folder { children, names } = &self.folders[folder];
        let head = &r[folder.len()];
        if children.contains(head) {
            return Some(head.clone());
        }
        let via = names.get(head)?;
        (via.len() > folder.len() && via[..folder.len()] == *folder)
            .then(|| via[folder.len()].clone())
            .filter(|c| children.contains(c))
    }

    /// The import graph among the children of `folder`.
    fn graph(&self, folder: &[String]) -> Graph {
        let mut g: Graph = self.folders[folder]
            .children
            .iter()
            .map(|c| (c.clone(), BTreeMap::new()))
            .collect();
        for m in &self.modules {
            if m.path.len() <= folder.len() || m.path[..folder.len()] != *folder {
                continue;
            }
            let from = &m.path[folder.len()];
            for r in references(m) {
                if let Some(to) = self.child_of(folder, &r).filter(|t| t != from) {
                    g.get_mut(from).unwrap().entry(to).or_insert(m.file.clone());
                }
            }
        }
        g
    }
}

/// The strongly connected components of more than one node (Tarjan).
fn circles_of(g: &Graph) -> Vec<Vec<String>> {
    struct S<'a> {
        g: &'a Graph,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        out: Vec<Vec<String>>,
    }
    fn visit<'a>(s: &mut S<'a>, v: &'a str) {
        let n = s.index.len();
        s.index.insert(v, n);
        s.low.insert(v, n);
        s.stack.push(v);
        let g = s.g;
        for w in g[v].keys() {
            let w = w.as_str();
            if !s.index.contains_key(w) {
                visit(s, w);
                let lw = s.low[w];
                let lv = s.low.get_mut(v).unwrap();
                *lv = (*lv).min(lw);
            } else if s.stack.contains(&w) {
                let iw = s.index[w];
                let lv = s.low.get_mut(v).unwrap();
                *lv = (*lv).min(iw);
            }
        }
        if s.low[v] == s.index[v] {
            let mut comp = Vec::new();
            while let Some(w) = s.stack.pop() {
                comp.push(w.to_string());
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                comp.sort();
                s.out.push(comp);
            }
        }
    }
    let mut s = S {
        g,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        out: Vec::new(),
    };
    for v in g.keys() {
        if !s.index.contains_key(v.as_str()) {
            visit(&mut s, v);
        }
    }
    s.out
}

/// Every import circle among the children of a folder of the crate at
/// `root`, one message each: the folder, the circle, and its edges with a
/// file that makes each.
fn circles(root: &Path) -> Vec<String> {
    let tree = Tree::new(root);
    let mut out = Vec::new();
    for folder in tree.folders.keys() {
        let g = tree.graph(folder);
        for comp in circles_of(&g) {
            let mut msg = format!(
                "{}: {}",
                shown(&root.join(folder.join("/"))),
                comp.join(", ")
            );
            for a in &comp {
                for (b, f) in &g[a] {
                    if comp.contains(b) {
                        msg += &format!("\n    {a} -> {b} ({})", shown(f));
                    }
                }
            }
            out.push(msg);
        }
    }
    out
}

/// The crate roots under `src/`: the library's, and each binary's folder.
fn crate_roots() -> Vec<PathBuf> {
    let mut roots = vec![src()];
    if let Ok(bins) = std::fs::read_dir(src().join("bin")) {
        let mut bins: Vec<_> = bins.map(|e| e.unwrap().path()).collect();
        bins.sort();
        roots.extend(bins.into_iter().filter(|b| b.join("main.rs").is_file()));
    }
    roots
}

// ---------------------------------------------------------------------
// The layers.

/// The top-level modules each top-level module's code names as `crate::m`.
fn uses() -> BTreeMap<&'static str, Vec<(String, PathBuf)>> {
    let mut out = BTreeMap::new();
    for m in ORDER {
        let mut files = Vec::new();
        rust_files(&src().join(m), &mut files);
        rust_files(&src().join(format!("{m}.rs")), &mut files);
        assert!(!files.is_empty(), "no source for module {m}");
        let mut used = Vec::new();
        for f in files {
            let text = code(&std::fs::read_to_string(&f).unwrap());
            for (i, _) in text.match_indices("crate::") {
                let rest = &text[i + 7..];
                let name: String = rest
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                if ORDER.contains(&name.as_str()) && name != m {
                    used.push((name, f.clone()));
                }
            }
        }
        out.insert(m, used);
    }
    out
}

#[test]
fn each_module_uses_only_the_layers_below_it() {
    let rank = |m: &str| ORDER.iter().position(|x| *x == m).unwrap();
    let mut wrong = Vec::new();
    for (m, used) in uses() {
        for (u, f) in used {
            if rank(&u) > rank(m) {
                wrong.push(format!("{m} uses {u} ({})", f.display()));
            }
        }
    }
    assert!(wrong.is_empty(), "upward uses:\n{}", wrong.join("\n"));
}

#[test]
fn signal_ode_and_sensor_use_nothing_but_error() {
    for (m, used) in uses() {
        if m == "signal" || m == "ode" || m == "sensor" {
            let other: Vec<_> = used.iter().filter(|(u, _)| u != "error").collect();
            assert!(other.is_empty(), "{m} uses {other:?}");
        }
    }
}

#[test]
fn the_binary_only_dispatches_in_main() {
    let main = src().join("bin/drumval/main.rs");
    let lines = std::fs::read_to_string(main).unwrap().lines().count();
    assert!(
        lines <= 60,
        "main.rs has {lines} lines; the subcommands live in their own files"
    );
}

// ---------------------------------------------------------------------
// Inside the folders.

#[test]
fn no_folder_of_src_has_an_import_circle() {
    let found: Vec<String> = crate_roots().iter().flat_map(|r| circles(r)).collect();
    assert!(
        found.is_empty(),
        "import circles among the files of a folder (each child must import \
         its siblings without a loop; move the shared vocabulary below them):\n{}",
        found.join("\n")
    );
}

/// A made-up crate in a fresh folder of the system's temporary directory,
/// removed when dropped.
struct Made(PathBuf);

impl Made {
    fn new(name: &str, files: &[(&str, &str)]) -> Self {
        let dir = std::env::temp_dir().join(format!(
            "drumval-architecture-{name}-{}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        for (path, text) in files {
            let p = dir.join(path);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, text).unwrap();
        }
        Self(dir)
    }
}

impl Drop for Made {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[test]
fn the_circle_finder_catches_a_made_up_circle_and_passes_a_dag() {
    let folder = [
        ("lib.rs", "pub mod f;\n"),
        (
            "f/mod.rs",
            "mod a;\nmod b;\nmod c;\npub use a::X;\npub use b::{Y as Why, Z};\n",
        ),
    ];
    // a and b use each other by their paths.
    let direct = Made::new(
        "direct",
        &[
            folder[0],
            folder[1],
            ("f/a.rs", "use super::b::Y;\npub struct X;\n"),
            (
                "f/b.rs",
                "use super::{a::X, c};\npub struct Y;\npub struct Z;\n",
            ),
            ("f/c.rs", "pub fn z() {}\n"),
        ],
    );
    let found = circles(&direct.0);
    assert_eq!(found.len(), 1, "{found:?}");
    assert!(found[0].contains("f: a, b"), "{}", found[0]);
    assert!(
        found[0].contains("a -> b") && found[0].contains("b -> a"),
        "{}",
        found[0]
    );
    // a takes b's item through the folder's re-export, and b uses a by an
    // absolute path in an expression.
    let reexport = Made::new(
        "reexport",
        &[
            folder[0],
            folder[1],
            ("f/a.rs", "pub struct X(crate::f::Why);\n"),
            (
                "f/b.rs",
                "pub struct Y;\npub struct Z;\nfn w() { let _ = crate::f::a::X; }\n",
            ),
            ("f/c.rs", "pub fn z() {}\n"),
        ],
    );
    let found = circles(&reexport.0);
    assert_eq!(found.len(), 1, "{found:?}");
    assert!(found[0].contains("f: a, b"), "{}", found[0]);
    // b uses a and c: a DAG. Comments, strings and tests that name b from a
    // are not imports; neither is the folder re-exporting its children.
    let dag = Made::new(
        "dag",
        &[
            folder[0],
            folder[1],
            (
                "f/a.rs",
                "// use super::b::Y;\n/* super::b::Y */ pub struct X;\n\
                 pub const S: &str = \"super::b::Y {\";\npub const C: char = '{';\n\
                 #[cfg(test)]\nmod tests {\n    use super::super::b::Y;\n}\n",
            ),
            (
                "f/b.rs",
                "use super::{a::X, c};\npub struct Y;\npub struct Z;\n",
            ),
            ("f/c.rs", "pub fn z() {}\n"),
        ],
    );
    let found = circles(&dag.0);
    assert!(found.is_empty(), "{found:?}");
}

#[test]
fn the_model_imports_nothing_from_ingest() {
    let tree = Tree::new(&src());
    let mut wrong = Vec::new();
    for m in tree
        .modules
        .iter()
        .filter(|m| m.path.first().is_some_and(|p| p == "model"))
    {
        for r in references(m) {
            if tree.child_of(&[], &r).as_deref() == Some("ingest") {
                wrong.push(format!("{} uses {}", shown(&m.file), r.join("::")));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "model/ imports from ingest/:\n{}",
        wrong.join("\n")
    );
}

// ---------------------------------------------------------------------
// Sizes.

/// The functions of a source file spanning more than [`MAX_FN_LINES`]
/// lines, as (first line, name, lines): from the `fn` line to the line of
/// its closing brace, tests included.
fn long_functions(text: &str) -> Vec<(usize, String, usize)> {
    let code = code(text);
    let c: Vec<char> = code.chars().collect();
    let mut line_at = Vec::with_capacity(c.len());
    let mut line = 1;
    for &x in &c {
        line_at.push(line);
        if x == '\n' {
            line += 1;
        }
    }
    let mut out = Vec::new();
    let mut start = 0;
    for l in code.split('\n') {
        let line_start = start;
        start += l.chars().count() + 1;
        let lead = l.chars().take_while(|x| x.is_whitespace()).count();
        let l = l.trim_start();
        let mut rest = l;
        loop {
            let before = rest;
            for q in [
                "pub(crate) ",
                "pub(super) ",
                "pub ",
                "const ",
                "async ",
                "unsafe ",
            ] {
                rest = rest.strip_prefix(q).unwrap_or(rest);
            }
            if let Some(r) = rest.strip_prefix("extern \"_\" ") {
                rest = r;
            }
            if rest == before {
                break;
            }
        }
        let Some(after) = rest.strip_prefix("fn ") else {
            continue;
        };
        let name: String = after.chars().take_while(|&x| is_ident(x)).collect();
        let i =
            line_start + lead + l.chars().count() - after.chars().count() + name.chars().count();
        let mut j = i;
        while j < c.len() && c[j] != '{' && c[j] != ';' {
            j = if c[j] == '(' || c[j] == '[' {
                matching(&c, j)
            } else {
                j + 1
            };
        }
        if j >= c.len() || c[j] == ';' {
            continue;
        }
        let end = matching(&c, j) - 1;
        let n = line_at[end.min(c.len() - 1)] - line_at[i] + 1;
        if n > MAX_FN_LINES {
            out.push((line_at[i], name, n));
        }
    }
    out
}

#[test]
fn no_source_file_is_over_600_lines_of_code_and_no_function_over_80() {
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    let (mut big, mut long) = (Vec::new(), Vec::new());
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let loc = without_tests(&code(&text))
            .lines()
            .filter(|l| !l.trim().is_empty())
            .count();
        if loc > MAX_FILE_LOC {
            big.push(format!("  {}: {loc} lines of code", shown(f)));
        }
        for (line, name, n) in long_functions(&text) {
            long.push(format!("  {}:{line} fn {name}: {n} lines", shown(f)));
        }
    }
    assert!(
        big.is_empty() && long.is_empty(),
        "files over {MAX_FILE_LOC} lines of code (tests aside):\n{}\n\
         functions over {MAX_FN_LINES} lines:\n{}",
        big.join("\n"),
        long.join("\n")
    );
}
