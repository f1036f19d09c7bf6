//! The human-context model (paper section 4; SPEC 4): the distributions of the
//! potential Psi (Eq. 1) in log space, with their maximum-likelihood fits.
//!
//! - [`bessel`]: log I0 and the ratio A(kappa) = I1/I0, stable for every kappa >= 0;
//! - [`von_mises`]: the von Mises distribution of the angle terms, fitted by inverting
//!   A(kappa);
//! - [`normal`]: the normal (height term) and log-normal (distance term).

pub mod bessel;
pub mod normal;
pub mod von_mises;

pub use normal::{LogNormal, Normal};
pub use von_mises::VonMises;
