//! `place_cloud`, the Python module: the main job ([`arrange`]), the inspect report
//! ([`inspect`]) and the scan readers ([`read`]) of the `place-cloud` crate, on numpy
//! arrays. Reports are arrangement.json / inspect.json as Python dicts, with every
//! array of numbers a numpy array (`report_objects`). The work runs with the GIL
//! released; library errors become `ValueError` (bad input, the CLI's exit 2) or
//! `OSError` (a file the OS refused), with the CLI's message.

mod cloud_arrays;
mod inspect_report;
mod report_objects;

use cloud_arrays::{cloud_from_arrays, cloud_to_dict, ArrayGuards, Arrays, Organised};
use place_cloud::cloud::{read_scan, PointCloud, ScanSource};
use place_cloud::job::setting_flags::as_flag;
use place_cloud::job::{prepare_cloud, prepare_scan, FittedMethod, ScanSettings};
use place_cloud::model::HumanModel;
use place_cloud::placement::Method;
use place_cloud::objects::{parse_object_file, parse_object_list, Catalogue, ObjectRequest};
use place_cloud::PerceptionConfig;
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// The name a cloud given as arrays has in error messages.
const ARRAY_NAME: &str = "points";

/// A library error as the Python exception the CLI's exit status implies.
fn py_err(e: place_cloud::Error) -> PyErr {
    match e {
        place_cloud::Error::Io { .. } => PyOSError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// A library error about a setting, named by the keyword that set it.
fn keyword_err(e: place_cloud::Error) -> PyErr {
    match &e {
        place_cloud::Error::Invalid { name, .. } => {
            let keyword = if *name == "downsample" { "voxel" } else { name };
            PyValueError::new_err(as_flag(keyword, &e))
        }
        _ => py_err(e),
    }
}

/// What `arrange` and `inspect` take besides the points, validated with the GIL held.
struct Inputs {
    objects: Vec<ObjectRequest>,
    settings: ScanSettings,
}

/// The scan as given: a file, or numpy arrays (checked and borrowed, not copied).
enum Input<'py> {
    File(PathBuf),
    Arrays(ArrayGuards<'py>),
}

/// The scan to work on without the GIL: a file (read as the CLI reads it) or views.
enum Scan<'a> {
    File(PathBuf),
    Arrays(Arrays<'a>),
}

fn input_from<'py>(
    points: &Bound<'py, PyAny>,
    colors: Option<&Bound<'py, PyAny>>,
    organised: Option<Organised>,
    single_view: Option<[f64; 3]>,
) -> PyResult<Input<'py>> {
    if points.is_instance_of::<pyo3::types::PyString>() || points.hasattr("__fspath__")? {
        if colors.is_some() || organised.is_some() || single_view.is_some() {
            return Err(PyValueError::new_err(
                "colors, organised and single_view apply to arrays; a file gives its own",
            ));
        }
        return Ok(Input::File(points.extract()?));
    }
    Ok(Input::Arrays(ArrayGuards::new(points, colors, organised)?))
}

impl Input<'_> {
    fn scan(&self, organised: Option<Organised>, single_view: Option<[f64; 3]>) -> Scan<'_> {
        match self {
            Input::File(p) => Scan::File(p.clone()),
            Input::Arrays(g) => Scan::Arrays(g.arrays(organised, single_view)),
        }
    }
}

/// `objects`: `"laptop,mouse,book:3"`, `"@FILE"`, or a list of such items. Repeated
/// categories are merged, as the CLI does.
fn parse_objects(objects: &Bound<'_, PyAny>) -> PyResult<Vec<ObjectRequest>> {
    let text: String = if let Ok(s) = objects.extract::<String>() {
        s
    } else if let Ok(items) = objects.extract::<Vec<String>>() {
        items.join(",")
    } else {
        return Err(PyValueError::new_err(
            "objects: expected a string such as \"laptop,mouse,book:3\" or a list of names",
        ));
    };
    let parsed = match text.strip_prefix('@') {
        Some(file) => parse_object_file(Path::new(file)),
        None => parse_object_list(&text),
    }
    .map_err(py_err)?;
    Ok(place_cloud::objects::merge_requests(parsed))
}

/// `up`: `"x,y,z"` or three numbers, normalised (the CLI's `--up`).
fn parse_up(up: &Bound<'_, PyAny>) -> PyResult<[f32; 3]> {
    let v: Vec<f64> = match up.extract::<String>() {
        Ok(s) => s
            .split(',')
            .map(|p| {
                p.trim()
                    .parse::<f64>()
                    .map_err(|_| PyValueError::new_err(format!("up {s}: '{p}' is not a number")))
            })
            .collect::<PyResult<_>>()?,
        Err(_) => up.extract().map_err(|_| {
            PyValueError::new_err("up: expected three numbers x, y, z or a string \"x,y,z\"")
        })?,
    };
    if v.len() != 3 {
        return Err(PyValueError::new_err(format!(
            "up: expected three numbers x, y, z, got {v:?}"
        )));
    }
    place_cloud::scene::unit_up([v[0] as f32, v[1] as f32, v[2] as f32])
        .map_err(|e| PyValueError::new_err(as_flag("up", &e)))
}

fn inputs(
    objects: Option<&Bound<'_, PyAny>>,
    seed: u64,
    up: Option<&Bound<'_, PyAny>>,
    voxel: f32,
) -> PyResult<Inputs> {
    let mut config = PerceptionConfig {
        downsample: voxel,
        seed,
        ..PerceptionConfig::default()
    };
    if let Some(up) = up {
        config.gravity.up_hint = Some(parse_up(up)?);
    }
    config.validate().map_err(keyword_err)?;
    Ok(Inputs {
        objects: match objects {
            Some(o) => parse_objects(o)?,
            None => Vec::new(),
        },
        settings: ScanSettings {
            config,
            catalogue: Catalogue::default(),
            units_scale: None,
            max_points: place_cloud::cloud::DEFAULT_MAX_POINTS,
        },
    })
}

/// The raw cloud and the name errors give it, without the GIL.
fn load(scan: &Scan<'_>) -> place_cloud::Result<(PointCloud, String)> {
    match scan {
        Scan::File(p) => Ok((
            read_scan(&ScanSource::File(p.clone()))?,
            p.display().to_string(),
        )),
        Scan::Arrays(a) => Ok((cloud_from_arrays(a, ARRAY_NAME)?, ARRAY_NAME.into())),
    }
}

/// Places `objects` in the scan: the CLI's main job, as arrangement.json's dict.
#[pyfunction]
#[pyo3(signature = (points, colors=None, *, objects, seed=0, method=place_cloud::placement::Method::DEFAULT.name(), organised=None, single_view=None, up=None, model=None, voxel=0.02))]
#[allow(clippy::too_many_arguments)]
fn arrange<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    colors: Option<&Bound<'py, PyAny>>,
    objects: &Bound<'py, PyAny>,
    seed: u64,
    method: &str,
    organised: Option<(usize, usize)>,
    single_view: Option<[f64; 3]>,
    up: Option<&Bound<'py, PyAny>>,
    model: Option<PathBuf>,
    voxel: f32,
) -> PyResult<Bound<'py, PyAny>> {
    let method: Method = method
        .parse()
        .map_err(|e: place_cloud::Error| PyValueError::new_err(e.to_string()))?;
    let organised = organised.map(|(height, width)| Organised { height, width });
    let input = input_from(points, colors, organised, single_view)?;
    let scan = input.scan(organised, single_view);
    let inputs = inputs(Some(objects), seed, up, voxel)?;
    let report = py.detach(|| -> place_cloud::Result<_> {
        let clock = Instant::now();
        let (model, model_name) = match &model {
            Some(p) => (
                Some(Arc::new(HumanModel::load(p)?)),
                p.display().to_string(),
            ),
            None => (None, "embedded".to_string()),
        };
        let fitted = FittedMethod::fit(method, model, &[], seed)?;
        let model_ms = clock.elapsed().as_secs_f64() * 1e3; // unrounded, as the CLI
        let prepared = match &scan {
            Scan::File(p) => prepare_scan(
                &ScanSource::File(p.clone()),
                &inputs.objects,
                None,
                &inputs.settings,
                &place_cloud::Silent,
            )?,
            Scan::Arrays(_) => {
                let clock = Instant::now();
                let (raw, name) = load(&scan)?;
                let read_ms = ms(clock);
                let mut s =
                    prepare_cloud(raw, &name, &inputs.objects, None, &inputs.settings, &place_cloud::Silent)?;
                s.timings.0.insert(0, ("read".into(), read_ms));
                s
            }
        };
        let mut result = prepared.arrange(&fitted, seed, &model_name)?;
        result
            .report
            .timings_ms
            .0
            .insert(0, ("model".into(), model_ms));
        Ok(result.report)
    });
    let report = report.map_err(py_err)?;
    report_objects::to_python(py, &report)
}

/// Perceives the scan and counts placement candidates: the inspect report's dict.
#[pyfunction]
#[pyo3(signature = (points, colors=None, *, objects=None, seed=0, organised=None, single_view=None, up=None, voxel=0.02))]
#[allow(clippy::too_many_arguments)]
fn inspect<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    colors: Option<&Bound<'py, PyAny>>,
    objects: Option<&Bound<'py, PyAny>>,
    seed: u64,
    organised: Option<(usize, usize)>,
    single_view: Option<[f64; 3]>,
    up: Option<&Bound<'py, PyAny>>,
    voxel: f32,
) -> PyResult<Bound<'py, PyAny>> {
    let organised = organised.map(|(height, width)| Organised { height, width });
    let input = input_from(points, colors, organised, single_view)?;
    let scan = input.scan(organised, single_view);
    let inputs = inputs(objects, seed, up, voxel)?;
    let report = py
        .detach(|| -> place_cloud::Result<_> {
            let clock = Instant::now();
            let (raw, name) = load(&scan)?;
            let read_ms = ms(clock);
            inspect_report::inspect(&raw, &name, read_ms, &inputs.objects, &inputs.settings)
        })
        .map_err(py_err)?;
    report_objects::to_python(py, &report)
}

/// Reads a PLY or PCD file as numpy arrays.
#[pyfunction]
fn read<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyAny>> {
    let cloud = py
        .detach(|| read_scan(&ScanSource::File(path.clone())))
        .map_err(py_err)?;
    cloud_to_dict(py, &cloud)
}

/// Milliseconds since `since`, rounded to 1 µs as the library's `Timings::push`.
fn ms(since: Instant) -> f64 {
    (since.elapsed().as_secs_f64() * 1e6).round() / 1e3
}

#[pymodule]
#[pyo3(name = "_place_cloud")]
fn place_cloud_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(arrange, m)?)?;
    m.add_function(wrap_pyfunction!(inspect, m)?)?;
    m.add_function(wrap_pyfunction!(read, m)?)?;
    Ok(())
}
