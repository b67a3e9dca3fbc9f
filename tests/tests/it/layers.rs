//! The house rules, checked on the source: crates only depend on crates of a lower layer,
//! the robot's crates reach none of the twin's engines, the scene format no engine, tracker
//! or command line, the MCAP writer no bevy and the runner not the robot's process, and inside a crate no two files
//! (nor two folders) import each other, directly or round a circle.
//! The layers are written down in `docs/architecture.md`; this test is what keeps them.

use omni_tests::repo_root;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The workspace's crates, bottom layer first: a crate may depend only on crates of a
/// lower layer.
const LAYERS: &[(&str, &str, u32)] = &[
    ("omni-controllers", "controllers", 0),
    ("omni-protocol", "controllers/protocol", 1),
    ("omni-logs", "controllers/logs", 1),
    ("omni-robot", "controllers/robot", 2),
    ("omni-camera", "twin/camera-model", 0),
    ("omni-twin-model", "twin/model", 1),
    ("omni-twin", "twin", 2),
    ("omni-vision", "vision", 2),
    ("omni-scene", "scenes/format", 2),
    ("omni-vision-check", "vision/check", 3),
    ("omni-runner", "scenes/runner", 3),
    ("omni-mcap", "scenes/mcap", 4),
    ("omni-scenes", "scenes", 5),
    ("omni-tests", "tests", 6),
];

/// The `omni-*` crates a manifest's `[dependencies]` names.
fn omni_dependencies(manifest: &str) -> Vec<String> {
    let mut deps = Vec::new();
    let mut in_deps = false;
    for line in manifest.lines() {
        let line = line.trim();
        if line.starts_with('[') {
            in_deps = line == "[dependencies]";
            continue;
        }
        if in_deps && let Some(name) = line.split(['.', ' ', '=']).next().filter(|n| n.starts_with("omni-")) {
            deps.push(name.to_string());
        }
    }
    deps
}

#[test]
fn crates_depend_only_on_lower_layers() {
    let layer: BTreeMap<&str, u32> = LAYERS.iter().map(|(n, _, l)| (*n, *l)).collect();
    let workspace = std::fs::read_to_string(repo_root().join("Cargo.toml")).unwrap();
    let mut bad = Vec::new();
    for (name, dir, own) in LAYERS {
        assert!(
            workspace.contains(&format!("\"{dir}\"")),
            "{dir} is not a workspace member"
        );
        let manifest = std::fs::read_to_string(repo_root().join(dir).join("Cargo.toml")).unwrap();
        for dep in omni_dependencies(&manifest) {
            match layer.get(dep.as_str()) {
                Some(l) if l < own => {}
                Some(l) => bad.push(format!("{name} (layer {own}) depends on {dep} (layer {l})")),
                None => bad.push(format!("{name} depends on {dep}, which has no layer here")),
            }
        }
    }
    assert!(bad.is_empty(), "crates that depend sideways or up:\n{}", bad.join("\n"));
}

/// The crates a robot's computer builds, which carry none of the twin's engines.
const ROBOT_SIDE: &[&str] = &["omni-controllers", "omni-protocol", "omni-logs", "omni-robot"];

/// The engines only the twin and the lab PC link.
const ENGINES: &[&str] = &["bevy", "rapier2d", "parry2d", "opencv"];

/// Every package `crate` reaches through its normal (not dev or build) dependencies, from
/// `cargo metadata`'s resolved graph.
fn reachable(metadata: &serde_json::Value, krate: &str) -> BTreeSet<String> {
    let nodes = metadata["resolve"]["nodes"].as_array().unwrap();
    let name_of = |id: &str| id_name(metadata, id);
    let start = nodes
        .iter()
        .find(|n| name_of(n["id"].as_str().unwrap()) == krate)
        .unwrap_or_else(|| panic!("{krate} is not in the workspace's graph"));
    let mut seen = BTreeSet::new();
    let mut stack = vec![start["id"].as_str().unwrap().to_string()];
    while let Some(id) = stack.pop() {
        let node = nodes.iter().find(|n| n["id"] == id.as_str()).unwrap();
        for dep in node["deps"].as_array().unwrap() {
            let normal = dep["dep_kinds"].as_array().unwrap().iter().any(|k| k["kind"].is_null());
            let pkg = dep["pkg"].as_str().unwrap();
            if normal && seen.insert(name_of(pkg)) {
                stack.push(pkg.to_string());
            }
        }
    }
    seen
}

fn id_name(metadata: &serde_json::Value, id: &str) -> String {
    metadata["packages"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["id"] == id)
        .map(|p| p["name"].as_str().unwrap().to_string())
        .unwrap()
}

/// The triple this machine builds for, from `rustc -vV`.
fn host_triple() -> String {
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let out = std::process::Command::new(rustc).arg("-vV").output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    text.lines()
        .find_map(|l| l.strip_prefix("host: "))
        .unwrap_or_else(|| panic!("no host line in rustc -vV: {text}"))
        .to_string()
}

/// The bug: the graph was asked for every platform, offline, which needs the sources of
/// crates no build here downloads (Android's and Windows' window backends), so the test
/// failed on a fresh machine whose cargo had only built the workspace. The graph of this
/// machine's platform is the one that is built.
#[test]
fn crates_reach_only_what_their_layer_says() {
    let out = std::process::Command::new(env!("CARGO"))
        .args(["metadata", "--format-version", "1", "--offline", "--filter-platform"])
        .arg(host_triple())
        .arg("--manifest-path")
        .arg(repo_root().join("Cargo.toml"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let metadata: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let mut bad = Vec::new();
    for krate in ROBOT_SIDE {
        let reach = reachable(&metadata, krate);
        for engine in ENGINES {
            if reach
                .iter()
                .any(|r| r == engine || r.starts_with(&format!("{engine}_")))
            {
                bad.push(format!("{krate} reaches {engine}"));
            }
        }
    }
    // The scene format is plain data: no physics, no tracker, no engine, no command line.
    let scene = reachable(&metadata, "omni-scene");
    for heavy in [
        "bevy",
        "rapier2d",
        "parry2d",
        "opencv",
        "clap",
        "tiny-skia",
        "omni-twin",
        "omni-vision",
    ] {
        if scene.iter().any(|r| r == heavy || r.starts_with(&format!("{heavy}_"))) {
            bad.push(format!("omni-scene reaches {heavy}"));
        }
    }
    // The MCAP writer reads logs and writes a file: no game engine.
    if reachable(&metadata, "omni-mcap")
        .iter()
        .any(|r| r == "bevy" || r.starts_with("bevy_"))
    {
        bad.push("omni-mcap reaches bevy".into());
    }
    // The runner runs scenes; the robot's process is a program of its own.
    if reachable(&metadata, "omni-runner").contains("omni-robot") {
        bad.push("omni-runner reaches omni-robot".into());
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
    // The check sees an engine where there is one.
    assert!(reachable(&metadata, "omni-twin").contains("rapier2d"));
    assert!(reachable(&metadata, "omni-vision").contains("opencv"));
}

/// Every `.rs` file of a crate's `src/`, by module path (`runner::agents`).
fn modules(src: &Path) -> BTreeMap<String, PathBuf> {
    let mut out = BTreeMap::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let rel = p.strip_prefix(src).unwrap().with_extension("");
                let mut parts: Vec<String> = rel.iter().map(|c| c.to_string_lossy().into_owned()).collect();
                if parts.last().is_some_and(|l| l == "mod" || l == "lib" || l == "main") {
                    parts.pop();
                }
                out.insert(parts.join("::"), p);
            }
        }
    }
    out
}

/// The paths a file names, as module paths from the crate root: `crate::a::b`,
/// `super::c` and, in a `mod.rs` or `lib.rs`, its own child modules (`agents::X`).
fn named_paths(module: &str, is_dir_module: bool, text: &str, children: &BTreeSet<String>) -> Vec<Vec<String>> {
    let own: Vec<String> = if module.is_empty() {
        Vec::new()
    } else {
        module.split("::").map(str::to_string).collect()
    };
    // A file `a/b.rs` is module a::b; `super` is a. A `mod.rs` is its folder's module.
    let parent: Vec<String> = own[..own.len().saturating_sub(1)].to_vec();
    let mut out = Vec::new();
    let code: String = text
        .lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n");
    // Test modules may look anywhere in their crate.
    let code = code.split("#[cfg(test)]").next().unwrap_or("");
    let idents = |s: &str| -> Vec<String> {
        s.split("::")
            .map(|p| {
                p.chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect::<String>()
            })
            .take_while(|p| !p.is_empty())
            .collect()
    };
    for (i, _) in code.match_indices("crate::") {
        let before = code[..i].chars().last();
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue;
        }
        out.push(idents(&code[i + "crate::".len()..]));
    }
    for (i, _) in code.match_indices("super::") {
        let before = code[..i].chars().last();
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
            continue;
        }
        let mut base = parent.clone();
        let mut rest = &code[i + "super::".len()..];
        while let Some(r) = rest.strip_prefix("super::") {
            base.pop();
            rest = r;
        }
        base.extend(idents(rest));
        out.push(base);
    }
    if is_dir_module {
        for line in code.lines() {
            let l = line.trim_start();
            let Some(rest) = l.strip_prefix("use ").or_else(|| l.strip_prefix("pub use ")) else {
                continue;
            };
            let first = idents(rest);
            if first.first().is_some_and(|f| children.contains(f)) {
                let mut p = own.clone();
                p.extend(first);
                out.push(p);
            }
        }
    }
    out
}

/// The files of `src` and which files each imports from.
fn import_graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mods = modules(src);
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (module, file) in &mods {
        let text = std::fs::read_to_string(file).unwrap();
        let name = file.file_name().unwrap().to_string_lossy();
        let is_dir_module = matches!(name.as_ref(), "mod.rs" | "lib.rs" | "main.rs");
        let prefix = if module.is_empty() {
            String::new()
        } else {
            format!("{module}::")
        };
        let children: BTreeSet<String> = mods
            .keys()
            .filter_map(|m| m.strip_prefix(&prefix).filter(|r| !r.contains("::") && !r.is_empty()))
            .map(str::to_string)
            .collect();
        let edges = graph.entry(module.clone()).or_default();
        for path in named_paths(module, is_dir_module, &text, &children) {
            // The deepest file the path reaches.
            let target = (0..=path.len())
                .rev()
                .map(|k| path[..k].join("::"))
                .find(|m| mods.contains_key(m))
                .unwrap_or_default();
            // A parent module naming its own children is how Rust declares them.
            let is_child = !target.is_empty() && (module.is_empty() || target.starts_with(&prefix));
            if target != *module && !(is_dir_module && is_child) {
                edges.insert(target);
            }
        }
    }
    graph
}

/// The circles of `graph` (strongly connected sets of more than one file).
fn circles(graph: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    // Kosaraju on the small graphs of one crate.
    let nodes: Vec<&String> = graph.keys().collect();
    let mut order = Vec::new();
    let mut seen = BTreeSet::new();
    fn visit<'a>(
        n: &'a String,
        g: &'a BTreeMap<String, BTreeSet<String>>,
        seen: &mut BTreeSet<&'a String>,
        order: &mut Vec<&'a String>,
    ) {
        if !seen.insert(n) {
            return;
        }
        for m in g.get(n).into_iter().flatten() {
            if let Some((k, _)) = g.get_key_value(m) {
                visit(k, g, seen, order);
            }
        }
        order.push(n);
    }
    for n in &nodes {
        visit(n, graph, &mut seen, &mut order);
    }
    let mut reverse: BTreeMap<&String, Vec<&String>> = BTreeMap::new();
    for (a, bs) in graph {
        for b in bs {
            if let Some((k, _)) = graph.get_key_value(b) {
                reverse.entry(k).or_default().push(a);
            }
        }
    }
    let mut assigned = BTreeSet::new();
    let mut out = Vec::new();
    for n in order.iter().rev() {
        if assigned.contains(n) {
            continue;
        }
        let mut group = Vec::new();
        let mut stack = vec![*n];
        while let Some(x) = stack.pop() {
            if !assigned.insert(x) {
                continue;
            }
            group.push(x.clone());
            stack.extend(reverse.get(x).into_iter().flatten().copied());
        }
        if group.len() > 1 {
            group.sort();
            out.push(group);
        }
    }
    out
}

#[test]
fn no_two_files_of_a_crate_import_each_other() {
    let mut found = Vec::new();
    for (name, dir, _) in LAYERS {
        let src = repo_root().join(dir).join("src");
        for c in circles(&import_graph(&src)) {
            found.push(format!("{name}: {}", c.join(" <-> ")));
        }
    }
    assert!(found.is_empty(), "import circles:\n{}", found.join("\n"));
}

#[test]
fn the_import_check_sees_a_circle_it_is_shown() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("src");
    std::fs::create_dir_all(src.join("a")).unwrap();
    std::fs::write(src.join("lib.rs"), "pub mod a;\npub mod b;\n").unwrap();
    std::fs::write(src.join("a/mod.rs"), "pub mod inner;\nuse inner::X;\n").unwrap();
    std::fs::write(src.join("a/inner.rs"), "use crate::b::Y;\npub struct X;\n").unwrap();
    std::fs::write(src.join("b.rs"), "pub struct Y;\n").unwrap();
    assert!(circles(&import_graph(&src)).is_empty());
    std::fs::write(src.join("b.rs"), "use crate::a::inner::X;\npub struct Y;\n").unwrap();
    assert_eq!(
        circles(&import_graph(&src)),
        vec![vec!["a::inner".to_string(), "b".to_string()]]
    );
    // Through `super::` too.
    std::fs::write(src.join("b.rs"), "pub struct Y;\n").unwrap();
    std::fs::write(src.join("a/other.rs"), "use super::inner::X;\n").unwrap();
    std::fs::write(src.join("a/inner.rs"), "use super::other::Z;\npub struct X;\n").unwrap();
    std::fs::write(src.join("a/mod.rs"), "pub mod inner;\npub mod other;\n").unwrap();
    assert_eq!(
        circles(&import_graph(&src)),
        vec![vec!["a::inner".to_string(), "a::other".to_string()]]
    );
}

/// The import graph of `src` between its folders: each module counted as the folder (or
/// top-level file) it is in; a folder's own files importing each other are no edge.
fn folder_graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let top = |m: &str| m.split("::").next().unwrap_or(m).to_string();
    let mut out: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (a, bs) in import_graph(src) {
        let entry = out.entry(top(&a)).or_default();
        entry.extend(bs.iter().map(|b| top(b)).filter(|b| *b != top(&a)));
    }
    out
}

#[test]
fn no_two_folders_of_a_crate_import_each_other() {
    let mut found = Vec::new();
    for (name, dir, _) in LAYERS {
        let src = repo_root().join(dir).join("src");
        for c in circles(&folder_graph(&src)) {
            found.push(format!("{name}: {}", c.join(" <-> ")));
        }
    }
    assert!(found.is_empty(), "folder circles:\n{}", found.join("\n"));
}

#[test]
fn the_folder_check_sees_a_circle_between_folders() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("src");
    std::fs::create_dir_all(src.join("a")).unwrap();
    std::fs::create_dir_all(src.join("b")).unwrap();
    std::fs::write(src.join("lib.rs"), "pub mod a;\npub mod b;\n").unwrap();
    std::fs::write(src.join("a/mod.rs"), "pub mod x;\npub mod y;\n").unwrap();
    std::fs::write(src.join("b/mod.rs"), "pub mod z;\n").unwrap();
    std::fs::write(src.join("a/x.rs"), "use crate::b::z::Z;\npub struct X;\n").unwrap();
    std::fs::write(src.join("a/y.rs"), "pub struct Y;\n").unwrap();
    std::fs::write(src.join("b/z.rs"), "pub struct Z;\n").unwrap();
    assert!(circles(&folder_graph(&src)).is_empty());
    // No file circle, but the folders import each other.
    std::fs::write(src.join("b/z.rs"), "use crate::a::y::Y;\npub struct Z;\n").unwrap();
    assert!(circles(&import_graph(&src)).is_empty());
    assert_eq!(
        circles(&folder_graph(&src)),
        vec![vec!["a".to_string(), "b".to_string()]]
    );
}
