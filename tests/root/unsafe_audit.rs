//! Where `unsafe` may be, and that each use says why. The compiler already refuses `unsafe`
//! outside `src/gpu` (`#![deny(unsafe_code)]` in lib.rs, allowed on `mod gpu` alone), and
//! clippy's `undocumented_unsafe_blocks` and
//! `missing_safety_doc` (denied in lib.rs) check the comments when clippy runs; this test
//! checks the same on every `cargo test`, private `unsafe fn`s included (clippy's lint sees
//! only public ones).

use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The code of a line: without a `//` comment (dermis's sources put no `//` in strings
/// on lines that also say `unsafe`).
fn code(line: &str) -> &str {
    line.split("//").next().unwrap_or("")
}

fn has_word(s: &str, w: &str) -> bool {
    s.match_indices(w).any(|(i, _)| {
        let before = s[..i].chars().next_back();
        let after = s[i + w.len()..].chars().next();
        !before.is_some_and(|c| c.is_alphanumeric() || c == '_')
            && !after.is_some_and(|c| c.is_alphanumeric() || c == '_')
    })
}

#[test]
fn unsafe_is_only_in_gpu_and_always_explained() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut files = vec![];
    rust_files(&root.join("src"), &mut files);
    files.sort();
    let mut problems = vec![];
    let (mut blocks, mut fns) = (0, 0);
    for f in &files {
        let rel = f.strip_prefix(&root).unwrap().to_string_lossy().replace('\\', "/");
        let text = std::fs::read_to_string(f).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        let allowed = rel.starts_with("src/gpu/");
        for (n, line) in lines.iter().enumerate() {
            let c = code(line);
            if !has_word(c, "unsafe") {
                continue;
            }
            let at = format!("{rel}:{}", n + 1);
            if !allowed {
                problems.push(format!("{at}: `unsafe` outside src/gpu"));
            }
            if c.contains("unsafe fn") || c.contains("unsafe extern") {
                fns += 1;
                // The doc comment above (past attributes) has a `# Safety` section.
                let doc: Vec<&str> = lines[..n]
                    .iter()
                    .rev()
                    .map(|l| l.trim())
                    .skip_while(|l| l.starts_with("#["))
                    .take_while(|l| l.starts_with("///"))
                    .collect();
                if !doc.iter().any(|l| l.starts_with("/// # Safety")) {
                    problems.push(format!("{at}: `unsafe fn` without a `# Safety` section"));
                }
            }
            if c.contains("unsafe {") {
                blocks += 1;
                // A `// SAFETY:` comment on the line or among the comment lines right above
                // it, or above the statement the block is part of (at most 6 lines up).
                let explained = line.contains("// SAFETY:")
                    || lines[n.saturating_sub(6)..n].iter().rev().any(|l| l.trim_start().starts_with("// SAFETY:"));
                if !explained {
                    problems.push(format!("{at}: `unsafe` block without a `// SAFETY:` comment"));
                }
            }
        }
    }
    assert!(problems.is_empty(), "{} problems:\n{}", problems.len(), problems.join("\n"));
    // The scan saw the code it audits (a scan that finds nothing proves nothing).
    assert!(blocks > 80 && fns >= 8, "only {blocks} unsafe blocks and {fns} unsafe fns found");
}
