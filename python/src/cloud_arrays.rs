//! numpy arrays <-> the library's `PointCloud`. Arrays are read through readonly
//! views (rust-numpy borrows, no numpy copy, any strides); the one copy is into the
//! cloud's own f32 points, made with the GIL released.

use numpy::ndarray::{ArrayView2, Axis};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use place_cloud::cloud::{Layout, PointCloud, Provenance, SourceFormat};
use place_cloud::math::Point3;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// `organised=(height, width)`: the rows are a row-major range image.
#[derive(Debug, Clone, Copy)]
pub struct Organised {
    /// Image rows.
    pub height: usize,
    /// Image columns.
    pub width: usize,
}

/// The borrowed numpy arrays, kept alive while their views are used.
pub enum Guard<'py> {
    F64(PyReadonlyArray2<'py, f64>),
    F32(PyReadonlyArray2<'py, f32>),
    U8(PyReadonlyArray2<'py, u8>),
}

/// A view of an Nx3 array in one of the accepted dtypes.
pub enum View<'a> {
    F64(ArrayView2<'a, f64>),
    F32(ArrayView2<'a, f32>),
    U8(ArrayView2<'a, u8>),
}

impl<'py> Guard<'py> {
    /// An Nx3 array of float64 or float32 (or uint8 when `allow_u8`), else a
    /// `ValueError` naming `what`.
    pub fn new(a: &Bound<'py, PyAny>, what: &str, allow_u8: bool) -> PyResult<Self> {
        let g = if let Ok(x) = a.extract::<PyReadonlyArray2<'py, f64>>() {
            Guard::F64(x)
        } else if let Ok(x) = a.extract::<PyReadonlyArray2<'py, f32>>() {
            Guard::F32(x)
        } else if let (true, Ok(x)) = (allow_u8, a.extract::<PyReadonlyArray2<'py, u8>>()) {
            Guard::U8(x)
        } else {
            let dtypes = if allow_u8 {
                "float64, float32 (0-1) or uint8"
            } else {
                "float64 or float32"
            };
            return Err(PyValueError::new_err(format!(
                "{what}: expected a 2-D numpy array of {dtypes} with 3 columns, got {}",
                describe(a)
            )));
        };
        let shape = match &g {
            Guard::F64(x) => x.shape().to_vec(),
            Guard::F32(x) => x.shape().to_vec(),
            Guard::U8(x) => x.shape().to_vec(),
        };
        if shape[1] != 3 {
            return Err(PyValueError::new_err(format!(
                "{what}: expected shape (N, 3), got ({}, {})",
                shape[0], shape[1]
            )));
        }
        Ok(g)
    }

    /// The view (no copy).
    pub fn view(&self) -> View<'_> {
        match self {
            Guard::F64(x) => View::F64(x.as_array()),
            Guard::F32(x) => View::F32(x.as_array()),
            Guard::U8(x) => View::U8(x.as_array()),
        }
    }

    fn rows(&self) -> usize {
        match self {
            Guard::F64(x) => x.shape()[0],
            Guard::F32(x) => x.shape()[0],
            Guard::U8(x) => x.shape()[0],
        }
    }
}

/// What an object is, for messages: numpy arrays say dtype and shape.
fn describe(a: &Bound<'_, PyAny>) -> String {
    let dtype = a.getattr("dtype").map(|d| d.to_string());
    let shape = a.getattr("shape").map(|s| s.to_string());
    match (dtype, shape) {
        (Ok(d), Ok(s)) => format!("dtype {d} and shape {s}"),
        _ => a
            .get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_else(|_| "an unknown object".into()),
    }
}

/// The points and colours arrays, checked, with their guards.
pub struct ArrayGuards<'py> {
    points: Guard<'py>,
    colors: Option<Guard<'py>>,
}

impl<'py> ArrayGuards<'py> {
    /// Checks dtypes and shapes; `colors` must have as many rows as `points`.
    pub fn new(
        points: &Bound<'py, PyAny>,
        colors: Option<&Bound<'py, PyAny>>,
        organised: Option<Organised>,
    ) -> PyResult<Self> {
        let points = Guard::new(points, "points", false)?;
        let n = points.rows();
        let colors = match colors {
            Some(c) => {
                let g = Guard::new(c, "colors", true)?;
                if g.rows() != n {
                    return Err(PyValueError::new_err(format!(
                        "colors: {} rows for {n} points",
                        g.rows()
                    )));
                }
                Some(g)
            }
            None => None,
        };
        if let Some(o) = organised {
            if o.height.checked_mul(o.width) != Some(n) || n == 0 {
                return Err(PyValueError::new_err(format!(
                    "organised=({}, {}): a range image of {} pixels, but points has {n} rows \
                     (give every pixel, NaN where there is no depth)",
                    o.height,
                    o.width,
                    o.height.saturating_mul(o.width)
                )));
            }
        }
        Ok(ArrayGuards { points, colors })
    }

    /// The views, for use without the GIL.
    pub fn arrays(
        &self,
        organised: Option<Organised>,
        single_view: Option<[f64; 3]>,
    ) -> Arrays<'_> {
        Arrays {
            points: self.points.view(),
            colors: self.colors.as_ref().map(|g| g.view()),
            organised,
            single_view,
        }
    }
}

/// A cloud given as arrays: Nx3 points, optional Nx3 colours, its layout and origin.
pub struct Arrays<'a> {
    points: View<'a>,
    colors: Option<View<'a>>,
    organised: Option<Organised>,
    single_view: Option<[f64; 3]>,
}

/// Colour channel to 8 bits: floats are 0-1 (Open3D), rounded and clamped.
fn channel_f(v: f64) -> u8 {
    (v * 255.0).round().clamp(0.0, 255.0) as u8
}

/// The cloud: rows with a NaN/inf coordinate are dropped and counted, as the readers
/// do; `organised` keeps each kept row's pixel; `single_view` is the sensor origin.
/// `name` names the arrays in errors.
pub fn cloud_from_arrays(a: &Arrays<'_>, name: &str) -> place_cloud::Result<PointCloud> {
    let n = match &a.points {
        View::F64(v) => v.nrows(),
        View::F32(v) => v.nrows(),
        View::U8(v) => v.nrows(),
    };
    let mut keep: Vec<usize> = Vec::with_capacity(n);
    let mut points: Vec<Point3> = Vec::with_capacity(n);
    let mut push = |i: usize, x: f64, y: f64, z: f64| {
        if x.is_finite() && y.is_finite() && z.is_finite() {
            keep.push(i);
            points.push(Point3::new(x as f32, y as f32, z as f32));
        }
    };
    match &a.points {
        View::F64(v) => {
            for (i, r) in v.axis_iter(Axis(0)).enumerate() {
                push(i, r[0], r[1], r[2]);
            }
        }
        View::F32(v) => {
            for (i, r) in v.axis_iter(Axis(0)).enumerate() {
                push(i, r[0] as f64, r[1] as f64, r[2] as f64);
            }
        }
        View::U8(_) => unreachable!("points are never uint8"),
    }
    if points.is_empty() {
        let why = if n == 0 {
            "the array has no rows".to_string()
        } else {
            format!("all {n} declared points have NaN/inf coordinates")
        };
        return Err(place_cloud::Error::content(
            name,
            format!("no valid points: {why}"),
        ));
    }
    let colors = a.colors.as_ref().map(|c| match c {
        View::F64(v) => keep
            .iter()
            .map(|&i| [0, 1, 2].map(|k| channel_f(v[[i, k]])))
            .collect(),
        View::F32(v) => keep
            .iter()
            .map(|&i| [0, 1, 2].map(|k| channel_f(v[[i, k]] as f64)))
            .collect(),
        View::U8(v) => keep.iter().map(|&i| [0, 1, 2].map(|k| v[[i, k]])).collect(),
    });
    if let Some(o) = a.single_view {
        if o.iter().any(|v| !v.is_finite()) {
            return Err(place_cloud::Error::invalid(
                "single_view",
                format!("the sensor origin must be finite, got {o:?}"),
            ));
        }
    }
    let dropped = n - points.len();
    let mut cloud = PointCloud::from_points(points);
    cloud.colors = colors;
    if let Some(o) = a.organised {
        cloud.layout = Layout::Organised {
            width: o.width as u32,
            height: o.height as u32,
            pixels: keep.iter().map(|&i| i as u32).collect(),
        };
    }
    cloud.sensor_origin = a
        .single_view
        .map(|o| Point3::new(o[0] as f32, o[1] as f32, o[2] as f32));
    cloud.provenance = Provenance {
        declared: n,
        invalid_dropped: dropped,
        ..cloud.provenance
    };
    Ok(cloud)
}

/// `read()`'s dict: `points` float32 (N, 3), `colors` uint8 (N, 3) or None,
/// `organised` (height, width) or None, `sensor_origin` float64 (3,) or None,
/// `labels` uint32 (N,) or None, `format`, `path`, `invalid_dropped`. An organised
/// scan gives every pixel, row-major, NaN points (colour 0) where there was no depth,
/// so `points.reshape(height, width, 3)` is the range image.
pub fn cloud_to_dict<'py>(py: Python<'py>, c: &PointCloud) -> PyResult<Bound<'py, PyAny>> {
    // Row of each kept point in the output.
    let (rows, row_of): (usize, Vec<usize>) = match &c.layout {
        Layout::Organised {
            width,
            height,
            pixels,
        } => (
            *width as usize * *height as usize,
            pixels.iter().map(|&p| p as usize).collect(),
        ),
        Layout::Unorganised => (c.len(), (0..c.len()).collect()),
    };
    let mut pts = vec![f32::NAN; rows * 3];
    for (p, &r) in c.points.iter().zip(&row_of) {
        pts[3 * r..3 * r + 3].copy_from_slice(&[p.x, p.y, p.z]);
    }
    let d = PyDict::new(py);
    let points = PyArray1::from_vec(py, pts).reshape([rows, 3])?;
    d.set_item("points", points)?;
    let colors: Option<Bound<'py, PyArray2<u8>>> = match &c.colors {
        Some(cols) => {
            let mut v = vec![0u8; rows * 3];
            for (col, &r) in cols.iter().zip(&row_of) {
                v[3 * r..3 * r + 3].copy_from_slice(col);
            }
            Some(PyArray1::from_vec(py, v).reshape([rows, 3])?)
        }
        None => None,
    };
    d.set_item("colors", colors)?;
    let labels = c.labels.as_ref().map(|ls| {
        let mut v = vec![0u32; rows];
        for (l, &r) in ls.iter().zip(&row_of) {
            v[r] = *l;
        }
        PyArray1::from_vec(py, v)
    });
    d.set_item("labels", labels)?;
    let organised = match &c.layout {
        Layout::Organised { width, height, .. } => Some((*height, *width)),
        Layout::Unorganised => None,
    };
    d.set_item("organised", organised)?;
    d.set_item(
        "sensor_origin",
        c.sensor_origin
            .map(|o| PyArray1::from_vec(py, vec![o.x as f64, o.y as f64, o.z as f64])),
    )?;
    let format = match c.provenance.format {
        SourceFormat::Ply => "ply",
        SourceFormat::Pcd => "pcd",
        SourceFormat::Rgbd => "rgbd",
        SourceFormat::Memory => "memory",
    };
    d.set_item("format", format)?;
    d.set_item("path", c.provenance.path.display().to_string())?;
    d.set_item("invalid_dropped", c.provenance.invalid_dropped)?;
    Ok(d.into_any())
}
