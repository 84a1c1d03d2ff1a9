//! The shape of the source, checked: modules depend on each other one way
//! (no import cycle between sibling modules anywhere in `src/`), and no
//! function is longer than 150 lines. Reads the source text; needs no device.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// One crate's modules: module path -> (file, its text without comments and tests).
type Modules = BTreeMap<Vec<String>, (PathBuf, String)>;

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// `src/a/b.rs` -> [a, b]; `src/a/mod.rs` -> [a]; the crate roots -> [].
fn module_path(file: &Path) -> Vec<String> {
    let rel = file.strip_prefix("src").unwrap();
    let mut parts: Vec<String> = rel
        .iter()
        .map(|p| p.to_string_lossy().trim_end_matches(".rs").to_owned())
        .collect();
    if matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        parts.pop();
    }
    parts
}

/// The code that counts for dependencies: comments dropped, and the unit
/// tests at the end of a file (`#[cfg(test)] mod tests { ... }`) cut off.
fn code_of(text: &str) -> String {
    let mut out = String::new();
    let mut lines = text.lines().peekable();
    while let Some(line) = lines.next() {
        if line.trim() == "#[cfg(test)]"
            && lines
                .peek()
                .is_some_and(|l| l.trim_start().starts_with("mod tests {"))
        {
            break;
        }
        let code = match line.find("//") {
            Some(i) if !line[..i].contains('"') => &line[..i],
            _ => line,
        };
        out.push_str(code);
        out.push('\n');
    }
    out
}

/// The lib crate (everything but the binary's `main.rs` and `cli/`) and the binary crate.
fn crates() -> [Modules; 2] {
    let mut files = Vec::new();
    rust_files(Path::new("src"), &mut files);
    let mut lib = Modules::new();
    let mut bin = Modules::new();
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        let path = module_path(&f);
        let is_bin = f == Path::new("src/main.rs") || f.starts_with("src/cli");
        let entry = (f.clone(), code_of(&text));
        if is_bin {
            bin.insert(path, entry);
        } else {
            lib.insert(path, entry);
        }
    }
    [lib, bin]
}

fn ident(s: &str) -> (&str, &str) {
    let end = s
        .find(|c: char| !(c.is_alphanumeric() || c == '_'))
        .unwrap_or(s.len());
    (&s[..end], &s[end..])
}

/// Every path that starts with `crate::` or `super::` in `code`, as written
/// (`use crate::{a, b::c}` gives `crate::a` and `crate::b::c`), with its line.
fn paths(code: &str) -> Vec<(Vec<String>, usize)> {
    fn group(rest: &str, prefix: &[String], out: &mut Vec<Vec<String>>) {
        // `rest` starts just after `{`: items at depth 0, separated by commas.
        let mut depth = 0;
        let mut start = 0;
        for (i, c) in rest.char_indices() {
            match c {
                '{' => depth += 1,
                '}' if depth == 0 => {
                    item(&rest[start..i], prefix, out);
                    return;
                }
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    item(&rest[start..i], prefix, out);
                    start = i + 1;
                }
                _ => {}
            }
        }
    }
    fn item(s: &str, prefix: &[String], out: &mut Vec<Vec<String>>) {
        let mut path = prefix.to_vec();
        let mut s = s.trim_start();
        loop {
            if let Some(inner) = s.strip_prefix('{') {
                group(inner, &path, out);
                return;
            }
            let (name, rest) = ident(s);
            if name.is_empty() {
                break;
            }
            path.push(name.to_owned());
            match rest.trim_start().strip_prefix("::") {
                Some(r) => s = r.trim_start(),
                None => break,
            }
        }
        if path.len() > prefix.len() {
            out.push(path);
        }
    }
    let mut found = Vec::new();
    for (n, _) in code.char_indices() {
        let s = &code[n..];
        let starts = s.starts_with("crate::") || s.starts_with("super::");
        let boundary = code[..n]
            .chars()
            .next_back()
            .is_none_or(|c| !(c.is_alphanumeric() || c == '_' || c == ':'));
        if starts && boundary {
            let line = code[..n].matches('\n').count() + 1;
            let mut out = Vec::new();
            item(s, &[], &mut out);
            found.extend(out.into_iter().map(|p| (p, line)));
        }
    }
    found
}

/// Resolves a written path, seen in module `from`, to the module it names.
fn resolve(modules: &Modules, from: &[String], written: &[String]) -> Option<Vec<String>> {
    let mut base: Vec<String> = Vec::new();
    let mut rest = written;
    if written.first().is_some_and(|s| s == "super") {
        base = from.to_vec();
        while rest.first().is_some_and(|s| s == "super") {
            base.pop()?;
            rest = &rest[1..];
        }
    } else {
        rest = &rest[1..];
    }
    let mut target = base.clone();
    for seg in rest {
        let mut next = target.clone();
        next.push(seg.clone());
        if modules.contains_key(&next) {
            target = next;
        } else {
            break;
        }
    }
    Some(target)
}

#[test]
fn modules_depend_on_each_other_one_way() {
    for (k, modules) in crates().into_iter().enumerate() {
        // parent -> sibling -> sibling it uses -> where (file:line) it first does.
        let mut edges: BTreeMap<Vec<String>, BTreeMap<String, BTreeMap<String, String>>> =
            BTreeMap::new();
        for (from, (file, code)) in &modules {
            for (written, line) in paths(code) {
                let Some(to) = resolve(&modules, from, &written) else {
                    continue;
                };
                let common = from.iter().zip(&to).take_while(|(a, b)| a == b).count();
                if common == from.len() || common == to.len() {
                    continue; // a module and its own parent or child
                }
                edges
                    .entry(from[..common].to_vec())
                    .or_default()
                    .entry(from[common].clone())
                    .or_default()
                    .entry(to[common].clone())
                    .or_insert_with(|| format!("{}:{line}", file.display()));
            }
        }
        for (parent, graph) in &edges {
            if let Some(cycle) = find_cycle(graph) {
                let steps: Vec<String> = cycle
                    .windows(2)
                    .map(|w| format!("{} -> {} ({})", w[0], w[1], graph[&w[0]][&w[1]]))
                    .collect();
                panic!(
                    "import cycle among the modules of {}:\n  {}",
                    if parent.is_empty() {
                        "the crate root".to_owned()
                    } else {
                        parent.join("::")
                    },
                    steps.join("\n  ")
                );
            }
        }
        if k == 0 {
            assert!(
                !edges.is_empty(),
                "no module references were found in the library"
            );
        }
    }
}

/// For each top-level module of the library, the other top-level modules
/// it uses, each with where (file:line) it first does.
fn top_level_uses() -> BTreeMap<String, BTreeMap<String, String>> {
    let [lib, _] = crates();
    let mut uses: BTreeMap<String, BTreeMap<String, String>> = BTreeMap::new();
    for (from, (file, code)) in &lib {
        let Some(top) = from.first() else { continue };
        for (written, line) in paths(code) {
            let Some(to) = resolve(&lib, from, &written) else {
                continue;
            };
            if let Some(other) = to.first().filter(|t| *t != top) {
                uses.entry(top.clone())
                    .or_default()
                    .entry(other.clone())
                    .or_insert_with(|| format!("{}:{line}", file.display()));
            }
        }
    }
    uses
}

/// The layers as docs/architecture.md draws them: the Vulkan layer and the
/// image writers take the value types they share with the scene from
/// `modes`, never from `scene`; the CPU references use nothing of the GPU
/// side, so an oracle cannot share the code it checks.
#[test]
fn the_layers_hold() {
    let uses = top_level_uses();
    let forbidden: [(&str, &[&str]); 6] = [
        ("vk", &["scene", "renderer"]),
        // The frame plan knows no Vulkan: the GPU side executes it.
        ("plan", &["renderer", "vk", "shaders"]),
        ("output", &["scene", "renderer", "vk"]),
        ("quantize", &["scene", "renderer", "vk"]),
        ("rendered", &["scene", "renderer", "vk"]),
        (
            "reference",
            &[
                "renderer", "vk", "shaders", "optics", "shadows", "bench", "study", "validate",
            ],
        ),
    ];
    for (module, never) in forbidden {
        let used = uses
            .get(module)
            .unwrap_or_else(|| panic!("no module {module}"));
        for n in never {
            assert!(
                !used.contains_key(*n),
                "{module} uses {n} ({}), which the layers forbid",
                used[*n]
            );
        }
    }
    // The rule is seen: the references do use the scene and the meshes.
    assert!(uses["reference"].contains_key("scene") && uses["reference"].contains_key("mesh"));
    assert!(uses["vk"].contains_key("modes"), "{:?}", uses["vk"]);
}

/// A cycle in `graph` as a closed walk (first node repeated at the end).
fn find_cycle(graph: &BTreeMap<String, BTreeMap<String, String>>) -> Option<Vec<String>> {
    fn visit(
        node: &str,
        graph: &BTreeMap<String, BTreeMap<String, String>>,
        stack: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(i) = stack.iter().position(|n| n == node) {
            let mut cycle = stack[i..].to_vec();
            cycle.push(node.to_owned());
            return Some(cycle);
        }
        if done.contains(node) {
            return None;
        }
        stack.push(node.to_owned());
        for next in graph.get(node).into_iter().flat_map(|m| m.keys()) {
            if let Some(c) = visit(next, graph, stack, done) {
                return Some(c);
            }
        }
        stack.pop();
        done.insert(node.to_owned());
        None
    }
    let mut done = BTreeSet::new();
    graph
        .keys()
        .find_map(|n| visit(n, graph, &mut Vec::new(), &mut done))
}

#[test]
fn the_cycle_finder_finds_a_planted_cycle() {
    let mut graph: BTreeMap<String, BTreeMap<String, String>> = BTreeMap::new();
    for (a, b) in [
        ("scene", "quality"),
        ("quality", "study"),
        ("study", "scene"),
    ] {
        graph
            .entry(a.into())
            .or_default()
            .insert(b.into(), String::new());
    }
    let cycle = find_cycle(&graph).expect("a cycle");
    assert_eq!(cycle.first(), cycle.last());
    assert_eq!(cycle.len(), 4);
    graph.get_mut("study").unwrap().clear();
    assert_eq!(find_cycle(&graph), None);
}

#[test]
fn paths_are_read_from_use_groups() {
    let code = "use crate::{mesh, scene::{Scene, Shading}};\nlet x = super::super::vk::Format;\n";
    let found: Vec<String> = paths(code).into_iter().map(|(p, _)| p.join("::")).collect();
    assert_eq!(
        found,
        [
            "crate::mesh",
            "crate::scene::Scene",
            "crate::scene::Shading",
            "super::super::vk::Format"
        ]
    );
}

/// Long functions hide the steps they are made of; 150 lines is the limit.
#[test]
fn no_function_is_longer_than_150_lines() {
    let mut files = Vec::new();
    rust_files(Path::new("src"), &mut files);
    let mut long = Vec::new();
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        for (i, line) in lines.iter().enumerate() {
            let t = line.trim_start();
            let t = t.strip_prefix("pub(crate) ").unwrap_or(t);
            let t = t.strip_prefix("pub ").unwrap_or(t);
            let t = t.strip_prefix("unsafe ").unwrap_or(t);
            if !t.starts_with("fn ") {
                continue;
            }
            let indent = line.len() - line.trim_start().len();
            // The body ends at the first line that closes it at the same indent.
            let end = lines[i + 1..].iter().position(|l| {
                l.len() - l.trim_start().len() == indent && l.trim_start().starts_with('}')
            });
            if let Some(n) = end {
                if n + 2 > 150 {
                    long.push(format!("{}:{} is {} lines", f.display(), i + 1, n + 2));
                }
            }
        }
    }
    assert!(
        long.is_empty(),
        "functions over 150 lines:\n{}",
        long.join("\n")
    );
}
