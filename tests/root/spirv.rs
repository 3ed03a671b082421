//! Every embedded SPIR-V module passes `spirv-val` (Debian's spirv-tools) for Vulkan 1.3.

use std::process::Command;

#[test]
fn every_module_validates() {
    let dir = std::env::temp_dir().join(format!("dermis-spirv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    assert!(!dermis::shaders::ALL.is_empty(), "no modules embedded");
    let mut failures = vec![];
    for (name, bytes) in dermis::shaders::ALL {
        assert_eq!(bytes.len() % 4, 0, "{name}: not a whole number of words");
        assert_eq!(&bytes[..4], &0x0723_0203u32.to_le_bytes(), "{name}: bad magic");
        let f = dir.join(format!("{name}.spv"));
        std::fs::write(&f, bytes).unwrap();
        let out = Command::new("spirv-val")
            .args(["--target-env", "vulkan1.3"])
            .arg(&f)
            .output()
            .expect("spirv-val runs (apt-get install spirv-tools)");
        if !out.status.success() {
            failures.push(format!(
                "{name}: {}{}",
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            ));
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(failures.is_empty(), "spirv-val failed:\n{}", failures.join("\n"));
    // Every shader source file has a module.
    // (build.rs also compiles variants of some sources under names of their own, such as
    // final_screen.frag: final.frag with DERMIS_SCREEN_OUTPUTS.)
    let sources: Vec<String> = std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/glsl"))
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| matches!(e.path().extension().and_then(|x| x.to_str()), Some("vert" | "frag" | "comp")))
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    for s in &sources {
        assert!(dermis::shaders::ALL.iter().any(|(n, _)| n == s), "shader source {s} has no embedded module");
    }
    assert!(dermis::shaders::ALL.iter().any(|(n, _)| *n == "final_screen.frag"), "the final pass's screen variant");
}

/// Opcodes of the instructions that make real control flow: OpBranchConditional and OpSwitch.
const BRANCHES: [u32; 2] = [250, 251];
/// OpEntryPoint, and its Vertex execution model.
const OP_ENTRY_POINT: u32 = 15;
const VERTEX: u32 = 0;

/// (execution models of the entry points, number of conditional branches) of a module.
fn models_and_branches(bytes: &[u8]) -> (Vec<u32>, usize) {
    let words: Vec<u32> = bytes.chunks_exact(4).map(|w| u32::from_le_bytes(w.try_into().unwrap())).collect();
    let (mut models, mut branches, mut i) = (vec![], 0, 5);
    while i < words.len() {
        let (count, op) = ((words[i] >> 16) as usize, words[i] & 0xffff);
        assert!(count > 0, "malformed instruction at word {i}");
        if op == OP_ENTRY_POINT {
            models.push(words[i + 1]);
        }
        branches += BRANCHES.contains(&op) as usize;
        i += count;
    }
    (models, branches)
}

/// No vertex shader branches. On lavapipe (Mesa 22.3), every draw with a vertex shader
/// whose uniform `if` blocks survive as control flow allocated about 250 KB that was freed
/// only with the device: the texture-lighting pass grew the process without bound while
/// the light moved (docs/driver-issues.md). Branches belong in fragment shaders.
#[test]
fn no_vertex_shader_branches() {
    let mut vertex = 0;
    for (name, bytes) in dermis::shaders::ALL {
        let (models, branches) = models_and_branches(bytes);
        if models.contains(&VERTEX) {
            vertex += 1;
            assert_eq!(branches, 0, "{name}: a vertex shader with {branches} conditional branches");
        }
    }
    assert!(vertex >= 4, "found only {vertex} vertex shaders");
    // The scan finds branches where there are some: the lighting pass's light loop.
    let frag = dermis::shaders::ALL.iter().find(|(n, _)| n.contains("texlight") && n.contains("frag"));
    let (_, frag_branches) = models_and_branches(frag.expect("the texture-lighting fragment shader").1);
    assert!(frag_branches > 0, "the scan found no branch in texlight.frag's loop");
}

/// Whether a module decorates anything `Invariant` (OpDecorate or OpMemberDecorate).
fn decorates_invariant(bytes: &[u8]) -> bool {
    const OP_DECORATE: u32 = 71;
    const OP_MEMBER_DECORATE: u32 = 72;
    const INVARIANT: u32 = 18;
    let words: Vec<u32> = bytes.chunks_exact(4).map(|w| u32::from_le_bytes(w.try_into().unwrap())).collect();
    let mut i = 5;
    let mut found = false;
    while i < words.len() {
        let (count, op) = ((words[i] >> 16) as usize, words[i] & 0xffff);
        assert!(count > 0, "malformed instruction at word {i}");
        found |=
            (op == OP_DECORATE && words[i + 2] == INVARIANT) || (op == OP_MEMBER_DECORATE && words[i + 3] == INVARIANT);
        i += count;
    }
    found
}

/// The final pass's two vertex shaders (shading and depth pre-pass) come in pairs: the
/// `*_invariant.vert` modules declare gl_Position invariant, the plain ones (for Mesa
/// before 24, which drops the decoration with a warning) do not. Whichever pair a driver
/// gets, both of its members agree, so the pre-pass's EQUAL test compares like with like.
#[test]
fn final_pass_vertex_shaders_pair_up_on_invariance() {
    let module = |n: &str| dermis::shaders::ALL.iter().find(|(m, _)| *m == n).unwrap_or_else(|| panic!("{n}")).1;
    for n in ["final_invariant.vert", "final_depth_invariant.vert"] {
        assert!(decorates_invariant(module(n)), "{n} must declare gl_Position invariant");
    }
    for n in ["final.vert", "final_depth.vert"] {
        assert!(!decorates_invariant(module(n)), "{n} must not");
    }
}
