//! The shape of `src/`, checked: no import cycle between its files, no file longer
//! than ARCHITECTURE.md allows, and no two OpenAPI schemas of one name. Reads the
//! sources with `syn`; runs nothing.
//!
//! A file depends on another when it names an item of it: a `use` (re-exports
//! included) or a path in code (`crate::a::b::f`, `super::x`, `child::y`). `mod x;`
//! alone is not a dependency. A path is resolved to the deepest file module it
//! names, so `crate::plan::Foo` is a dependency on `plan/mod.rs` even when `Foo` is
//! re-exported there from elsewhere (and `plan/mod.rs` then depends on that file).
//! Items under `#[cfg(test)]` are left out: nothing imports a test module, so a
//! unit test that drives the whole pipeline from a low-level file ties no knot.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use syn::visit::Visit;

/// Longest a file in `src/` may be without a word in ARCHITECTURE.md.
const MAX_LINES: usize = 700;

struct Module {
    file: PathBuf,
    /// Child modules: declared with `mod x;` (files) or inline.
    children: BTreeSet<String>,
}

/// Every file module of the crate, by its path (`["plan", "grid"]`).
fn modules(src: &Path) -> BTreeMap<Vec<String>, Module> {
    let mut out = BTreeMap::new();
    let mut stack = vec![(Vec::<String>::new(), src.join("lib.rs"))];
    while let Some((path, file)) = stack.pop() {
        let text = std::fs::read_to_string(&file).unwrap();
        let ast = syn::parse_file(&text).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        let dir = if path.is_empty() || file.ends_with("mod.rs") {
            file.parent().unwrap().to_path_buf()
        } else {
            file.with_extension("")
        };
        let mut children = BTreeSet::new();
        for item in &ast.items {
            if let syn::Item::Mod(m) = item {
                let name = m.ident.to_string();
                children.insert(name.clone());
                if m.content.is_none() {
                    let mut child = path.clone();
                    child.push(name.clone());
                    let flat = dir.join(format!("{name}.rs"));
                    let nested = dir.join(&name).join("mod.rs");
                    let f = if flat.exists() { flat } else { nested };
                    stack.push((child, f));
                }
            }
        }
        out.insert(path, Module { file, children });
    }
    out
}

/// Collects the module paths a file names, resolved to absolute module paths.
struct Refs<'a> {
    mods: &'a BTreeMap<Vec<String>, Module>,
    /// The module the visitor is in (inline modules push onto the file's path).
    here: Vec<String>,
    /// Child names of inline modules entered, per level.
    inline_children: Vec<BTreeSet<String>>,
    found: BTreeSet<Vec<String>>,
}

impl Refs<'_> {
    fn children_of_here(&self) -> BTreeSet<String> {
        let mut c = self
            .mods
            .get(&self.here)
            .map(|m| m.children.clone())
            .unwrap_or_default();
        if let Some(extra) = self.inline_children.last() {
            c.extend(extra.iter().cloned());
        }
        c
    }

    /// Turns a path's leading segments into an absolute module path, if it is one
    /// of ours (`crate::`, `super::`, `self::` or a child module's name).
    fn resolve(&mut self, segs: &[String]) {
        let mut abs = self.here.clone();
        let mut rest = segs;
        match rest.first().map(String::as_str) {
            Some("crate") => {
                abs.clear();
                rest = &rest[1..];
            }
            Some("super") => {
                while rest.first().map(String::as_str) == Some("super") {
                    abs.pop();
                    rest = &rest[1..];
                }
            }
            Some("self") => rest = &rest[1..],
            Some(first) if self.children_of_here().contains(first) => {}
            _ => return,
        }
        abs.extend(rest.iter().cloned());
        self.found.insert(abs);
    }

    fn use_tree(&mut self, prefix: &mut Vec<String>, tree: &syn::UseTree) {
        match tree {
            syn::UseTree::Path(p) => {
                prefix.push(p.ident.to_string());
                self.use_tree(prefix, &p.tree);
                prefix.pop();
            }
            syn::UseTree::Name(n) => {
                prefix.push(n.ident.to_string());
                self.resolve(&prefix.clone());
                prefix.pop();
            }
            syn::UseTree::Rename(r) => {
                prefix.push(r.ident.to_string());
                self.resolve(&prefix.clone());
                prefix.pop();
            }
            syn::UseTree::Glob(_) => self.resolve(&prefix.clone()),
            syn::UseTree::Group(g) => {
                for t in &g.items {
                    self.use_tree(prefix, t);
                }
            }
        }
    }
}

fn is_test_only(attrs: &[syn::Attribute]) -> bool {
    attrs.iter().any(|a| {
        a.path().is_ident("cfg")
            && a.parse_args::<syn::Meta>()
                .is_ok_and(|m| m.path().is_ident("test"))
    })
}

impl<'ast> Visit<'ast> for Refs<'_> {
    fn visit_item(&mut self, i: &'ast syn::Item) {
        let attrs = match i {
            syn::Item::Mod(m) => &m.attrs,
            syn::Item::Fn(f) => &f.attrs,
            syn::Item::Use(u) => &u.attrs,
            syn::Item::Impl(x) => &x.attrs,
            _ => return syn::visit::visit_item(self, i),
        };
        if !is_test_only(attrs) {
            syn::visit::visit_item(self, i);
        }
    }

    fn visit_item_use(&mut self, u: &'ast syn::ItemUse) {
        self.use_tree(&mut Vec::new(), &u.tree);
    }

    fn visit_path(&mut self, p: &'ast syn::Path) {
        let segs: Vec<String> = p.segments.iter().map(|s| s.ident.to_string()).collect();
        self.resolve(&segs);
        syn::visit::visit_path(self, p);
    }

    /// `pub(super)` and `pub(in crate::x)` say who may look, not what is used.
    fn visit_visibility(&mut self, _: &'ast syn::Visibility) {}

    fn visit_item_mod(&mut self, m: &'ast syn::ItemMod) {
        if let Some((_, items)) = &m.content {
            self.here.push(m.ident.to_string());
            let kids = items
                .iter()
                .filter_map(|i| match i {
                    syn::Item::Mod(m) => Some(m.ident.to_string()),
                    _ => None,
                })
                .collect();
            self.inline_children.push(kids);
            for i in items {
                self.visit_item(i);
            }
            self.inline_children.pop();
            self.here.pop();
        }
    }
}

/// File -> the files it depends on (paths relative to the crate root).
fn dependency_graph() -> BTreeMap<String, BTreeSet<String>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mods = modules(&root.join("src"));
    let rel = |f: &Path| f.strip_prefix(root).unwrap().display().to_string();
    let mut graph = BTreeMap::new();
    for (path, m) in &mods {
        let ast = syn::parse_file(&std::fs::read_to_string(&m.file).unwrap()).unwrap();
        let mut refs = Refs {
            mods: &mods,
            here: path.clone(),
            inline_children: Vec::new(),
            found: BTreeSet::new(),
        };
        refs.visit_file(&ast);
        let mut deps = BTreeSet::new();
        for target in refs.found {
            // The deepest file module the path names.
            let owner = (0..=target.len())
                .rev()
                .map(|n| &target[..n])
                .find_map(|p| mods.get(p))
                .expect("the crate root owns every path");
            if owner.file != m.file {
                deps.insert(rel(&owner.file));
            }
        }
        graph.insert(rel(&m.file), deps);
    }
    graph
}

/// Tarjan's strongly connected components with more than one file.
fn cycles(graph: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    struct St<'g> {
        g: &'g BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'g str, usize>,
        low: BTreeMap<&'g str, usize>,
        stack: Vec<&'g str>,
        on: BTreeSet<&'g str>,
        out: Vec<Vec<String>>,
    }
    fn visit<'g>(s: &mut St<'g>, v: &'g str) {
        let i = s.index.len();
        s.index.insert(v, i);
        s.low.insert(v, i);
        s.stack.push(v);
        s.on.insert(v);
        for w in s.g.get(v).into_iter().flatten() {
            let w = w.as_str();
            if !s.index.contains_key(w) {
                visit(s, w);
                let lw = s.low[w];
                let lv = s.low.get_mut(v).unwrap();
                *lv = (*lv).min(lw);
            } else if s.on.contains(w) {
                let iw = s.index[w];
                let lv = s.low.get_mut(v).unwrap();
                *lv = (*lv).min(iw);
            }
        }
        if s.low[v] == s.index[v] {
            let mut comp = Vec::new();
            loop {
                let w = s.stack.pop().unwrap();
                s.on.remove(w);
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
    let mut s = St {
        g: graph,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on: BTreeSet::new(),
        out: Vec::new(),
    };
    for v in graph.keys() {
        if !s.index.contains_key(v.as_str()) {
            visit(&mut s, v);
        }
    }
    s.out
}

#[test]
fn no_import_cycle_between_files() {
    let graph = dependency_graph();
    let found = cycles(&graph);
    let mut msg = String::new();
    for c in &found {
        msg.push_str(&format!("\ncycle of {} files:\n", c.len()));
        for f in c {
            let inside: Vec<_> = graph[f].iter().filter(|d| c.contains(d)).collect();
            msg.push_str(&format!("  {f} -> {inside:?}\n"));
        }
    }
    assert!(found.is_empty(), "import cycles in src/:{msg}");
}

#[test]
fn the_cycle_check_finds_a_cycle() {
    let mut g = BTreeMap::new();
    let set = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<BTreeSet<_>>();
    g.insert("a".to_string(), set(&["b"]));
    g.insert("b".to_string(), set(&["c"]));
    g.insert("c".to_string(), set(&["a", "d"]));
    g.insert("d".to_string(), set(&[]));
    assert_eq!(cycles(&g), vec![vec!["a", "b", "c"]]);
    g.get_mut("c").unwrap().remove("a");
    assert!(cycles(&g).is_empty());
}

#[test]
fn the_graph_sees_uses_paths_and_reexports() {
    let g = dependency_graph();
    // `plan/mod.rs` re-exports the request types; the API, which runs jobs, must
    // be seen to depend on them.
    assert!(
        g["src/plan/mod.rs"].contains("src/plan/request.rs"),
        "a re-export was not seen: {:?}",
        g["src/plan/mod.rs"]
    );
    assert!(
        g.iter()
            .any(|(f, d)| f.starts_with("src/api/") && d.iter().any(|x| x.starts_with("src/jobs/"))),
        "the API's imports of jobs were not seen"
    );
}

#[test]
fn no_file_in_src_is_longer_than_architecture_allows() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let arch = std::fs::read_to_string(root.join("ARCHITECTURE.md")).unwrap();
    let mut long = Vec::new();
    let mut stack = vec![root.join("src")];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let n = std::fs::read_to_string(&p).unwrap().lines().count();
                let rel = p.strip_prefix(root).unwrap().display().to_string();
                if n > MAX_LINES && !arch.contains(&format!("`{rel}`")) {
                    long.push(format!("{rel}: {n} lines"));
                }
            }
        }
    }
    long.sort();
    assert!(
        long.is_empty(),
        "files over {MAX_LINES} lines that ARCHITECTURE.md does not name (as `src/...`): {long:#?}"
    );
}

/// The name a `#[derive(ToSchema)]` item is published under: `#[schema(as = X)]`'s
/// last segment, else the item's own name.
fn schema_name(attrs: &[syn::Attribute], ident: &syn::Ident) -> Option<String> {
    let derives_schema = attrs.iter().any(|a| {
        a.path().is_ident("derive")
            && a.parse_args_with(
                syn::punctuated::Punctuated::<syn::Path, syn::Token![,]>::parse_terminated,
            )
            .is_ok_and(|ps| ps.iter().any(|p| p.is_ident("ToSchema")))
    });
    if !derives_schema {
        return None;
    }
    let mut name = ident.to_string();
    for a in attrs.iter().filter(|a| a.path().is_ident("schema")) {
        let _ = a.parse_nested_meta(|m| {
            if m.path.is_ident("as") {
                let p: syn::Path = m.value()?.parse()?;
                name = p.segments.last().unwrap().ident.to_string();
            } else if m.input.peek(syn::Token![=]) {
                let _: syn::Expr = m.value()?.parse()?;
            }
            Ok(())
        });
    }
    Some(name)
}

/// utoipa keeps one schema per name and drops the others silently (that once
/// published the wrong one), so every `ToSchema` type needs a name of its own.
#[test]
fn no_two_schemas_share_a_name() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mods = modules(&root.join("src"));
    let mut seen: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for m in mods.values() {
        let ast = syn::parse_file(&std::fs::read_to_string(&m.file).unwrap()).unwrap();
        let rel = m.file.strip_prefix(root).unwrap().display().to_string();
        let mut stack: Vec<&syn::Item> = ast.items.iter().collect();
        while let Some(item) = stack.pop() {
            let named = match item {
                syn::Item::Struct(s) => schema_name(&s.attrs, &s.ident),
                syn::Item::Enum(e) => schema_name(&e.attrs, &e.ident),
                syn::Item::Mod(syn::ItemMod {
                    content: Some((_, items)),
                    ..
                }) => {
                    stack.extend(items);
                    None
                }
                _ => None,
            };
            if let Some(n) = named {
                seen.entry(n).or_default().push(rel.clone());
            }
        }
    }
    assert!(seen.len() > 50, "too few schemas found: {}", seen.len());
    assert_eq!(
        seen.get("AnyAngleSmoothingReport").map(Vec::len),
        Some(1),
        "`#[schema(as = ...)]` was not read"
    );
    let clashes: Vec<_> = seen.iter().filter(|(_, files)| files.len() > 1).collect();
    assert!(clashes.is_empty(), "schemas sharing a name: {clashes:#?}");
}
