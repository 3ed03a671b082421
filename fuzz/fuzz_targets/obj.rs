//! OBJ loading never panics: any bytes give a mesh or a typed error.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let p = std::path::Path::new("fuzz.obj");
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(m) = dermis::scene::Mesh::parse_obj(text, p, None) {
            // Derived attributes of whatever loaded stay finite.
            assert!(m.vertices.iter().all(|v| v.tangent.iter().chain(v.normal.iter()).all(|c| c.is_finite())));
            let _ = m.normal_cones(0.1);
        }
    }
});
