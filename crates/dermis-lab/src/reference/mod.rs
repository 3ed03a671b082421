//! CPU reference implementations, in f64, for the tests and the accuracy study.
pub mod blur;
pub mod convolution;
pub mod final_pass;
pub mod irradiance;
pub mod screen_space;
pub mod sum_of_gaussians;
