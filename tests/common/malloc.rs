//! glibc's malloc, read and trimmed, for the memory soaks.
//!
//! A frame of the built-in head on lavapipe allocates about 28 MB for a moment (the
//! rasterizer's bins: every triangle's interpolants, freed on lavapipe's own threads after
//! the frame's fence). Where malloc puts those blocks, and when it gives their pages back
//! to the kernel (it trims only the top of a heap), depends on what the process did
//! before, so the resident set read after a frame swings by about 30 MB with nothing
//! leaked, up or down (measured: 177.6 and 210.6 MB alternating every 25 frames of one
//! scenario). The soaks therefore read two figures that such retention does not move:
//! what malloc holds live, and the resident set after malloc has given back its free pages.

/// Bytes that the process's malloc calls hold live: in-use arena chunks plus mmapped chunks
/// (`mallinfo2`, glibc 2.33 and later). `None` off glibc.
pub fn live_bytes() -> Option<u64> {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        let m = glibc::mallinfo2();
        Some((m.uordblks + m.hblkhd) as u64)
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    None
}

/// Gives malloc's free pages back to the kernel (`malloc_trim(0)`: every arena, the free
/// pages inside a heap as well as its top). Returns false off glibc, where nothing was done.
pub fn trim() -> bool {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        glibc::malloc_trim();
        true
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    false
}

/// Anonymous pages of the process's own, outside malloc (as a driver's mappings are),
/// every one touched so that it is resident; unmapped on drop.
pub struct Pages {
    #[cfg(target_os = "linux")]
    at: *mut u8,
    #[cfg(target_os = "linux")]
    len: usize,
    #[cfg(not(target_os = "linux"))]
    _kept: Vec<u8>,
}

impl Pages {
    /// `len` bytes of fresh pages, written.
    pub fn touched(len: usize) -> Pages {
        #[cfg(target_os = "linux")]
        {
            // SAFETY: an anonymous private mapping asks for no file and aliases nothing; the
            // result is checked against MAP_FAILED before it is written, and only its own
            // `len` bytes are.
            unsafe {
                let at = mapping::mmap(
                    std::ptr::null_mut(),
                    len,
                    mapping::PROT_READ_WRITE,
                    mapping::MAP_PRIVATE_ANON,
                    -1,
                    0,
                );
                assert!(at as isize != -1, "mmap of {len} bytes failed");
                std::ptr::write_bytes(at as *mut u8, 1, len);
                Pages { at: at as *mut u8, len }
            }
        }
        #[cfg(not(target_os = "linux"))]
        Pages { _kept: vec![1; len] }
    }
}

#[cfg(target_os = "linux")]
impl Drop for Pages {
    fn drop(&mut self) {
        // SAFETY: `at` and `len` are this mapping's own, from `touched`, unmapped once.
        unsafe {
            mapping::munmap(self.at as *mut std::ffi::c_void, self.len);
        }
    }
}

#[cfg(target_os = "linux")]
mod mapping {
    use std::ffi::c_void;
    pub const PROT_READ_WRITE: i32 = 0x1 | 0x2;
    pub const MAP_PRIVATE_ANON: i32 = 0x02 | 0x20;
    unsafe extern "C" {
        pub fn mmap(addr: *mut c_void, len: usize, prot: i32, flags: i32, fd: i32, offset: i64) -> *mut c_void;
        pub fn munmap(addr: *mut c_void, len: usize) -> i32;
    }
}

#[cfg(all(target_os = "linux", target_env = "gnu"))]
mod glibc {
    /// glibc's `struct mallinfo2` (malloc.h): every field a `size_t`.
    #[repr(C)]
    pub struct MallInfo2 {
        pub arena: usize,
        pub ordblks: usize,
        pub smblks: usize,
        pub hblks: usize,
        pub hblkhd: usize,
        pub usmblks: usize,
        pub fsmblks: usize,
        pub uordblks: usize,
        pub fordblks: usize,
        pub keepcost: usize,
    }

    mod ffi {
        unsafe extern "C" {
            pub fn mallinfo2() -> super::MallInfo2;
            pub fn malloc_trim(pad: usize) -> i32;
        }
    }

    pub fn mallinfo2() -> MallInfo2 {
        // SAFETY: mallinfo2 takes no arguments, returns a plain struct by value, and takes
        // malloc's own locks; it may run on any thread at any time.
        unsafe { ffi::mallinfo2() }
    }

    pub fn malloc_trim() {
        // SAFETY: malloc_trim(0) only returns free memory to the kernel under malloc's own
        // locks; no pointer the program holds is touched.
        unsafe { ffi::malloc_trim(0) };
    }
}
