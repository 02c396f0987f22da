//! Names the commit the binary is built from, for `--version` and the header of every run's
//! `scene.toml`: `ABM_FENICSX_COMMIT` is `git rev-parse --short=12 HEAD`, with `-dirty` when
//! the files the build and the dolfinx backend read (`BUILT_FROM`) differ from that commit,
//! and `unknown` outside a git checkout (a source tarball). Nothing of the model depends on it.

use std::path::Path;
use std::process::Command;

/// What a build is made from: the Rust sources, the manifest, this script, and `fem_py`, the
/// dolfinx backend's Python, which the binary finds in its source tree at run time.
const BUILT_FROM: [&str; 5] = ["src", "fem_py", "Cargo.toml", "Cargo.lock", "build.rs"];

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    for path in BUILT_FROM {
        println!("cargo:rerun-if-changed={path}");
    }
    let commit = git(&["rev-parse", "--short=12", "HEAD"]);
    let mut status = vec!["status", "--porcelain", "--untracked-files=no", "--"];
    status.extend(BUILT_FROM);
    let dirty = git(&status).map(|s| !s.is_empty());
    let name = match (commit, dirty) {
        (Some(c), Some(true)) => format!("{c}-dirty"),
        (Some(c), _) => c,
        (None, _) => "unknown".to_string(),
    };
    println!("cargo:rustc-env=ABM_FENICSX_COMMIT={name}");
    // for tests/version.rs, which asks git about the same files
    println!(
        "cargo:rustc-env=ABM_FENICSX_BUILT_FROM={}",
        BUILT_FROM.join(" ")
    );
    // A new commit moves the branch's ref (loose, or in packed-refs after `git gc`); checking
    // out another branch or commit rewrites HEAD; staging rewrites the index.
    if let Some(dir) = git(&["rev-parse", "--git-dir"]) {
        let dir = Path::new(&dir);
        let mut watched = vec![dir.join("HEAD"), dir.join("index"), dir.join("packed-refs")];
        if let Some(branch) = git(&["symbolic-ref", "-q", "HEAD"]) {
            watched.push(dir.join(branch));
        }
        for p in watched.into_iter().filter(|p| p.exists()) {
            println!("cargo:rerun-if-changed={}", p.display());
        }
    }
}
