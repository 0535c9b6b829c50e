//! Test helpers for luxel, used only as a dev-dependency.
//!
//! - [`chi2`]: Pearson's chi-square goodness-of-fit test ([`chi2_test`], [`Chi2Result`]) with
//!   pooling of small cells, p-values from the regularized incomplete gamma function
//!   ([`chi2::gamma_q`]) and the Šidák correction for repeated tests.
//! - [`integrate`]: adaptive Simpson and midpoint quadrature over rectangles, to compute the
//!   expected counts of a chi-square test from a pdf.
//! - [`histogram`]: [`Histogram2d`] over a rectangle and [`DirectionHistogram`] over the
//!   sphere or hemisphere in `(cos theta, phi)`, where every cell's solid angle is exact.
//! - [`data`]: [`shared_data`] locates files in `../shared/data` and skips cleanly when they are
//!   absent (or fails, with `LUXEL_REQUIRE_SHARED_DATA=1`); [`workspace_root`].
//! - [`alloc`]: [`CountingAllocator`], a global allocator that counts live and peak heap
//!   bytes, for tests that bound memory.
//! - [`halfedge`]: [`check_half_edge_mesh`], the one checker of the half-edge invariants.
//! - [`reference`](mod@reference): brute-force topology ([`reference::topology`]) sharing no code with
//!   `luxel_geometry::topology`, to test it against.
//!
//! The statistical helpers speak in `f64` and `[f64; 3]` (so that `luxel-math`'s own unit
//! tests can use them without type clashes); the mesh helpers take `luxel-geometry` types and
//! are meant for integration tests.
//!
//! # Example
//! Testing a sampler of the uniform density on the unit square:
//! ```
//! use luxel_testkit::Histogram2d;
//!
//! let mut hist = Histogram2d::new(10, 10, [0.0, 1.0], [0.0, 1.0]);
//! // A deterministic low-discrepancy stand-in for a sampler (Weyl sequence).
//! let (a1, a2) = (0.754_877_666_246_692_7, 0.569_840_290_998_053_3);
//! for i in 0..10_000_u32 {
//!     let i = f64::from(i);
//!     hist.add((i * a1).fract(), (i * a2).fract());
//! }
//! let expected = hist.expected_counts_from_pdf(|_, _| 1.0);
//! let result = hist.chi2_test(&expected, 0.01, 1);
//! assert!(result.verdict().is_ok(), "{:?}", result.verdict());
//! ```

#![warn(missing_docs)]

pub mod alloc;
pub mod chi2;
pub mod data;
pub mod halfedge;
pub mod histogram;
pub mod integrate;
pub mod reference;

pub use alloc::CountingAllocator;
pub use chi2::{chi2_p_value, chi2_test, sidak_significance, Chi2Result};
pub use data::{shared_data, shared_data_dir, workspace_root, REQUIRE_SHARED_DATA_ENV};
pub use halfedge::check_half_edge_mesh;
pub use histogram::{DirectionHistogram, Histogram2d, SphereDomain};
pub use integrate::{integrate_2d_midpoint, integrate_2d_simpson, simpson_1d};
