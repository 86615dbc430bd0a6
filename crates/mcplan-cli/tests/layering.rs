//! The crate layering of ARCHITECTURE.md, checked against `cargo metadata`: every crate of the
//! workspace has a row in the table between `<!-- layers -->` and `<!-- /layers -->`, depends
//! (as a normal dependency) only on the crates its row allows, and uses every mcplan crate it
//! depends on. Dev-dependencies are free: a test may borrow a fixture from a crate above
//! (cargo rejects the cycles that would matter). `.ci/run` runs this first.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

/// crate → the workspace crates it may import.
type Table = BTreeMap<String, BTreeSet<String>>;

/// crate → (its normal dependencies on workspace crates, its source folder).
type Graph = BTreeMap<String, (BTreeSet<String>, PathBuf)>;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The table of ARCHITECTURE.md.
fn table(text: &str) -> Result<Table, String> {
    let start = text
        .find("<!-- layers -->")
        .ok_or("ARCHITECTURE.md: no <!-- layers --> table")?;
    let end = text
        .find("<!-- /layers -->")
        .ok_or("ARCHITECTURE.md: no <!-- /layers -->")?;
    let mut table = Table::new();
    for line in text[start..end].lines().filter(|l| l.starts_with("| `")) {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let name = cells[1].trim_matches('`').to_string();
        let allowed = cells[2]
            .split(',')
            .map(|c| c.trim().trim_matches('`').to_string())
            .filter(|c| c.starts_with("mcplan-"))
            .collect();
        if table.insert(name.clone(), allowed).is_some() {
            return Err(format!("ARCHITECTURE.md: crate {name} listed twice"));
        }
    }
    Ok(table)
}

/// The workspace's crates and their normal dependencies on one another.
fn graph() -> Graph {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args(["metadata", "--format-version", "1", "--no-deps", "--offline"])
        .current_dir(root())
        .output()
        .expect("cargo metadata runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let packages = meta["packages"].as_array().unwrap();
    let names: BTreeSet<String> = packages
        .iter()
        .map(|p| p["name"].as_str().unwrap().to_string())
        .collect();
    packages
        .iter()
        .map(|p| {
            let deps = p["dependencies"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|d| d["kind"].is_null())
                .map(|d| d["name"].as_str().unwrap().to_string())
                .filter(|d| names.contains(d))
                .collect();
            let manifest = PathBuf::from(p["manifest_path"].as_str().unwrap());
            let src = manifest.parent().unwrap().join("src");
            (p["name"].as_str().unwrap().to_string(), (deps, src))
        })
        .collect()
}

/// Every `.rs` file's text under `dir`.
fn sources(dir: &Path) -> String {
    let mut text = String::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let path = entry.path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                text += &std::fs::read_to_string(&path).unwrap_or_default();
            }
        }
    }
    text
}

/// What breaks the table: a crate without a row, an import its row does not allow, a
/// dependency it does not use.
fn violations(graph: &Graph, table: &Table) -> Vec<String> {
    let mut found = Vec::new();
    for (name, (deps, src)) in graph {
        let Some(allowed) = table.get(name) else {
            found.push(format!("{name} has no row in ARCHITECTURE.md's layer table"));
            continue;
        };
        for d in deps.difference(allowed) {
            found.push(format!("{name} imports {d}, which its row does not allow"));
        }
        let text = sources(src);
        for d in deps {
            if !text.contains(&d.replace('-', "_")) {
                found.push(format!("{name} lists {d} but does not use it"));
            }
        }
    }
    for name in table.keys().filter(|n| !graph.contains_key(*n)) {
        found.push(format!(
            "ARCHITECTURE.md's layer table lists {name}, which is not a crate"
        ));
    }
    found
}

fn documented() -> Table {
    let text = std::fs::read_to_string(root().join("ARCHITECTURE.md")).unwrap();
    table(&text).unwrap()
}

#[test]
fn every_crate_imports_only_what_the_architecture_table_allows() {
    let found = violations(&graph(), &documented());
    assert!(found.is_empty(), "layering:\n{}", found.join("\n"));
}

/// The check can fail: an import the table forbids (the contact sequence reaching the robot,
/// which would pull the robot model under motion capture) is reported, and so is a
/// dependency that is listed but not used.
#[test]
fn a_forbidden_or_unused_import_is_reported() {
    let table = documented();
    let mut graph = graph();
    let (deps, _) = graph.get_mut("mcplan-sequence").unwrap();
    deps.insert("mcplan-robot".into());
    let found = violations(&graph, &table);
    assert!(
        found.contains(&"mcplan-sequence imports mcplan-robot, which its row does not allow".to_string()),
        "{found:?}"
    );
    assert!(
        found.contains(&"mcplan-sequence lists mcplan-robot but does not use it".to_string()),
        "{found:?}"
    );
    assert_eq!(found.len(), 2, "{found:?}");
}

#[test]
fn the_allowed_imports_point_down_only() {
    // No cycle in the table itself: a topological order exists.
    let table = documented();
    let mut placed: BTreeSet<String> = BTreeSet::new();
    while placed.len() < table.len() {
        let next: Vec<String> = table
            .iter()
            .filter(|(n, allowed)| !placed.contains(*n) && allowed.iter().all(|a| placed.contains(a)))
            .map(|(n, _)| n.clone())
            .collect();
        assert!(
            !next.is_empty(),
            "the layer table has a cycle among {:?}",
            table.keys().filter(|n| !placed.contains(*n)).collect::<Vec<_>>()
        );
        placed.extend(next);
    }
}
