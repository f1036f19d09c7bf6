//! Raw flags (clap derive) and their validation into high-level arguments: nothing past
//! this file sees a string that still has to be parsed.

use super::Usage;
use anyhow::Context;
use clap::{Args, Parser, Subcommand, ValueEnum};
use place_cloud::cloud::{DepthSettings, ScanSource, DEFAULT_DEPTH_TRUNC_M};
use place_cloud::job::ScanSettings;
use place_cloud::objects::{self, Catalogue, ObjectRequest};
use place_cloud::placement::{method, Method};
use place_cloud::PerceptionConfig;
use std::path::{Path, PathBuf};

const ABOUT: &str = "Where objects go in a real RGB-D scan, and why (human-context object \
arrangement, Jiang, Lim & Saxena, ICML 2012).";

const EXAMPLES: &str = "\
Examples:
  place-cloud clouds/office_small.ply --objects laptop,mouse,book:3,shoe
  place-cloud scan.pcd --objects @objects.txt --out result/ --seed 7
  place-cloud scan.ply --objects monitor,keyboard --method fmm
  place-cloud inspect clouds/office_small.ply
  place-cloud inspect clouds/office_small.ply --objects laptop,mouse,book:3,shoe
  place-cloud inspect scan.pcd --json > inspect.json
  place-cloud inspect scan.ply --out viz/          (writes viz/surfaces.ply, viz/inspect.json)
  place-cloud inspect depth.png --intrinsics cam.json --color rgb.png
  place-cloud inspect scan.ply --up 0,-1,0         (override gravity: up in the scan's frame)

Exit status: 0 on success, 2 for a usage or input error, 1 for an internal failure.";

/// The raw command line.
#[derive(Debug, Parser)]
#[command(
    name = "place-cloud",
    version,
    about = ABOUT,
    after_help = EXAMPLES,
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true,
    disable_help_subcommand = true,
    arg_required_else_help = true,
    override_usage = "place-cloud SCAN --objects LIST [OPTIONS]\n       place-cloud <COMMAND> [OPTIONS]",
    max_term_width = 100
)]
pub struct RawCli {
    /// The command.
    #[command(subcommand)]
    pub command: Option<RawCommand>,
    /// The main job: `place-cloud SCAN --objects LIST`.
    #[command(flatten)]
    pub arrange: RawArrange,
}

/// Raw flags of the main job (validated in `cli/arrange.rs`).
#[derive(Debug, Args)]
pub struct RawArrange {
    /// The scan: a .ply or .pcd file, or a 16-bit depth PNG when --intrinsics is given.
    #[arg(value_name = "SCAN")]
    pub scan: Option<PathBuf>,
    /// Objects to place: `name[:count]` comma-separated (e.g. laptop,mouse,book:3), or
    /// @FILE with one `name [count] [w d h]` per line.
    #[arg(long, value_name = "LIST")]
    pub objects: Option<String>,
    /// Output folder: arrangement.json, arrangement.ply (the scan with the boxes and
    /// the explaining skeletons), the pictures and index.html; nothing is written if
    /// any step fails.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// With --out, leave out the pictures (index.html keeps the placement table).
    #[arg(long, requires = "out")]
    pub no_pictures: bool,
    /// Refuse places less plausible than P percent (a percentile of the place's height
    /// score among the training placements of its category): an object whose every
    /// place is below it is reported unplaced, naming the place it rejected. Off by
    /// default; 5 is a strict choice.
    #[arg(long, value_name = "P")]
    pub min_plausibility: Option<f64>,
    /// Place every object even where its best place is implausible (overrides
    /// --min-plausibility).
    #[arg(long)]
    pub place_anyway: bool,
    /// The method, its model and training rooms, and the seed.
    #[command(flatten)]
    pub run: MethodFlags,
    /// Objects already in the scene: an arrangement.json from an earlier run, or JSON
    /// {"frame": "scan"|"canonical", "objects": [{"category", "position", "yaw",
    /// "size"?}]} (positions are bottom centres, metres).
    #[arg(long, value_name = "FILE")]
    pub existing: Option<PathBuf>,
    /// Print arrangement.json on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Scan flags shared with `inspect`.
    #[command(flatten)]
    pub scan_flags: RawScanFlags,
}

/// The flags the main job and `batch` share: which method, its model and training
/// rooms, and the seed.
#[derive(Debug, Args)]
pub struct MethodFlags {
    /// Method: human (default: dp with a support prior from real human judgements,
    /// furniture read from geometry, reach and clear walkways; this project's addition),
    /// dp (the paper's), dp+obj, fmm, or a baseline (open, height, room, obj, class;
    /// baselines and dp+obj's object context learn from --train DIR).
    #[arg(long, value_name = "METHOD", default_value_t = Method::DEFAULT)]
    pub method: Method,
    /// A model file from `place-cloud train` instead of the embedded default model.
    #[arg(long, value_name = "FILE")]
    pub model: Option<PathBuf>,
    /// A labelled benchmark (from `place-cloud synth`) to fit baselines and dp+obj's
    /// object context on.
    #[arg(long, value_name = "DIR")]
    pub train: Option<PathBuf>,
    /// Seed of every random choice (a scan gets the same arrangement from the main job
    /// and from `batch` for the same seed).
    #[arg(long, value_name = "S", default_value_t = 0)]
    pub seed: u64,
}

/// The scan flags `inspect` and the main job share.
#[derive(Debug, Args)]
pub struct RawScanFlags {
    /// Object sizes overriding the defaults: JSON {"laptop": [0.36, 0.25, 0.02], ...},
    /// metres (w, d, h).
    #[arg(long, value_name = "FILE")]
    pub sizes: Option<PathBuf>,
    /// Up in the scan's own frame, overriding gravity detection (e.g. 0,-1,0).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub up: Option<String>,
    /// Intrinsics of a depth PNG: Open3D's PinholeCameraIntrinsic JSON, JSON {fx, fy,
    /// cx, cy, depth_scale (metres per unit)}, ROS/TUM camera_info YAML, or PCL grabber XML.
    #[arg(long, value_name = "FILE")]
    pub intrinsics: Option<PathBuf>,
    /// Colour PNG or JPEG of a depth frame (needs --intrinsics).
    #[arg(long, value_name = "FILE", requires = "intrinsics")]
    pub color: Option<PathBuf>,
    /// Depth units per metre of a depth PNG, Open3D's depth_scale [default: the
    /// intrinsics file's own, else 1000 (millimetres)].
    #[arg(long, value_name = "N")]
    pub depth_scale: Option<f64>,
    /// Depths at or beyond this are dropped, metres (Open3D's depth_trunc) [default: 3].
    #[arg(long, value_name = "M")]
    pub depth_trunc: Option<f64>,
    /// The (unorganised) cloud is one view from this origin, scan frame, metres
    /// [default: 0,0,0]: perceived like an organised view (normals toward the sensor,
    /// unseen space unknown, seats completed behind backrests).
    /// Write `--single-view=X,Y,Z` when X is negative.
    #[arg(long, value_name = "X,Y,Z", num_args = 0..=1, default_missing_value = "0,0,0")]
    pub single_view: Option<String>,
    /// Units of the scan's coordinates [default: m].
    #[arg(long, value_enum, value_name = "UNITS")]
    pub units: Option<Units>,
    /// Voxel size of the down-sampling, metres.
    #[arg(long, value_name = "M", default_value_t = 0.02)]
    pub voxel: f32,
    /// Most points a scan may declare; a larger scan is refused (the file may hold 32
    /// bytes a point). About 45 bytes of memory a point at the peak.
    #[arg(long, value_name = "N", default_value_t = place_cloud::cloud::DEFAULT_MAX_POINTS)]
    pub max_points: usize,
}

/// The raw subcommands.
#[derive(Debug, Subcommand)]
pub enum RawCommand {
    /// Read a scan and show its frame, floor, support surfaces and placement candidates.
    #[command(after_help = EXAMPLES)]
    Inspect(RawInspect),
    /// Generate the labelled benchmark: rooms, virtual scans and labellers' placements.
    Synth(RawSynth),
    /// Evaluate placement methods on a benchmark by cross-validation (Table 1).
    Eval(RawEval),
    /// Learn the human-context model (Eq. 4) from a labelled benchmark.
    Train(RawTrain),
    /// Run the main job on many scans (a folder or a list), resumable and shardable.
    Batch(RawBatch),
    /// Blind rating sheets: export arrangements for people to rate, then summarise.
    #[command(subcommand)]
    Rate(RawRate),
    /// Regenerate the committed clouds in clouds/ (deterministic from the seed).
    #[command(hide = true)]
    MakeClouds(RawMakeClouds),
    /// Score a benchmark's labelled placements under a model, for plausibility.
    #[command(hide = true)]
    Calibrate(RawCalibrate),
    /// Regenerate the JSON Schemas of the output files in docs/schemas/.
    #[command(hide = true)]
    Schemas(RawSchemas),
}

/// Raw flags of `schemas`.
#[derive(Debug, Args)]
pub struct RawSchemas {
    /// Output folder.
    #[arg(value_name = "DIR", default_value = "docs/schemas")]
    pub dir: PathBuf,
}

/// Units of the scan's coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Units {
    /// Metres (the default; a cloud that looks like millimetres is refused).
    M,
    /// Millimetres: coordinates are scaled by 0.001.
    Mm,
}

/// Raw flags of `inspect`.
#[derive(Debug, Args)]
pub struct RawInspect {
    /// The scan: a .ply or .pcd file, or a 16-bit depth PNG when --intrinsics is given.
    #[arg(value_name = "SCAN")]
    pub scan: PathBuf,
    /// Objects to place: `name[:count]` comma-separated (e.g. laptop,mouse,book:3,shoe;
    /// aliases such as mug or lamp work), or @FILE with one `name [count] [w d h]` per
    /// line; prints feasible candidates per category and surface.
    #[arg(long, value_name = "LIST")]
    pub objects: Option<String>,
    /// Print one JSON object (the fields of arrangement.json's scene part) instead of text.
    #[arg(long)]
    pub json: bool,
    /// Write DIR/surfaces.ply (the scan, canonical frame, surfaces coloured) and
    /// DIR/inspect.json; nothing is written if any step fails.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Seed of every random choice (RANSAC).
    #[arg(long, value_name = "S", default_value_t = 0)]
    pub seed: u64,
    /// Scan flags shared with the main job.
    #[command(flatten)]
    pub scan_flags: RawScanFlags,
}

/// Raw flags of `make-clouds`.
#[derive(Debug, Args)]
pub struct RawMakeClouds {
    /// Output folder.
    #[arg(value_name = "DIR", default_value = "clouds")]
    pub dir: PathBuf,
    /// Seed of the room and the scans.
    #[arg(long, default_value_t = place_cloud::synth::CloudSettings::default().seed)]
    pub seed: u64,
}

/// Raw flags of `synth` (validated in `cli/synth.rs`).
#[derive(Debug, Args)]
pub struct RawSynth {
    /// Output folder: one sub-folder per room (scan.ply, scene.json, topdown.png).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Seed of every room, scan and labeller.
    #[arg(long, value_name = "S", default_value_t = 0)]
    pub seed: u64,
    /// Rooms to generate (7 kitchens, 6 living rooms, 7 offices for 20).
    #[arg(long, value_name = "N", default_value_t = 20)]
    pub rooms: usize,
    /// Also write one organised RGB-D frame per viewpoint (frame_K_depth.png,
    /// frame_K_rgb.png, frame_K_intrinsics.json).
    #[arg(long)]
    pub frames: bool,
    /// Do not draw topdown.png.
    #[arg(long)]
    pub no_pictures: bool,
    /// Pixels per virtual view, WxH.
    #[arg(long, value_name = "WxH", default_value = "320x240")]
    pub resolution: String,
}

/// Raw flags of `train` (validated in `cli/train.rs`).
#[derive(Debug, Args)]
pub struct RawTrain {
    /// A benchmark folder written by `place-cloud synth`.
    #[arg(value_name = "DIR")]
    pub dir: PathBuf,
    /// The model file to write (JSON, `place-cloud/model@1`).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Which model: dp (Eq. 4, the default) or fmm (Eq. 5's EM).
    #[arg(long, value_name = "METHOD", default_value_t = Method::Dp)]
    pub method: Method,
    /// Learning alternations at most.
    #[arg(long, value_name = "N", default_value_t = place_cloud::placement::HumanSettings::default().learn.iterations)]
    pub iterations: usize,
    /// Seed of the samplers.
    #[arg(long, value_name = "S", default_value_t = 0)]
    pub seed: u64,
}

/// Raw flags of `eval` (validated in `cli/eval.rs`).
#[derive(Debug, Args)]
pub struct RawEval {
    /// A benchmark folder written by `place-cloud synth`.
    #[arg(value_name = "DIR")]
    pub dir: PathBuf,
    /// Cross-validation folds, split by room.
    #[arg(long, value_name = "K", default_value_t = 5)]
    pub folds: usize,
    /// Which scenario: new-objects, empty-room or both.
    #[arg(long, value_name = "SCENARIO", default_value = "both")]
    pub scenario: String,
    /// Methods, comma-separated (open,height,room,obj,class,fmm,dp,dp+obj,human), or `all`.
    #[arg(long, value_name = "LIST", default_value = "all")]
    pub methods: String,
    /// Results folder: table1.csv and table1.md.
    #[arg(long, value_name = "RESULTS")]
    pub out: PathBuf,
    /// Seed of the fold split and of every method.
    #[arg(long, value_name = "S", default_value_t = 0)]
    pub seed: u64,
}

/// A validated command.
#[derive(Debug)]
pub enum Command {
    /// The main job (validated by `cli/arrange.rs`).
    Arrange(Box<RawArrange>),
    /// `inspect`.
    Inspect(Box<InspectArgs>),
    /// `synth` (validated by `cli/synth.rs`).
    Synth(RawSynth),
    /// `eval` (validated by `cli/eval.rs`).
    Eval(RawEval),
    /// `train` (validated by `cli/train.rs`).
    Train(RawTrain),
    /// `batch` (validated by `cli/batch.rs`).
    Batch(Box<RawBatch>),
    /// `rate export|summarize` (validated by `cli/rate.rs`).
    Rate(Box<RawRate>),
    /// `calibrate` (hidden).
    Calibrate(RawCalibrate),
    /// `make-clouds`.
    MakeClouds {
        /// Output folder.
        dir: PathBuf,
        /// Seed.
        seed: u64,
    },
    /// `schemas`: the output folder.
    Schemas(PathBuf),
}

/// Validated arguments of `inspect`.
#[derive(Debug)]
pub struct InspectArgs {
    /// What to read.
    pub source: ScanSource,
    /// Objects requested (may be empty).
    pub objects: Vec<ObjectRequest>,
    /// Object sizes (defaults, or `--sizes`).
    pub catalogue: Catalogue,
    /// JSON on stdout instead of text.
    pub json: bool,
    /// Output folder.
    pub out: Option<PathBuf>,
    /// Scale from file units to metres (1 or 0.001); `None` for metres with the
    /// reader's millimetre check.
    pub units_scale: Option<f64>,
    /// Perception settings (seed, voxel, up hint).
    pub config: PerceptionConfig,
    /// `--max-points`: most points a scan may declare.
    pub max_points: usize,
}

/// Validates raw flags into a command.
pub fn validate(raw: RawCli) -> anyhow::Result<Command> {
    match raw.command {
        Some(RawCommand::Inspect(r)) => Ok(Command::Inspect(Box::new(validate_inspect(r)?))),
        Some(RawCommand::Synth(r)) => Ok(Command::Synth(r)),
        Some(RawCommand::Eval(r)) => Ok(Command::Eval(r)),
        Some(RawCommand::Train(r)) => Ok(Command::Train(r)),
        Some(RawCommand::Batch(r)) => Ok(Command::Batch(Box::new(r))),
        Some(RawCommand::Rate(r)) => Ok(Command::Rate(Box::new(r))),
        Some(RawCommand::Calibrate(r)) => Ok(Command::Calibrate(r)),
        Some(RawCommand::MakeClouds(r)) => Ok(Command::MakeClouds {
            dir: r.dir,
            seed: r.seed,
        }),
        Some(RawCommand::Schemas(r)) => Ok(Command::Schemas(r.dir)),
        None => match raw.arrange.scan {
            Some(_) => Ok(Command::Arrange(Box::new(raw.arrange))),
            None => Err(Usage(
                "no scan or command given; try `place-cloud SCAN --objects LIST` or `place-cloud --help`"
                    .into(),
            )
            .into()),
        },
    }
}

/// What `inspect` and the main job both take from their flags: the scan source, the
/// perception settings, the object sizes and the units.
#[derive(Debug)]
pub struct ScanArgs {
    /// What to read.
    pub source: ScanSource,
    /// Object sizes (defaults, or `--sizes`).
    pub catalogue: Catalogue,
    /// Scale from file units to metres (0.001 for `--units mm`), `None` for metres.
    pub units_scale: Option<f64>,
    /// Perception settings (seed, voxel, up hint).
    pub config: PerceptionConfig,
    /// `--max-points`: most points a scan may declare.
    pub max_points: usize,
}

/// The scan flags checked, for a scan not yet known (batch, rate export, a manifest
/// line).
#[derive(Debug, Clone)]
pub struct ScanFlags {
    /// Object sizes (defaults, or `--sizes`).
    pub catalogue: Catalogue,
    /// Scale from file units to metres (0.001 for `--units mm`), `None` for metres.
    pub units_scale: Option<f64>,
    /// Perception settings (seed, voxel, up hint, single view).
    pub config: PerceptionConfig,
    /// `--intrinsics`, `--color`.
    pub intrinsics: Option<PathBuf>,
    /// `--color`.
    pub color: Option<PathBuf>,
    /// `--depth-scale`, `--depth-trunc`.
    pub depth: DepthSettings,
    /// Whether `--depth-scale` or `--depth-trunc` was given.
    pub depth_given: bool,
    /// `--max-points`: most points a scan may declare.
    pub max_points: usize,
}

/// Checks the scan flags on their own.
pub fn validate_scan_flags(seed: u64, f: &RawScanFlags) -> anyhow::Result<ScanFlags> {
    let mut config = PerceptionConfig {
        downsample: f.voxel,
        seed,
        ..PerceptionConfig::default()
    };
    if let Some(up) = &f.up {
        config.gravity.up_hint = Some(parse_up(up)?);
    }
    if let Some(v) = &f.single_view {
        config.single_view = Some(parse_point(v).with_context(|| {
            format!("--single-view {v} (write --single-view=X,Y,Z, or put the flag after the scan)")
        })?);
    }
    let depth = DepthSettings {
        units_per_metre: f.depth_scale,
        trunc: f.depth_trunc.unwrap_or(DEFAULT_DEPTH_TRUNC_M),
    };
    depth.validate().map_err(|e| Usage(e.to_string()))?;
    let catalogue = match &f.sizes {
        Some(p) => Catalogue::from_file(p)?,
        None => Catalogue::default(),
    };
    let flags = ScanFlags {
        catalogue,
        units_scale: match f.units {
            None | Some(Units::M) => None,
            Some(Units::Mm) => Some(0.001),
        },
        config,
        intrinsics: f.intrinsics.clone(),
        color: f.color.clone(),
        depth,
        depth_given: f.depth_scale.is_some() || f.depth_trunc.is_some(),
        max_points: f.max_points,
    };
    flags
        .scan_settings()
        .validate()
        .map_err(super::flag_error)?;
    Ok(flags)
}

impl ScanFlags {
    /// How each scan is read and perceived under these flags.
    pub fn scan_settings(&self) -> ScanSettings {
        ScanSettings {
            config: self.config,
            catalogue: self.catalogue.clone(),
            units_scale: self.units_scale,
            max_points: self.max_points,
        }
    }

    /// The source of `scan` under these flags: an RGB-D frame with `--intrinsics`,
    /// else a file (a PNG without intrinsics, or depth flags on a PLY/PCD, is an error).
    pub fn source(&self, scan: &Path) -> anyhow::Result<ScanSource> {
        if let Some(intrinsics) = &self.intrinsics {
            return Ok(ScanSource::Rgbd {
                depth: scan.to_path_buf(),
                intrinsics: intrinsics.clone(),
                color: self.color.clone(),
                depth_settings: self.depth,
            });
        }
        let ext = scan
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        if ext == "png" {
            return Err(Usage(format!(
                "{}: a depth PNG needs --intrinsics FILE (Open3D or {{fx, fy, cx, cy}} JSON, camera_info YAML or grabber XML)",
                scan.display()
            ))
            .into());
        }
        if self.depth_given {
            return Err(Usage(format!(
                "{}: --depth-scale and --depth-trunc apply to depth PNGs (with --intrinsics); \
                 for a cloud in millimetres use --units mm",
                scan.display()
            ))
            .into());
        }
        Ok(ScanSource::File(scan.to_path_buf()))
    }
}

/// Validates the scan flags shared by `inspect` and the main job.
pub fn validate_scan(scan: &Path, seed: u64, f: &RawScanFlags) -> anyhow::Result<ScanArgs> {
    let flags = validate_scan_flags(seed, f)?;
    let source = flags.source(scan)?;
    Ok(ScanArgs {
        source,
        catalogue: flags.catalogue,
        units_scale: flags.units_scale,
        config: flags.config,
        max_points: flags.max_points,
    })
}

/// A method that learns from labelled rooms needs `--train DIR`
/// ([`place_cloud::placement::method::check_training`], before the scan is read).
pub fn check_method(method: Method, train: Option<&Path>) -> anyhow::Result<()> {
    place_cloud::placement::method::check_training(&[method], train.is_some())
        .map_err(super::flag_error)
}

/// `--out DIR` must be a folder or not exist.
pub fn check_out_dir(out: Option<&Path>) -> anyhow::Result<()> {
    if let Some(out) = out {
        if out.exists() && !out.is_dir() {
            return Err(Usage(format!(
                "--out {}: exists and is not a folder",
                out.display()
            ))
            .into());
        }
    }
    Ok(())
}

fn validate_inspect(r: RawInspect) -> anyhow::Result<InspectArgs> {
    let scan = validate_scan(&r.scan, r.seed, &r.scan_flags)?;
    let objects = match &r.objects {
        Some(list) => parse_objects(list)?,
        None => Vec::new(),
    };
    check_out_dir(r.out.as_deref())?;
    Ok(InspectArgs {
        source: scan.source,
        objects,
        catalogue: scan.catalogue,
        json: r.json,
        out: r.out,
        units_scale: scan.units_scale,
        max_points: scan.max_points,
        config: scan.config,
    })
}

/// Parses `x,y,z` into a unit vector.
pub fn parse_up(s: &str) -> anyhow::Result<[f32; 3]> {
    let v = parse_point(s).with_context(|| format!("--up {s}"))?;
    place_cloud::scene::unit_up(v)
        .map_err(|e| Usage(place_cloud::job::setting_flags::as_flag("--up", &e)).into())
}

/// Parses `x,y,z` into three finite numbers.
pub fn parse_point(s: &str) -> anyhow::Result<[f32; 3]> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(Usage(format!(
            "expected three numbers x,y,z, got {} value(s)",
            parts.len()
        ))
        .into());
    }
    let mut v = [0.0f32; 3];
    for (k, p) in parts.iter().enumerate() {
        v[k] = p
            .parse::<f32>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| Usage(format!("'{p}' is not a finite number")))?;
    }
    Ok(v)
}

/// Parses `--objects`: a list `name[:count],...` (categories or aliases), or `@FILE`
/// with one `category [count] [w d h]` per line. Repeated categories are merged.
pub fn parse_objects(value: &str) -> anyhow::Result<Vec<ObjectRequest>> {
    let parsed = match value.strip_prefix('@') {
        Some(file) => objects::parse_object_file(Path::new(file))?,
        None => objects::parse_object_list(value)?,
    };
    Ok(objects::merge_requests(parsed))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn up_is_normalised_and_checked() {
        let v = parse_up("0, -2, 0").unwrap();
        assert_eq!(v, [0.0, -1.0, 0.0]);
        assert!(parse_up("0,0").is_err());
        assert!(parse_up("0,0,0").is_err());
        assert!(parse_up("a,0,1").is_err());
        assert!(parse_up("nan,0,1").is_err());
    }

    #[test]
    fn object_lists_merge_counts() {
        let v = parse_objects("laptop, book:3,mouse,books").unwrap();
        assert_eq!(v.len(), 3);
        assert_eq!(v[1].category, objects::Category::Book);
        assert_eq!(v[1].count, 4);
        assert!(parse_objects("laptop,,mouse").is_err());
        assert!(parse_objects("book:0").is_err());
        assert!(parse_objects("book:x").is_err());
    }

    #[test]
    fn the_parser_is_well_formed() {
        use clap::CommandFactory;
        RawCli::command().debug_assert();
    }
}

/// Raw flags of `batch`.
#[derive(Debug, Args)]
#[command(after_help = "\
Examples:
  place-cloud batch scans/ --objects laptop,mouse,book:3 --out results/
  place-cloud batch list.txt --objects @objects.txt --out results/ --jobs 2
  place-cloud batch manifest.txt --out results/     (each line: PATH [--objects LIST] [flags])
  place-cloud batch rgbd/ --objects laptop,book --out results/  (depth/ and color/ frames)
  place-cloud batch scans/ --objects monitor,keyboard --out results/ --shard $SLURM_ARRAY_TASK_ID/8

Each scan gets OUT/<its path, with the extension's dot made _>/ holding arrangement.json,
arrangement.ply and the pictures; OUT/summary.json and OUT/summary.csv (summary-I-of-N.* with
--shard) say what happened to every scan. Re-running skips scans whose arrangement.json is
complete and was made with the same method, model, seed and objects (--force redoes them).
Exit status: 0 when every scan succeeded, 2 when any failed (the others are still done).")]
pub struct RawBatch {
    /// A folder of scans (searched recursively for .ply and .pcd files), an RGB-D frame
    /// set (a folder with depth/ and color/, frames matched by file stem), or a manifest:
    /// one scan per line, `PATH [flags]`, or `depth color` associations (relative to
    /// its folder; # comments).
    #[arg(value_name = "DIR|MANIFEST")]
    pub scans: PathBuf,
    /// Objects to place in every scan: `name[:count]` comma-separated, or @FILE; a
    /// manifest line's own --objects wins.
    #[arg(long, value_name = "LIST")]
    pub objects: Option<String>,
    /// Output folder: one sub-folder per scan, and the summary.
    #[arg(long, value_name = "OUT")]
    pub out: PathBuf,
    /// Scans run at once [default: the number of cores].
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Run only shard I of N (0-based: scan k of the sorted list belongs to shard k mod N),
    /// for a Slurm array, a Kubernetes indexed job or GNU parallel.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// The method, its model and training rooms, and the seed.
    #[command(flatten)]
    pub run: MethodFlags,
    /// Redo scans whose output is already complete.
    #[arg(long)]
    pub force: bool,
    /// Write only arrangement.json and arrangement.ply, no pictures.
    #[arg(long)]
    pub no_pictures: bool,
    /// Scan flags shared with the main job (--intrinsics for frame sets and depth PNGs).
    #[command(flatten)]
    pub scan_flags: RawScanFlags,
}

const EXPORT_EXAMPLES: &str = "\
Examples:
  place-cloud rate export --scans office1.pcd apt.ply --objects monitor,keyboard,book:3 \\
      --train bench/ --out sheets/
  place-cloud rate export --scans scans/ --objects @objects.txt --methods dp,fmm --out sheets/
  place-cloud rate export --scans @scans.txt --objects laptop,mouse --train bench/ --out sheets/
  place-cloud rate export --manifest scripts/real_scans/manifest.txt --methods human,dp,dp+obj,height \
      --train bench/ --out sheets/     # each line's --objects: objects that suit that room

--scans takes .ply/.pcd files, depth PNGs (with --intrinsics), folders (their .ply and .pcd
files, sorted), RGB-D frame sets (folders with depth/ and color/) and @FILE lists; --manifest
FILE takes batch's manifest (one scan per line with its own flags, relative to its folder;
a line's --objects is that sheet's list). Writes SHEET/<scan>.html per scan,
SHEET/README.txt (how to rate, the CSV format) and SHEET/key.json (which letter is which
method: keep it from the raters), all or nothing.";

const SUMMARIZE_EXAMPLES: &str = "\
Examples:
  place-cloud rate summarize sheets/ ana-office1.csv ana-apt.csv ben-office1.csv ben-apt.csv
  place-cloud rate summarize sheets/ ratings/*.csv --json > table2.json

Co = % of objects rated semantically correct (every rater's labels pooled), Sc = mean
overall score 0-5, Average = mean over the scenes. Agreement: Krippendorff's alpha
(nominal) of the correct labels, Fleiss' kappa when each object has the same number of
raters, and the mean pairwise Spearman rho (and Pearson r) of the scores.";

/// The default methods of `rate export` (the paper's Table 2 rows we have).
fn default_methods() -> String {
    method::join(&Method::RATED).replace(' ', "")
}

/// Raw flags of `rate`.
#[derive(Debug, Subcommand)]
#[allow(clippy::large_enum_variant)] // parsed once; boxing would not help a reader
pub enum RawRate {
    /// Run each method on each scan and write one blind rating sheet per scan.
    #[command(after_help = EXPORT_EXAMPLES)]
    Export {
        /// The scans: .ply/.pcd files, depth PNGs, folders of them, RGB-D frame sets, or
        /// @FILE lists.
        #[arg(long, value_name = "SCAN", num_args = 1.., required_unless_present = "manifest")]
        scans: Vec<PathBuf>,
        /// A manifest as `batch` takes: one scan per line, `PATH [flags]`; a line's
        /// --objects gives that scan its own objects (the paper's protocol: objects
        /// that suit each room), else --objects applies.
        #[arg(long, value_name = "FILE")]
        manifest: Option<PathBuf>,
        /// Objects to place in every scan without its own (a manifest line's):
        /// `name[:count]` comma-separated, or @FILE.
        #[arg(long, value_name = "LIST", required_unless_present = "manifest")]
        objects: Option<String>,
        /// Methods to rate, comma-separated (open, height, room, obj, class, fmm, dp,
        /// dp+obj, human).
        #[arg(long, value_name = "LIST", default_value_t = default_methods())]
        methods: String,
        /// A labelled benchmark (from `place-cloud synth`) to fit the baselines and
        /// dp+obj on; needed unless every method is dp or fmm.
        #[arg(long, value_name = "DIR")]
        train: Option<PathBuf>,
        /// Output folder.
        #[arg(long, value_name = "SHEET")]
        out: PathBuf,
        /// Seed of every method and of the letter shuffle.
        #[arg(long, value_name = "S", default_value_t = 0)]
        seed: u64,
        /// Scan flags shared with the main job (--intrinsics for depth PNGs and frame sets).
        #[command(flatten)]
        scan_flags: RawScanFlags,
    },
    /// Un-blind rating CSVs and print Table 2.
    #[command(after_help = SUMMARIZE_EXAMPLES)]
    Summarize {
        /// The folder `rate export` wrote.
        #[arg(value_name = "SHEET")]
        sheet: PathBuf,
        /// The raters' CSVs (as the sheets' Download CSV button saves them).
        #[arg(value_name = "RATINGS.csv", num_args = 1.., required = true)]
        ratings: Vec<PathBuf>,
        /// Print Table 2 as JSON instead of text.
        #[arg(long)]
        json: bool,
    },
}

/// Raw flags of `calibrate`.
#[derive(Debug, Args)]
pub struct RawCalibrate {
    /// A labelled benchmark written by `place-cloud synth`.
    #[arg(value_name = "BENCH")]
    pub bench: PathBuf,
    /// Output file (JSON, `place-cloud/calibration@1`).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// A model file; the embedded DP model by default.
    #[arg(long, value_name = "FILE")]
    pub model: Option<PathBuf>,
}
