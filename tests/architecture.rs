//! The layout is the architecture (STYLE.md 1 and 15): this test reads `src/` and holds the
//! module graph to it.
//!
//! - No import cycle among sibling modules, at any level: the top-level modules, the files
//!   of `scene/`, of `gpu/`, of `tools/shard/` and so on. A module and its own submodules
//!   are one unit (a `mod.rs` and its children may use each other).
//! - No import from a lower floor to a higher one ([`FLOORS`]), and every top-level module
//!   is on a floor, so a new one has to be placed.
//! - `scene/mesh` knows no file format and no built-in shape ([`MESH_KNOWS_NONE_OF`]).
//!
//! An import is any path in the library's code (`#[cfg(test)]` items aside): a `use`, or a
//! path written inline (`crate::gpu::host::...`, `super::obj::load`), resolved through
//! `pub use` re-exports to the file that defines the item. A `mod.rs` re-exporting its own
//! children is their facade, not an import. Comments and strings are skipped, so a doc link
//! is not an import. What must stay for now is in [`ALLOWED`], each entry with its reason,
//! and an entry that no longer matches an import fails too, so the list only shrinks.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The floors, lowest first. A module may import from its own floor or a lower one.
/// `error` is below everything; `image` (which names `scene::Encoding`), `layers` (which
/// reads `shading::Prepared`) and `report` (which names `gpu`'s plan types) sit beside the
/// engine floors they read from. Same-floor cycles are caught by the cycle check.
const FLOORS: &[(&str, u32)] = &[
    ("error", 0),
    ("scene", 1),
    ("shading", 2),
    ("image", 2),
    ("layers", 2),
    ("cpu", 3),
    ("analytic", 3),
    ("gpu", 3),
    ("report", 3),
    ("render", 4),
    ("tools", 5),
];

/// What `scene/mesh` must not import: the mesh sources. They build meshes through `mesh`;
/// `scene/load` chooses among them.
const MESH_KNOWS_NONE_OF: &[&str] = &[
    "scene/obj",
    "scene/obj_text",
    "scene/mtl",
    "scene/lines",
    "scene/ply",
    "scene/shapes",
    "scene/load",
];

/// Imports that break a rule and stay for now: `(from, to, why)`, file modules as
/// `dir/file`. Each one is dropped from the graph before the checks.
const ALLOWED: &[(&str, &str, &str)] = &[
    (
        "scene/obj",
        "gpu/host",
        "upward: the heap policy guard held while an OBJ is read; gpu::host is malloc tuning \
         through libc, and its unsafe calls must stay in gpu/, the one module allowed unsafe",
    ),
    (
        "shading",
        "gpu/host",
        "upward: the heap handed back after loading (release_freed_heap); as scene/obj",
    ),
];

type Module = Vec<String>;

fn name(m: &[String]) -> String {
    if m.is_empty() {
        "lib".into()
    } else {
        m.join("/")
    }
}

/// Every library source file under `src/` (not `main.rs` and `cli/`, the binary), by module
/// path.
fn modules(src: &Path) -> BTreeMap<Module, PathBuf> {
    fn walk(dir: &Path, src: &Path, out: &mut BTreeMap<Module, PathBuf>) {
        let mut entries: Vec<_> = std::fs::read_dir(dir)
            .expect("src/ is readable")
            .map(|e| e.expect("a directory entry").path())
            .collect();
        entries.sort();
        for path in entries {
            if path.is_dir() {
                walk(&path, src, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let rel = path.strip_prefix(src).expect("under src/");
                let mut parts: Module = rel
                    .with_extension("")
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect();
                // The binary: `main.rs` and its front end in `cli/`.
                if parts == ["main"] || parts.first().is_some_and(|p| p == "cli") {
                    continue;
                }
                if matches!(parts.last().map(String::as_str), Some("mod" | "lib")) {
                    parts.pop();
                }
                out.insert(parts, path);
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(src, src, &mut out);
    out
}

fn is_ident(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

/// The source with comments, strings and character literals blanked out (newlines kept).
fn strip(src: &str) -> String {
    let b = src.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    let blank = |out: &mut Vec<u8>, from: &[u8]| {
        out.extend(from.iter().map(|&c| if c == b'\n' { b'\n' } else { b' ' }))
    };
    while i < b.len() {
        let prev = |k: usize| i.checked_sub(k).map(|j| b[j]);
        if b[i..].starts_with(b"//") {
            let end = b[i..]
                .iter()
                .position(|&c| c == b'\n')
                .map_or(b.len(), |p| i + p);
            blank(&mut out, &b[i..end]);
            i = end;
        } else if b[i..].starts_with(b"/*") {
            let (mut depth, mut j) = (0, i);
            while j < b.len() {
                if b[j..].starts_with(b"/*") {
                    depth += 1;
                    j += 2;
                } else if b[j..].starts_with(b"*/") {
                    depth -= 1;
                    j += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    j += 1;
                }
            }
            blank(&mut out, &b[i..j]);
            i = j;
        } else if b[i] == b'r'
            // `r"`, `r#"` or `br"`, not the end of a name such as `for`.
            && match prev(1) {
                Some(b'b') => !prev(2).is_some_and(is_ident),
                Some(p) => !is_ident(p),
                None => true,
            }
            && b[i + 1..]
                .iter()
                .position(|&c| c != b'#')
                .is_some_and(|n| b[i + 1 + n] == b'"')
        {
            let hashes = b[i + 1..].iter().take_while(|&&c| c == b'#').count();
            let mut close = vec![b'"'];
            close.extend(std::iter::repeat_n(b'#', hashes));
            let start = i + 2 + hashes;
            let end = b[start..]
                .windows(close.len())
                .position(|w| w == close)
                .map_or(b.len(), |p| start + p + close.len());
            blank(&mut out, &b[i..end]);
            i = end;
        } else if b[i] == b'"' {
            let mut j = i + 1;
            while j < b.len() && b[j] != b'"' {
                j += if b[j] == b'\\' { 2 } else { 1 };
            }
            let end = (j + 1).min(b.len());
            blank(&mut out, &b[i..end]);
            i = end;
        } else if b[i] == b'\'' {
            // A character literal, or a lifetime (kept: it holds no path).
            let end = if b.get(i + 1) == Some(&b'\\') {
                // The escaped character is at i + 2 (it may be a quote).
                b.get(i + 3..)
                    .and_then(|rest| rest.iter().position(|&c| c == b'\''))
                    .map(|p| i + 4 + p)
            } else {
                let c = src[i + 1..].chars().next().map_or(1, char::len_utf8);
                (b.get(i + 1 + c) == Some(&b'\'')).then_some(i + 2 + c)
            };
            match end {
                Some(end) => {
                    blank(&mut out, &b[i..end]);
                    i = end;
                }
                None => {
                    out.push(b[i]);
                    i += 1;
                }
            }
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// The code without its `#[cfg(test)]` items.
fn without_tests(code: &str) -> String {
    const ATTR: &str = "#[cfg(test)]";
    let mut out = String::new();
    let mut rest = code;
    while let Some(at) = rest.find(ATTR) {
        out.push_str(&rest[..at]);
        let item = &rest[at + ATTR.len()..];
        let mut depth = 0;
        let mut end = item.len();
        for (k, c) in item.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = k + 1;
                        break;
                    }
                }
                ';' if depth == 0 => {
                    end = k + 1;
                    break;
                }
                _ => {}
            }
        }
        rest = &item[end..];
    }
    out.push_str(rest);
    out
}

/// Identifiers and the punctuation paths are made of; anything else is a `.` token.
fn tokens(code: &str) -> Vec<String> {
    let b = code.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if is_ident(b[i]) {
            let start = i;
            while i < b.len() && is_ident(b[i]) {
                i += 1;
            }
            out.push(code[start..i].to_string());
        } else if b[i..].starts_with(b"::") {
            out.push("::".into());
            i += 2;
        } else if b[i].is_ascii_whitespace() {
            i += 1;
        } else {
            out.push(match b[i] {
                b'{' | b'}' | b',' | b';' | b'*' | b'(' | b')' => (b[i] as char).to_string(),
                _ => ".".into(),
            });
            i += 1;
        }
    }
    out
}

/// One path a `use` names: its segments, its alias, and whether it is a `pub` re-export.
struct Use {
    path: Vec<String>,
    alias: Option<String>,
    public: bool,
}

/// Parses a use tree at `t[*i..]` under `prefix`, up to (not past) its `,`, `}` or `;`.
fn use_tree(t: &[String], i: &mut usize, prefix: &[String], public: bool, out: &mut Vec<Use>) {
    let mut path = prefix.to_vec();
    loop {
        match t.get(*i).map(String::as_str) {
            Some("{") => {
                *i += 1;
                while t.get(*i).is_some_and(|s| s != "}") {
                    use_tree(t, i, &path, public, out);
                    if t.get(*i).is_some_and(|s| s == ",") {
                        *i += 1;
                    }
                }
                *i += 1;
                return;
            }
            Some("*") => {
                *i += 1;
                path.push("*".into());
                break;
            }
            Some(s) if s.bytes().all(is_ident) => {
                path.push(s.to_string());
                *i += 1;
                if t.get(*i).is_some_and(|s| s == "::") {
                    *i += 1;
                    continue;
                }
                break;
            }
            _ => return,
        }
    }
    let mut alias = None;
    if t.get(*i).is_some_and(|s| s == "as") {
        alias = t.get(*i + 1).cloned();
        *i += 2;
    }
    out.push(Use {
        path,
        alias,
        public,
    });
}

/// What a file's code names: its `use` paths and its inline paths (`a::b::c`).
fn paths(code: &str) -> (Vec<Use>, Vec<Vec<String>>) {
    let t = tokens(code);
    let (mut uses, mut inline) = (Vec::new(), Vec::new());
    let mut i = 0;
    while i < t.len() {
        if t[i] == "use" {
            // `pub use`, `pub(crate) use`, `pub(super) use`, `pub(in path) use`.
            let public = i >= 1
                && (t[i - 1] == "pub"
                    || (t[i - 1] == ")" && {
                        let open = t[..i].iter().rposition(|s| s == "(");
                        open.is_some_and(|o| o >= 1 && t[o - 1] == "pub")
                    }));
            i += 1;
            while i < t.len() && t[i] != ";" {
                let before = i;
                use_tree(&t, &mut i, &[], public, &mut uses);
                if t.get(i).is_some_and(|s| s == ",") || i == before {
                    i += 1;
                }
            }
        } else if t[i].bytes().all(is_ident)
            && t.get(i + 1).is_some_and(|s| s == "::")
            && (i == 0 || t[i - 1] != "::")
        {
            let mut path = vec![t[i].clone()];
            i += 1;
            while t.get(i).is_some_and(|s| s == "::")
                && t.get(i + 1).is_some_and(|s| s.bytes().all(is_ident))
            {
                path.push(t[i + 1].clone());
                i += 2;
            }
            inline.push(path);
            continue;
        }
        i += 1;
    }
    (uses, inline)
}

struct Graph {
    /// File-level imports: `(from, to)` and an example of the path behind it.
    edges: BTreeMap<(Module, Module), String>,
}

impl Graph {
    fn of(src: &Path) -> Graph {
        let files = modules(src);
        let known: BTreeSet<Module> = files.keys().cloned().collect();
        let code: BTreeMap<Module, String> = files
            .iter()
            .map(|(m, p)| {
                let text = std::fs::read_to_string(p).expect("a readable source file");
                (m.clone(), without_tests(&strip(&text)))
            })
            .collect();
        let parsed: BTreeMap<&Module, _> = code.iter().map(|(m, c)| (m, paths(c))).collect();

        // A path in `module` made absolute (from the crate root); `None` for another crate.
        let absolute = |module: &Module, segs: &[String]| -> Option<Vec<String>> {
            let first = segs.first()?;
            match first.as_str() {
                "crate" => Some(segs[1..].to_vec()),
                "self" | "super" => {
                    let mut base = module.clone();
                    let mut k = 0;
                    while k < segs.len() && (segs[k] == "self" || segs[k] == "super") {
                        if segs[k] == "super" {
                            base.pop();
                        }
                        k += 1;
                    }
                    base.extend_from_slice(&segs[k..]);
                    Some(base)
                }
                _ => {
                    let mut child = module.clone();
                    child.push(first.clone());
                    known.contains(&child).then(|| {
                        let mut p = module.clone();
                        p.extend_from_slice(segs);
                        p
                    })
                }
            }
        };

        // Re-exports: module -> name -> absolute path.
        let mut reexports: BTreeMap<Module, BTreeMap<String, Vec<String>>> = BTreeMap::new();
        for (&m, (uses, _)) in &parsed {
            for u in uses.iter().filter(|u| u.public) {
                let Some(mut a) = absolute(m, &u.path) else {
                    continue;
                };
                if a.last().is_some_and(|s| s == "*") {
                    continue;
                }
                if a.last().is_some_and(|s| s == "self") {
                    a.pop();
                }
                let Some(last) = a.last().cloned() else {
                    continue;
                };
                let key = u.alias.clone().unwrap_or(last);
                reexports.entry(m.clone()).or_default().insert(key, a);
            }
        }

        // The file module that defines what an absolute path names, and whether the path
        // names that module itself (rather than an item in it).
        fn resolve(
            a: &[String],
            known: &BTreeSet<Module>,
            reexports: &BTreeMap<Module, BTreeMap<String, Vec<String>>>,
            depth: u32,
        ) -> (Module, bool) {
            let mut cur: Module = Vec::new();
            for (k, s) in a.iter().enumerate() {
                let mut next = cur.clone();
                next.push(s.clone());
                if known.contains(&next) {
                    cur = next;
                    continue;
                }
                if let Some(target) = reexports.get(&cur).and_then(|r| r.get(s)) {
                    if depth < 16 {
                        let mut full = target.clone();
                        full.extend_from_slice(&a[k + 1..]);
                        return resolve(&full, known, reexports, depth + 1);
                    }
                }
                return (cur, false);
            }
            (cur, true)
        }

        let mut edges = BTreeMap::new();
        for (&m, (uses, inline)) in &parsed {
            let mut add = |to: Module, why: String| {
                if !to.is_empty() && &to != m {
                    edges.entry((m.clone(), to)).or_insert(why);
                }
            };
            // Names a `use` brought in that are modules, for inline paths through them.
            let mut local: BTreeMap<String, Module> = BTreeMap::new();
            for u in uses {
                let Some(mut a) = absolute(m, &u.path) else {
                    continue;
                };
                if a.last().is_some_and(|s| s == "*" || s == "self") {
                    a.pop();
                }
                let (to, whole) = resolve(&a, &known, &reexports, 0);
                if let (true, Some(last)) = (whole, a.last()) {
                    local.insert(u.alias.clone().unwrap_or(last.clone()), to.clone());
                }
                if u.public && to.starts_with(m) {
                    continue; // a facade re-exporting its own children
                }
                add(to, format!("use {}", u.path.join("::")));
            }
            for p in inline {
                let a = match local.get(&p[0]) {
                    Some(module) => {
                        let mut a = module.clone();
                        a.extend_from_slice(&p[1..]);
                        Some(a)
                    }
                    None => absolute(m, p),
                };
                if let Some(a) = a {
                    add(resolve(&a, &known, &reexports, 0).0, p.join("::"));
                }
            }
        }
        Graph { edges }
    }

    fn load() -> Graph {
        Graph::of(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"))
    }

    /// The edges the checks see: all but the allowed ones.
    fn checked(&self) -> impl Iterator<Item = (&Module, &Module, &String)> {
        self.edges
            .iter()
            .map(|((a, b), w)| (a, b, w))
            .filter(|(a, b, _)| {
                !ALLOWED
                    .iter()
                    .any(|(from, to, _)| name(a) == *from && name(b) == *to)
            })
    }
}

fn floor(top: &str) -> Option<u32> {
    FLOORS.iter().find(|(m, _)| *m == top).map(|&(_, f)| f)
}

#[test]
fn the_graph_is_read() {
    // A guard on the parser: imports known to exist are found, through `use`, inline
    // paths, `super::` and re-exports.
    let g = Graph::load();
    for (from, to) in [
        ("scene/obj", "scene/mesh"),
        ("scene/load", "scene/ply"),
        ("scene/load", "scene/shapes"),
        ("shading", "scene/mesh"),
        ("render", "gpu"),
        ("render", "error"),
        ("tools/shard/study", "tools/shard/manifest"),
    ] {
        assert!(
            g.edges
                .keys()
                .any(|(a, b)| name(a) == from && name(b) == to),
            "the import {from} -> {to} was not found: is the parser in tests/architecture.rs \
             still reading src/?"
        );
    }
}

#[test]
fn no_import_cycles() {
    let g = Graph::load();
    // Siblings under a common parent: `a/b/x -> a/c/y` is `a/b -> a/c` under `a`.
    let mut sib: BTreeMap<Module, BTreeSet<Module>> = BTreeMap::new();
    let mut behind: BTreeMap<(Module, Module), Vec<String>> = BTreeMap::new();
    for (a, b, why) in g.checked() {
        let k = a.iter().zip(b).take_while(|(x, y)| x == y).count();
        if k == a.len() || k == b.len() {
            continue; // a module and its own submodules are one unit
        }
        let (x, y) = (a[..=k].to_vec(), b[..=k].to_vec());
        sib.entry(x.clone()).or_default().insert(y.clone());
        behind
            .entry((x, y))
            .or_default()
            .push(format!("{} -> {} ({why})", name(a), name(b)));
    }
    // Tarjan's strongly connected components.
    struct Tarjan<'a> {
        g: &'a BTreeMap<Module, BTreeSet<Module>>,
        index: BTreeMap<Module, usize>,
        low: BTreeMap<Module, usize>,
        stack: Vec<Module>,
        on: BTreeSet<Module>,
        found: Vec<Vec<Module>>,
    }
    impl Tarjan<'_> {
        fn visit(&mut self, v: &Module) {
            let n = self.index.len();
            self.index.insert(v.clone(), n);
            self.low.insert(v.clone(), n);
            self.stack.push(v.clone());
            self.on.insert(v.clone());
            for w in self.g.get(v).into_iter().flatten() {
                if !self.index.contains_key(w) {
                    self.visit(w);
                    let l = self.low[v].min(self.low[w]);
                    self.low.insert(v.clone(), l);
                } else if self.on.contains(w) {
                    let l = self.low[v].min(self.index[w]);
                    self.low.insert(v.clone(), l);
                }
            }
            if self.low[v] == self.index[v] {
                let mut comp = Vec::new();
                while let Some(w) = self.stack.pop() {
                    self.on.remove(&w);
                    let done = &w == v;
                    comp.push(w);
                    if done {
                        break;
                    }
                }
                if comp.len() > 1 {
                    self.found.push(comp);
                }
            }
        }
    }
    let mut t = Tarjan {
        g: &sib,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on: BTreeSet::new(),
        found: Vec::new(),
    };
    for v in sib.keys() {
        if !t.index.contains_key(v) {
            t.visit(v);
        }
    }
    let mut report = String::new();
    for comp in &t.found {
        let mut names: Vec<String> = comp.iter().map(|m| name(m)).collect();
        names.sort();
        report += &format!("cycle among {}:\n", names.join(", "));
        for ((x, y), lines) in &behind {
            if comp.contains(x) && comp.contains(y) {
                for l in lines {
                    report += &format!("    {l}\n");
                }
            }
        }
    }
    assert!(report.is_empty(), "import cycles in src/:\n{report}");
}

#[test]
fn no_upward_imports() {
    let g = Graph::load();
    let files = modules(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"));
    let unplaced: BTreeSet<&str> = files
        .keys()
        .filter_map(|m| m.first().map(String::as_str))
        .filter(|top| floor(top).is_none())
        .collect();
    assert!(
        unplaced.is_empty(),
        "top-level modules on no floor: {unplaced:?}; place them in FLOORS in \
         tests/architecture.rs (and in docs/architecture.md)"
    );
    let up: Vec<String> = g
        .checked()
        .filter(|(a, b, _)| match (a.first(), b.first()) {
            (Some(x), Some(y)) => floor(x) < floor(y),
            _ => false,
        })
        .map(|(a, b, why)| format!("{} -> {} ({why})", name(a), name(b)))
        .collect();
    assert!(
        up.is_empty(),
        "imports from a lower floor to a higher one (FLOORS in tests/architecture.rs):\n    {}",
        up.join("\n    ")
    );
}

#[test]
fn mesh_knows_no_file_format() {
    let g = Graph::load();
    let bad: Vec<String> = g
        .checked()
        .filter(|(a, b, _)| name(a) == "scene/mesh" && MESH_KNOWS_NONE_OF.contains(&&*name(b)))
        .map(|(_, b, why)| format!("scene/mesh -> {} ({why})", name(b)))
        .collect();
    assert!(
        bad.is_empty(),
        "scene/mesh imports a mesh source; the sources build meshes through mesh, and \
         scene/load dispatches:\n    {}",
        bad.join("\n    ")
    );
}

#[test]
fn the_allow_list_is_current() {
    let g = Graph::load();
    let stale: Vec<String> = ALLOWED
        .iter()
        .filter(|(from, to, _)| {
            !g.edges
                .keys()
                .any(|(a, b)| name(a) == *from && name(b) == *to)
        })
        .map(|(from, to, _)| format!("{from} -> {to}"))
        .collect();
    assert!(
        stale.is_empty(),
        "ALLOWED in tests/architecture.rs lists imports that are gone; remove them:\n    {}",
        stale.join("\n    ")
    );
}
