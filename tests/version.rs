//! `abm-fenicsx --version` names the commit the binary was built from (`build.rs`), so that a
//! run's `scene.toml`, whose first line carries the same name, says which code made it.
//!
//! Expected value: git itself, asked here about the checkout the test is built in
//! (`git rev-parse --short=12 HEAD`, and `git status` of the files the build reads for
//! `-dirty`, the list `build.rs` passes as `ABM_FENICSX_BUILT_FROM`); outside a git checkout
//! (a source tarball), `unknown`.

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

#[test]
fn version_names_the_commit_built_from() {
    let out = Command::new(env!("CARGO_BIN_EXE_abm-fenicsx"))
        .arg("--version")
        .output()
        .unwrap();
    assert!(out.status.success());
    let printed = String::from_utf8_lossy(&out.stdout).trim().to_string();
    let commit = match git(&["rev-parse", "--short=12", "HEAD"]) {
        None => "unknown".to_string(),
        Some(c) => {
            let mut status = vec!["status", "--porcelain", "--untracked-files=no", "--"];
            status.extend(env!("ABM_FENICSX_BUILT_FROM").split(' '));
            let status = git(&status).unwrap();
            if status.is_empty() {
                c
            } else {
                format!("{c}-dirty")
            }
        }
    };
    assert_eq!(
        printed,
        format!(
            "abm-fenicsx {} (commit {commit})",
            env!("CARGO_PKG_VERSION")
        )
    );
}
