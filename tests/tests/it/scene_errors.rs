//! Every file of the bad-scene corpus (`tests/bad_scenes`) gives its documented error: the
//! first line of each file says `# expect: line=N field=F message=M` (`field=none` when the
//! error names no field, e.g. a TOML syntax error).

use omni_scene::Scene;
use omni_scene::SceneError;
use omni_tests::repo_root;

struct Expectation {
    line: usize,
    field: Option<String>,
    message: String,
}

fn expectation(text: &str) -> Expectation {
    let head = text
        .lines()
        .next()
        .and_then(|l| l.strip_prefix("# expect: "))
        .expect("expectation line");
    let (line, rest) = head.strip_prefix("line=").unwrap().split_once(" field=").unwrap();
    let (field, message) = rest.split_once(" message=").unwrap();
    Expectation {
        line: line.parse().unwrap(),
        field: (field != "none").then(|| field.to_string()),
        message: message.to_string(),
    }
}

#[test]
fn every_bad_scene_gives_its_documented_error() {
    let dir = repo_root().join("tests/bad_scenes");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 15, "the corpus is complete");
    let mut failures = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let want = expectation(&text);
        match Scene::load(f) {
            Ok(_) => failures.push(format!("{}: loaded without error", f.display())),
            Err(e) => {
                let shown = e.to_string();
                let ok = e.line() == want.line
                    && e.field().map(str::to_string) == want.field
                    && shown.contains(&want.message)
                    && shown.starts_with(&f.display().to_string());
                if !ok {
                    failures.push(format!(
                        "{}:\n  got  line={} field={:?}: {shown}\n  want line={} field={:?} message={}",
                        f.display(),
                        e.line(),
                        e.field(),
                        want.line,
                        want.field,
                        want.message
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn unreadable_file_is_named() {
    let e = Scene::load(std::path::Path::new("/no/such/scene.toml")).unwrap_err();
    assert!(matches!(e, SceneError::Read { .. }));
    assert!(e.to_string().starts_with("/no/such/scene.toml: cannot read"));
}

#[test]
fn every_shipped_scene_loads() {
    for dir in ["scenes/thesis", "scenes/examples"] {
        for f in std::fs::read_dir(repo_root().join(dir)).unwrap().flatten() {
            Scene::load(&f.path()).unwrap_or_else(|e| panic!("{e}"));
        }
    }
}
