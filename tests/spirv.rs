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
    let sources = std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/glsl"))
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| matches!(e.path().extension().and_then(|x| x.to_str()), Some("vert" | "frag" | "comp")))
        .count();
    assert_eq!(sources, dermis::shaders::ALL.len(), "a shader source has no embedded module");
}
