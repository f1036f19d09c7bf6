//! # place-cloud
//!
//! Where objects should go in a real RGB-D scan, which way they should face, and why:
//! an implementation of Jiang, Lim & Saxena, *Learning Object Arrangements in 3D Scenes
//! using Human Context* (ICML 2012).
//!
//! The stages, in order (see [`pipeline::Perception`]):
//! 1. **ingest** ([`cloud`]): PLY, PCD, RGB-D frames, to a [`cloud::PointCloud`];
//! 2. **preprocess** ([`cloud`]): voxel down-sampling, outlier removal, normals;
//! 3. **gravity** ([`scene`]): up and floor, `canonical_from_sensor`;
//! 4. **surfaces** ([`scene`]): support surfaces with kind, height, area, headroom;
//! 5. **voxels** ([`scene`]): occupancy with free/unknown space for physical checks;
//! 6. **candidates** ([`objects`]): feasible placements per category, 8 yaws;
//! 7. **human poses** ([`humans`]): six skeleton types on real floors and seats, P0;
//! 8. **model** ([`model`]): the potential Psi of Eq. 1, the model file, learning (Eq. 4);
//! 9. **inference** ([`inference`]): DP Gibbs sampling (Neal's algorithm 8) and the
//!    finite mixture's EM (Eq. 5), over an abstract posterior;
//! 10. **placement** ([`placement`]): every method behind one interface, and the final
//!     conflict-free arrangement.
//!
//! Around them: [`job`] (the main job on one scan, as the CLI, `batch` and `rate` run
//! it), [`synth`] (generated, labelled rooms), [`evaluation`] (Table 1), [`report`]
//! (arrangement.json and PLY) and [`render`] (pictures).
//!
//! ```
//! use place_cloud::cloud::{read_scan, ScanSource};
//! use place_cloud::objects::{find_candidates, CandidateSettings, Catalogue, Category};
//! use place_cloud::scene::SurfaceKind;
//! use place_cloud::{Perception, PerceptionConfig};
//!
//! // A generated office, scanned by a virtual depth sensor (committed in clouds/).
//! let raw = read_scan(&ScanSource::File("clouds/office_small.ply".into()))?;
//! let scene = Perception::new(&PerceptionConfig::default())?.run(&raw)?;
//! let desk = scene.surfaces.iter().find(|s| s.kind == SurfaceKind::Table).unwrap();
//! assert!((desk.height - 0.73).abs() < 0.03); // metres above the floor
//!
//! let size = Catalogue::default().size(Category::Laptop);
//! let laptops = find_candidates(&scene.surfaces, &scene.voxels, size, &CandidateSettings::default())?;
//! assert!(laptops.iter().any(|c| c.surface == desk.id));
//! # Ok::<(), place_cloud::Error>(())
//! ```

#![warn(missing_docs)]

pub mod atomic_write;
pub mod cloud;
pub mod csv_text;
pub mod error;
pub mod evaluation;
pub mod file_schemas;
pub mod humans;
pub mod inference;
pub mod input_file;
pub mod job;
pub mod math;
pub mod model;
pub mod objects;
pub mod pipeline;
pub mod placement;
pub mod progress;
pub mod rating;
pub mod render;
pub mod report;
pub mod rng;
pub mod scene;
pub mod synth;

pub use error::{Error, Result};
pub use pipeline::{Perception, PerceptionConfig, Scene};
pub use progress::{Progress, Silent};
