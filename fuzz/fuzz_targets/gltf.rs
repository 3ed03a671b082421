//! glTF and GLB loading never panics: any bytes give a mesh or a typed error naming the file.
//! URIs are read under the default policy (inside the model's folder, here the fuzzer's
//! working folder), so a fuzzed `uri` cannot reach the rest of the machine.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let p = std::path::Path::new("fuzz/input.glb");
    let policy = dermis::scene::import::gltf::UriPolicy::InsideFolder;
    match dermis::scene::Mesh::parse_gltf(data, p, policy) {
        Ok(m) => {
            // Whatever loaded is a usable mesh: indices in range, attributes finite.
            let n = m.vertices.len() as u32;
            assert!(m.indices.iter().all(|&i| i < n));
            assert!(m.vertices.iter().all(|v| v.normal.iter().chain(v.tangent.iter()).all(|c| c.is_finite())));
        }
        Err(e) => assert!(e.to_string().contains("input.glb"), "{e}"),
    }
});
