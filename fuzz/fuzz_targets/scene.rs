//! Scene parsing and validation never panic: any text gives a scene file or an error.
//! The mesh path is replaced by a missing file so that validation runs and loading fails
//! fast (the built-in head's baking is too slow for fuzzing).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let p = std::path::Path::new("fuzz.toml");
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(mut f) = dermis::scene::SceneFile::parse(text, p) {
        f.mesh = "/nonexistent/fuzz.obj".into();
        for t in &mut f.translucent {
            t.mesh = None;
        }
        let _ = f.resolve(std::path::Path::new("/nonexistent"), p);
    }
});
