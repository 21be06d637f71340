//! Stamps the binary with the git commit it was built from (recorded in every
//! checkpoint's provenance), "-dirty" when tracked files differ from it.

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let commit = match git(&["rev-parse", "--short=12", "HEAD"]) {
        Some(hash) => {
            let dirty =
                git(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
            if dirty {
                format!("commit {hash}-dirty")
            } else {
                format!("commit {hash}")
            }
        }
        None => "commit unknown".to_string(),
    };
    println!("cargo:rustc-env=SPARGE_PIPE_COMMIT={commit}");
    for path in [".git/HEAD", ".git/index", "src", "Cargo.toml"] {
        println!("cargo:rerun-if-changed={path}");
    }
}
