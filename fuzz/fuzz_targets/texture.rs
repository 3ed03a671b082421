//! Texture decoding never panics: any bytes give a texture or a typed error.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let p = std::path::Path::new("fuzz.png");
    for f in [dermis::scene::TexelFormat::Srgba8, dermis::scene::TexelFormat::R8] {
        if let Ok(t) = dermis::scene::TextureData::decode(data, p, f) {
            let bpp = if f == dermis::scene::TexelFormat::R8 { 1 } else { 4 };
            assert_eq!(t.bytes.len(), (t.width * t.height) as usize * bpp);
        }
    }
});
