//! Readers and the PLY writer: real clouds from ../shared, the grabber back-projection
//! check, round trips, and bad input (each an error naming the file and the problem).

use crate::shared_or_skip;
use crate::util::shared_dir;
use place_cloud::cloud::{
    read_pcd, read_pcd_bytes, read_ply, read_ply_bytes, read_rgbd, read_scan, read_scan_with,
    write_ply, Layout, PlyEncoding, PointCloud, ReadOptions, ScanSource, SourceFormat, Units,
};
use place_cloud::math::{Point3, Vector3};
use proptest::prelude::*;
use std::path::{Path, PathBuf};

// ---------------------------------------------------------------- helpers

/// Index of the point at each pixel of an organised cloud.
fn by_pixel(c: &PointCloud) -> Vec<Option<usize>> {
    let Layout::Organised {
        width,
        height,
        pixels,
    } = &c.layout
    else {
        panic!(
            "{}: expected an organised cloud",
            c.provenance.path.display()
        )
    };
    let mut out = vec![None; (*width * *height) as usize];
    for (i, &p) in pixels.iter().enumerate() {
        out[p as usize] = Some(i);
    }
    out
}

fn scan(p: &Path) -> ScanSource {
    ScanSource::File(p.to_path_buf())
}

/// The error message of reading `p` with `read_scan`, which must fail.
fn scan_err(p: &Path) -> String {
    match read_scan(&scan(p)) {
        Ok(c) => panic!(
            "{}: expected an error, read {} points",
            p.display(),
            c.len()
        ),
        Err(e) => e.to_string(),
    }
}

fn assert_names(msg: &str, file: &str, problem: &str) {
    assert!(msg.contains(file), "message does not name {file}: {msg}");
    assert!(
        msg.contains(problem),
        "message does not say '{problem}': {msg}"
    );
}

fn all_pcds(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            all_pcds(&p, out);
        } else if p.extension().is_some_and(|e| e == "pcd") {
            out.push(p);
        }
    }
}

/// A PLY scalar type, for building test files by hand.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Ty {
    U8,
    U16,
    I32,
    F32,
    F64,
}

impl Ty {
    fn name(self) -> &'static str {
        match self {
            Ty::U8 => "uchar",
            Ty::U16 => "ushort",
            Ty::I32 => "int",
            Ty::F32 => "float",
            Ty::F64 => "double",
        }
    }

    fn bytes(self, v: f64, be: bool) -> Vec<u8> {
        macro_rules! b {
            ($x:expr) => {
                if be {
                    $x.to_be_bytes().to_vec()
                } else {
                    $x.to_le_bytes().to_vec()
                }
            };
        }
        match self {
            Ty::U8 => vec![v as u8],
            Ty::U16 => b!(v as u16),
            Ty::I32 => b!(v as i32),
            Ty::F32 => b!(v as f32),
            Ty::F64 => b!(v),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Enc {
    Ascii,
    Le,
    Be,
}

/// One property column of a hand-built PLY: a scalar, or a list of `n` ints per vertex.
enum Col {
    Scalar(&'static str, Ty, Vec<f64>),
    List(&'static str, usize),
}

/// Builds a PLY with one vertex element of `cols` followed by a face element.
fn build_ply(enc: Enc, n: usize, cols: &[Col]) -> Vec<u8> {
    let mut h = String::from("ply\n");
    h += match enc {
        Enc::Ascii => "format ascii 1.0\n",
        Enc::Le => "format binary_little_endian 1.0\n",
        Enc::Be => "format binary_big_endian 1.0\n",
    };
    h += "comment built by hand in tests/readers.rs\n";
    h += &format!("element vertex {n}\n");
    for c in cols {
        match c {
            Col::Scalar(name, ty, _) => h += &format!("property {} {name}\n", ty.name()),
            Col::List(name, _) => h += &format!("property list uchar int {name}\n"),
        }
    }
    h += "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
    let mut b = h.into_bytes();
    let be = enc == Enc::Be;
    for i in 0..n {
        let mut line = Vec::new();
        for c in cols {
            match c {
                Col::Scalar(_, ty, vals) => match enc {
                    Enc::Ascii => line.push(format!("{}", vals[i])),
                    _ => b.extend(ty.bytes(vals[i], be)),
                },
                Col::List(_, len) => match enc {
                    Enc::Ascii => {
                        line.push(len.to_string());
                        line.extend((0..*len).map(|k| (k * 7).to_string()));
                    }
                    _ => {
                        b.push(*len as u8);
                        for k in 0..*len {
                            b.extend(Ty::I32.bytes((k * 7) as f64, be));
                        }
                    }
                },
            }
        }
        if enc == Enc::Ascii {
            b.extend(line.join(" ").into_bytes());
            b.push(b'\n');
        }
    }
    match enc {
        Enc::Ascii => b.extend(b"3 0 1 2\n"),
        _ => {
            b.push(3);
            for k in 0..3 {
                b.extend(Ty::I32.bytes(k as f64, be));
            }
        }
    }
    b
}

/// A PCD field: name, TYPE, SIZE, COUNT.
type PcdField<'a> = (&'a str, char, usize, usize);

/// A PCD header for `fields`.
fn pcd_header(fields: &[PcdField], w: usize, h: usize, data: &str) -> String {
    let join = |f: &dyn Fn(&PcdField) -> String| fields.iter().map(f).collect::<Vec<_>>().join(" ");
    format!(
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS {}\nSIZE {}\nTYPE {}\nCOUNT {}\nWIDTH {w}\nHEIGHT {h}\nVIEWPOINT 0.5 -1 2 1 0 0 0\nPOINTS {}\nDATA {data}\n",
        join(&|f| f.0.to_string()),
        join(&|f| f.2.to_string()),
        join(&|f| f.1.to_string()),
        join(&|f| f.3.to_string()),
        w * h
    )
}

/// An LZF stream of literal runs only (valid LZF, no compression).
fn lzf_literal(data: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    for chunk in data.chunks(32) {
        out.push((chunk.len() - 1) as u8);
        out.extend_from_slice(chunk);
    }
    out
}

// ---------------------------------------------------------------- real clouds

#[test]
fn office1_compressed_and_uncompressed_load_identically() {
    let a_path = shared_or_skip!("pcl/office1.pcd");
    let b_path = a_path.with_file_name("office1_uncompressed.pcd");
    let a = read_pcd(&a_path).unwrap();
    let b = read_pcd(&b_path).unwrap();
    assert_eq!(a.len(), b.len());
    assert!(a.len() > 200_000, "office1 has {} valid points", a.len());
    let bits = |c: &PointCloud| -> Vec<[u32; 3]> {
        c.points
            .iter()
            .map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
            .collect()
    };
    assert!(bits(&a) == bits(&b), "points differ bitwise");
    assert_eq!(a.colors, b.colors);
    assert!(a.colors.is_some());
    assert_eq!(a.layout, b.layout);
    assert_eq!(a.sensor_origin, b.sensor_origin);
    assert_eq!(a.provenance.declared, 640 * 480);
    assert_eq!(a.provenance.declared, b.provenance.declared);
    assert_eq!(a.provenance.invalid_dropped, b.provenance.invalid_dropped);
    assert_eq!(a.provenance.invalid_dropped, 640 * 480 - a.len());
}

#[test]
fn every_shared_pcd_loads_with_plausible_points() {
    shared_or_skip!("pcl/office1.pcd");
    let mut files = Vec::new();
    all_pcds(&shared_dir().unwrap().join("clouds"), &mut files);
    assert!(files.len() >= 18, "found only {} .pcd files", files.len());
    for f in &files {
        // read_scan also runs the millimetre check: every shared cloud is in metres.
        let c = read_scan(&scan(f)).unwrap_or_else(|e| panic!("{e}"));
        let p = &c.provenance;
        let (lo, hi) = c.bounds().unwrap();
        println!(
            "{:<60} {:>7} valid of {:>7} ({:>6} dropped) organised={} colours={} labels={} extent {:.2} x {:.2} x {:.2} m",
            f.strip_prefix(shared_dir().unwrap()).unwrap().display(),
            c.len(),
            p.declared,
            p.invalid_dropped,
            c.is_organised(),
            c.colors.is_some(),
            c.labels.is_some(),
            hi.x - lo.x,
            hi.y - lo.y,
            hi.z - lo.z
        );
        assert_eq!(p.format, SourceFormat::Pcd);
        assert_eq!(p.declared, c.len() + p.invalid_dropped);
        assert!(
            c.len() >= 50_000,
            "{}: only {} valid points",
            f.display(),
            c.len()
        );
        assert!(
            c.len() as f64 >= 0.3 * p.declared as f64,
            "{}: {} of {} valid",
            f.display(),
            c.len(),
            p.declared
        );
        let extent = (hi - lo).max();
        assert!(
            (0.3..60.0).contains(&extent),
            "{}: extent {extent} m is not a room or a table",
            f.display()
        );
        if f.to_string_lossy().contains("mosd") {
            let labels = c.labels.as_ref().expect("mosd clouds have a label field");
            assert!(
                labels.iter().any(|&l| (1..=9).contains(&l)),
                "no table labels"
            );
            assert!(labels.iter().any(|&l| l >= 20), "no object labels");
        }
    }
}

#[test]
fn grabber_depth_png_back_projects_to_its_pcd_within_1mm() {
    let first = shared_or_skip!("pcl/grabber/frame_20121214T142255.814212.pcd");
    let dir = first.parent().unwrap();
    let mut stems: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "xml").then(|| p.file_stem().unwrap().to_string_lossy().into())
        })
        .collect();
    stems.sort();
    assert_eq!(stems.len(), 3);
    for stem in &stems {
        let pcd = read_pcd(&dir.join(format!("{stem}.pcd"))).unwrap();
        let rgbd = read_rgbd(
            &dir.join(format!("{stem}_depth.png")),
            &dir.join(format!("{stem}.xml")),
            Some(&dir.join(format!("{stem}_rgb.png"))),
        )
        .unwrap();
        assert_eq!(rgbd.sensor_origin, Some(Point3::origin()));
        let (pa, pb) = (by_pixel(&pcd), by_pixel(&rgbd));
        assert_eq!(pa.len(), 640 * 480);
        assert_eq!(pb.len(), 640 * 480);
        let (mut both, mut max_err) = (0usize, 0.0f32);
        for (px, (ia, ib)) in pa.iter().zip(&pb).enumerate() {
            match (ia, ib) {
                (Some(i), Some(j)) => {
                    both += 1;
                    max_err = max_err.max((pcd.points[*i] - rgbd.points[*j]).norm());
                }
                (None, None) => {}
                _ => panic!(
                    "{stem}: pixel {px} is valid in only one of the PCD ({}) and the depth PNG ({})",
                    ia.is_some(),
                    ib.is_some()
                ),
            }
        }
        println!(
            "{stem}: {both} pixels valid in both, {} invalid in both, max distance {:.3e} m",
            640 * 480 - both,
            max_err
        );
        assert!(both > 200_000, "{stem}: only {both} valid pixels");
        assert!(max_err <= 1e-3, "{stem}: max distance {max_err} m");
        assert_eq!(rgbd.provenance.invalid_dropped, 640 * 480 - both);
        // The colour PNG and the PCD's packed rgba agree too (same frame).
        let (ca, cb) = (pcd.colors.as_ref().unwrap(), rgbd.colors.as_ref().unwrap());
        let same = pa
            .iter()
            .zip(&pb)
            .filter_map(|(a, b)| Some((ca[(*a)?], cb[(*b)?])))
            .filter(|(a, b)| a == b)
            .count();
        println!("{stem}: colour equal on {same} of {both} pixels");
        assert!(
            same as f64 >= 0.99 * both as f64,
            "{stem}: colours disagree"
        );
    }
}

// ---------------------------------------------------------------- PLY round trips

#[test]
fn ply_hand_built_all_encodings_types_and_extras() {
    let n = 5;
    let xs = vec![0.5, -1.25, 3.0, 1e-3, 250.0];
    let ys = vec![1.0, 2.0, -3.5, 0.0, -0.125];
    let zs = vec![2.0, 0.25, 1.5, 7.0, 0.5];
    for enc in [Enc::Ascii, Enc::Le, Enc::Be] {
        for xyz_ty in [Ty::F32, Ty::F64] {
            for (col_ty, scale) in [(Ty::U8, 1.0), (Ty::U16, 257.0), (Ty::F32, 1.0 / 255.0)] {
                let rgb: Vec<[f64; 3]> = (0..n)
                    .map(|i| [i as f64 * 50.0, 255.0 - i as f64 * 20.0, (i * i) as f64])
                    .collect();
                let chan = |k: usize| rgb.iter().map(|c| c[k] * scale).collect::<Vec<_>>();
                let cols = vec![
                    Col::Scalar("x", xyz_ty, xs.clone()),
                    Col::Scalar("extra_before", Ty::I32, vec![-7.0; n]),
                    Col::Scalar("y", xyz_ty, ys.clone()),
                    Col::List("neighbours", 3),
                    Col::Scalar("z", xyz_ty, zs.clone()),
                    Col::Scalar("nx", Ty::F32, vec![0.0; n]),
                    Col::Scalar("ny", Ty::F32, vec![0.0; n]),
                    Col::Scalar("nz", Ty::F32, vec![-2.0; n]),
                    Col::Scalar("red", col_ty, chan(0)),
                    Col::Scalar("green", col_ty, chan(1)),
                    Col::Scalar("blue", col_ty, chan(2)),
                    Col::Scalar("alpha", Ty::U8, vec![255.0; n]),
                    Col::Scalar("label", Ty::U16, (0..n).map(|i| i as f64 * 3.0).collect()),
                    Col::Scalar("scalar_intensity", Ty::F64, vec![0.7; n]),
                ];
                let bytes = build_ply(enc, n, &cols);
                let what = format!("{enc:?} xyz {xyz_ty:?} colour {col_ty:?}");
                let c = read_ply_bytes(&bytes, Path::new("hand.ply"))
                    .unwrap_or_else(|e| panic!("{what}: {e}"));
                assert_eq!(c.len(), n, "{what}");
                for i in 0..n {
                    let want = Point3::new(xs[i] as f32, ys[i] as f32, zs[i] as f32);
                    assert_eq!(c.points[i], want, "{what}: point {i}");
                    let want_c = rgb[i].map(|v| v as u8);
                    assert_eq!(c.colors.as_ref().unwrap()[i], want_c, "{what}: colour {i}");
                    assert_eq!(c.normals.as_ref().unwrap()[i], -Vector3::z(), "{what}");
                    assert_eq!(c.labels.as_ref().unwrap()[i], i as u32 * 3, "{what}");
                }
            }
        }
    }
}

#[test]
fn ply_double_xyz_reads_values_not_zeros() {
    // Open3D writes double x/y/z; a reader that only handles float reads zeros.
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("open3d_style.ply");
    let xs = vec![1.5, -2.25, 1234.5678];
    let cols = vec![
        Col::Scalar("x", Ty::F64, xs.clone()),
        Col::Scalar("y", Ty::F64, vec![0.1, 0.2, 0.3]),
        Col::Scalar("z", Ty::F64, vec![-9.0, 8.0, 7.0]),
    ];
    std::fs::write(&p, build_ply(Enc::Le, 3, &cols)).unwrap();
    let c = read_ply(&p).unwrap();
    assert_eq!(c.points[2], Point3::new(1234.5678, 0.3, 7.0));
    assert!(c.points.iter().all(|q| q.x != 0.0 && q.z != 0.0));
}

#[test]
fn ply_writer_round_trips_both_encodings() {
    let dir = tempfile::tempdir().unwrap();
    let mut c = PointCloud::from_points(vec![
        Point3::new(0.1, 0.2, 0.3),
        Point3::new(-1e-7, 3.4e5, -0.0),
        Point3::new(f32::MIN_POSITIVE, -f32::MAX, 1.0),
    ]);
    c.colors = Some(vec![[1, 2, 3], [255, 0, 128], [9, 9, 9]]);
    c.normals = Some(vec![
        Vector3::x(),
        Vector3::new(0.6, 0.8, 0.0),
        -Vector3::z(),
    ]);
    c.labels = Some(vec![0, 42, u32::MAX]);
    for enc in [PlyEncoding::BinaryLittleEndian, PlyEncoding::Ascii] {
        let p = dir.path().join(format!("{enc:?}.ply"));
        write_ply(&p, &c, enc).unwrap();
        let r = read_ply(&p).unwrap();
        assert_eq!(r.points.len(), 3);
        for (a, b) in r.points.iter().zip(&c.points) {
            assert_eq!(
                [a.x.to_bits(), a.y.to_bits(), a.z.to_bits()],
                [b.x.to_bits(), b.y.to_bits(), b.z.to_bits()],
                "{enc:?}"
            );
        }
        assert_eq!(r.colors, c.colors);
        assert_eq!(r.labels, c.labels);
        for (a, b) in r.normals.unwrap().iter().zip(c.normals.as_ref().unwrap()) {
            assert!((a - b).norm() < 1e-6);
        }
        // Only the target is left in the directory (atomic write, no temp file).
        assert!(std::fs::read_dir(dir.path()).unwrap().all(|e| !e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .contains("tmp")));
    }
    let bare = PointCloud::from_points(vec![Point3::new(1.0, 2.0, 3.0)]);
    let p = dir.path().join("bare.ply");
    write_ply(&p, &bare, PlyEncoding::BinaryLittleEndian).unwrap();
    assert_eq!(std::fs::metadata(&p).unwrap().len() as usize, {
        let text = std::fs::read(&p).unwrap();
        let h = text.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
        h + 12
    });
    let r = read_ply(&p).unwrap();
    assert!(r.colors.is_none() && r.normals.is_none() && r.labels.is_none());
}

fn finite_f32() -> impl Strategy<Value = f32> {
    prop_oneof![
        prop::num::f32::NORMAL | prop::num::f32::SUBNORMAL | prop::num::f32::ZERO,
        -20.0f32..20.0,
    ]
}

fn arb_cloud() -> impl Strategy<Value = PointCloud> {
    (1usize..80, any::<[bool; 3]>()).prop_flat_map(|(n, [with_c, with_n, with_l])| {
        (
            prop::collection::vec((finite_f32(), finite_f32(), finite_f32()), n),
            prop::collection::vec(any::<[u8; 3]>(), n),
            prop::collection::vec((-1.0f32..1.0, -1.0f32..1.0, 0.2f32..1.0), n),
            prop::collection::vec(any::<u32>(), n),
        )
            .prop_map(move |(p, c, nr, l)| {
                let mut cloud = PointCloud::from_points(
                    p.iter().map(|&(x, y, z)| Point3::new(x, y, z)).collect(),
                );
                if with_c {
                    cloud.colors = Some(c);
                }
                if with_n {
                    cloud.normals = Some(
                        nr.iter()
                            .map(|&(x, y, z)| Vector3::new(x, y, z).normalize())
                            .collect(),
                    );
                }
                if with_l {
                    cloud.labels = Some(l);
                }
                cloud
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn ply_round_trip_of_random_clouds(cloud in arb_cloud(), ascii in any::<bool>()) {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("r.ply");
        let enc = if ascii { PlyEncoding::Ascii } else { PlyEncoding::BinaryLittleEndian };
        write_ply(&p, &cloud, enc).unwrap();
        let r = read_ply(&p).unwrap();
        prop_assert_eq!(r.len(), cloud.len());
        prop_assert_eq!(r.provenance.invalid_dropped, 0);
        for (a, b) in r.points.iter().zip(&cloud.points) {
            prop_assert_eq!(
                [a.x.to_bits(), a.y.to_bits(), a.z.to_bits()],
                [b.x.to_bits(), b.y.to_bits(), b.z.to_bits()]
            );
        }
        prop_assert_eq!(&r.colors, &cloud.colors);
        prop_assert_eq!(&r.labels, &cloud.labels);
        prop_assert_eq!(r.normals.is_some(), cloud.normals.is_some());
        if let (Some(a), Some(b)) = (&r.normals, &cloud.normals) {
            for (x, y) in a.iter().zip(b) {
                prop_assert!((x - y).norm() < 1e-6);
            }
        }
    }
}

// ---------------------------------------------------------------- PCD features

#[test]
fn pcd_features_packed_colours_labels_count_viewpoint() {
    // x y z, a 3-value histogram (COUNT 3, skipped), packed float rgb, uint label.
    let fields = [
        ("x", 'F', 4, 1),
        ("y", 'F', 4, 1),
        ("z", 'F', 4, 1),
        ("hist", 'F', 4, 3),
        ("rgb", 'F', 4, 1),
        ("label", 'U', 4, 1),
    ];
    let pts = [
        ([1.0f32, 2.0, 3.0], 0x00ff8010u32, 7u32),
        ([f32::NAN, f32::NAN, f32::NAN], 0, 0),
        ([-0.5, 0.25, 4.0], 0x000000ffu32, 21),
        ([0.0, 0.0, 1.0], 0x00123456u32, 1),
    ];
    let mut binary = pcd_header(&fields, 2, 2, "binary").into_bytes();
    let mut ascii = pcd_header(&fields, 2, 2, "ascii");
    // Field-major body for binary_compressed.
    let mut columns: Vec<Vec<u8>> = vec![Vec::new(); fields.len()];
    for (xyz, rgb, label) in pts {
        let mut rec: Vec<Vec<u8>> = xyz.iter().map(|v| v.to_le_bytes().to_vec()).collect();
        rec.push(
            [9.0f32, 8.0, 7.0]
                .iter()
                .flat_map(|v| v.to_le_bytes())
                .collect(),
        );
        rec.push(f32::from_bits(rgb).to_le_bytes().to_vec());
        rec.push(label.to_le_bytes().to_vec());
        for (k, r) in rec.into_iter().enumerate() {
            binary.extend(&r);
            columns[k].extend(r);
        }
        ascii += &format!("{} {} {} 9 8 7 {rgb} {label}\n", xyz[0], xyz[1], xyz[2]);
    }
    let raw: Vec<u8> = columns.concat();
    let packed = lzf_literal(&raw);
    let mut compressed = pcd_header(&fields, 2, 2, "binary_compressed").into_bytes();
    compressed.extend((packed.len() as u32).to_le_bytes());
    compressed.extend((raw.len() as u32).to_le_bytes());
    compressed.extend(&packed);
    let clouds = [
        read_pcd_bytes(&binary, Path::new("b.pcd")).unwrap(),
        read_pcd_bytes(ascii.as_bytes(), Path::new("a.pcd")).unwrap(),
        read_pcd_bytes(&compressed, Path::new("c.pcd")).unwrap(),
    ];
    for c in &clouds {
        let name = c.provenance.path.display().to_string();
        assert_eq!(c.len(), 3, "{name}");
        assert_eq!(c.provenance.invalid_dropped, 1, "{name}");
        assert_eq!(c.points[1], Point3::new(-0.5, 0.25, 4.0), "{name}");
        assert_eq!(
            c.colors.as_ref().unwrap(),
            &vec![[0xff, 0x80, 0x10], [0, 0, 0xff], [0x12, 0x34, 0x56]],
            "{name}"
        );
        assert_eq!(c.labels.as_ref().unwrap(), &vec![7, 21, 1], "{name}");
        assert_eq!(
            c.layout,
            Layout::Organised {
                width: 2,
                height: 2,
                pixels: vec![0, 2, 3]
            },
            "{name}"
        );
        assert_eq!(c.sensor_origin, Some(Point3::new(0.5, -1.0, 2.0)), "{name}");
    }
    // rgba as uint.
    let f2 = [
        ("x", 'F', 4, 1),
        ("y", 'F', 4, 1),
        ("z", 'F', 4, 1),
        ("rgba", 'U', 4, 1),
    ];
    let s = pcd_header(&f2, 1, 1, "ascii") + "1 1 1 4294901760\n";
    let c = read_pcd_bytes(s.as_bytes(), Path::new("u.pcd")).unwrap();
    assert_eq!(c.colors.unwrap(), vec![[0xff, 0, 0]]);
}

// ---------------------------------------------------------------- bad input

const XYZ: [PcdField; 3] = [("x", 'F', 4, 1), ("y", 'F', 4, 1), ("z", 'F', 4, 1)];

#[test]
fn bad_empty_files() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["empty.ply", "empty.pcd", "empty.xyz"] {
        let p = dir.path().join(name);
        std::fs::write(&p, b"").unwrap();
        assert_names(&scan_err(&p), name, "empty file (0 bytes)");
    }
    // Direct readers too.
    let p = dir.path().join("empty.ply");
    assert_names(
        &read_ply(&p).unwrap_err().to_string(),
        "empty.ply",
        "empty file",
    );
    assert_names(
        &read_pcd(&p).unwrap_err().to_string(),
        "empty.ply",
        "empty file",
    );
}

#[test]
fn bad_header_promises_more_points_than_the_file_holds() {
    let dir = tempfile::tempdir().unwrap();
    let cols = |n: usize| {
        vec![
            Col::Scalar("x", Ty::F32, vec![1.0; n]),
            Col::Scalar("y", Ty::F32, vec![1.0; n]),
            Col::Scalar("z", Ty::F32, vec![1.0; n]),
        ]
    };
    // An ascii PLY whose header says 1000 vertices over a body of 81.
    let full = build_ply(Enc::Ascii, 81, &cols(81));
    let text = String::from_utf8(full)
        .unwrap()
        .replace("element vertex 81", "element vertex 1000");
    let text = text.replace("3 0 1 2\n", "");
    let p = dir.path().join("office.ply");
    std::fs::write(&p, text).unwrap();
    assert_names(
        &scan_err(&p),
        "office.ply",
        "header declares 1000 vertices but the body ends after 81 (truncated file?)",
    );
    // An ascii PCD that says 10 points and holds 3.
    let s = pcd_header(&XYZ, 10, 1, "ascii") + "1 2 3\n4 5 6\n7 8 9\n";
    let p = dir.path().join("short.pcd");
    std::fs::write(&p, s).unwrap();
    assert_names(
        &scan_err(&p),
        "short.pcd",
        "declares 10 points but the ascii body ends after 3",
    );
}

#[test]
fn bad_truncated_binary_bodies() {
    let dir = tempfile::tempdir().unwrap();
    let cols = vec![
        Col::Scalar("x", Ty::F64, vec![1.0; 100]),
        Col::Scalar("y", Ty::F64, vec![1.0; 100]),
        Col::Scalar("z", Ty::F64, vec![1.0; 100]),
    ];
    for enc in [Enc::Le, Enc::Be] {
        let mut b = build_ply(enc, 100, &cols);
        b.truncate(b.len() - 13 - 24 * 30 - 12); // the face and 30.5 vertices gone
        let p = dir.path().join(format!("cut_{enc:?}.ply"));
        std::fs::write(&p, b).unwrap();
        assert_names(
            &scan_err(&p),
            &format!("cut_{enc:?}.ply"),
            "header declares 100 vertices but the body ends after 69 (truncated file?)",
        );
    }
    let mut b = pcd_header(&XYZ, 100, 1, "binary").into_bytes();
    b.extend(vec![0u8; 12 * 40 + 5]);
    let p = dir.path().join("cut.pcd");
    std::fs::write(&p, b).unwrap();
    assert_names(&scan_err(&p), "cut.pcd", "declares 100 points");
    assert_names(&scan_err(&p), "cut.pcd", "truncated");
    // binary_compressed: compressed size larger than what follows.
    let raw = vec![0u8; 12 * 4];
    let packed = lzf_literal(&raw);
    let mut b = pcd_header(&XYZ, 4, 1, "binary_compressed").into_bytes();
    b.extend((packed.len() as u32).to_le_bytes());
    b.extend((raw.len() as u32).to_le_bytes());
    b.extend(&packed[..packed.len() - 10]);
    let p = dir.path().join("cut_lzf.pcd");
    std::fs::write(&p, &b).unwrap();
    assert_names(&scan_err(&p), "cut_lzf.pcd", "truncated");
}

#[test]
fn bad_compressed_sizes_inconsistent() {
    let dir = tempfile::tempdir().unwrap();
    let raw = vec![0u8; 12 * 4];
    let packed = lzf_literal(&raw);
    let write = |name: &str, csize: u32, usize_: u32, body: &[u8]| {
        let mut b = pcd_header(&XYZ, 4, 1, "binary_compressed").into_bytes();
        b.extend(csize.to_le_bytes());
        b.extend(usize_.to_le_bytes());
        b.extend(body);
        let p = dir.path().join(name);
        std::fs::write(&p, b).unwrap();
        p
    };
    // Uncompressed size disagrees with POINTS x point size.
    let p = write("usize.pcd", packed.len() as u32, 40, &packed);
    assert_names(&scan_err(&p), "usize.pcd", "need 48");
    // Compressed data expands to fewer bytes than declared.
    let short = lzf_literal(&raw[..40]);
    let p = write("expands.pcd", short.len() as u32, 48, &short);
    assert_names(&scan_err(&p), "expands.pcd", "corrupt");
    // Garbage LZF (back reference before the start).
    let p = write("garbage.pcd", 4, 48, &[0xe0, 0xff, 0xff, 0xff]);
    assert_names(&scan_err(&p), "garbage.pcd", "corrupt");
    // The 8-byte size prefix is missing.
    let p = write("prefix.pcd", 0, 0, &[]);
    let mut b = std::fs::read(&p).unwrap();
    b.truncate(b.len() - 5);
    std::fs::write(&p, b).unwrap();
    assert_names(&scan_err(&p), "prefix.pcd", "truncated");
}

#[test]
fn bad_nan_and_inf_coordinates() {
    let dir = tempfile::tempdir().unwrap();
    let ply = |name: &str, xs: Vec<f64>| {
        let n = xs.len();
        let cols = vec![
            Col::Scalar("x", Ty::F32, xs),
            Col::Scalar("y", Ty::F32, vec![1.0; n]),
            Col::Scalar("z", Ty::F32, vec![1.0; n]),
        ];
        let p = dir.path().join(name);
        std::fs::write(&p, build_ply(Enc::Le, n, &cols)).unwrap();
        p
    };
    let p = ply(
        "all_nan.ply",
        vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY],
    );
    assert_names(
        &scan_err(&p),
        "all_nan.ply",
        "no valid points: all 3 declared points have NaN/inf coordinates",
    );
    let p = ply("some_nan.ply", vec![f64::NAN, 2.0, f64::INFINITY, 3.0]);
    let c = read_scan(&scan(&p)).unwrap();
    assert_eq!(
        c.points,
        vec![Point3::new(2.0, 1.0, 1.0), Point3::new(3.0, 1.0, 1.0)]
    );
    assert_eq!(c.provenance.invalid_dropped, 2);
    assert_eq!(c.provenance.declared, 4);
    // A double too large for f32 becomes inf and is dropped too.
    let cols = vec![
        Col::Scalar("x", Ty::F64, vec![1e300, 1.0]),
        Col::Scalar("y", Ty::F64, vec![1.0, 1.0]),
        Col::Scalar("z", Ty::F64, vec![1.0, 1.0]),
    ];
    let c = read_ply_bytes(&build_ply(Enc::Be, 2, &cols), Path::new("big.ply")).unwrap();
    assert_eq!(c.len(), 1);
    assert_eq!(c.provenance.invalid_dropped, 1);
    // PCD: an organised view that is all NaN.
    let s =
        pcd_header(&XYZ, 2, 2, "ascii") + "nan nan nan\nnan nan nan\nnan nan nan\nnan nan nan\n";
    let p = dir.path().join("all_nan.pcd");
    std::fs::write(&p, s).unwrap();
    assert_names(&scan_err(&p), "all_nan.pcd", "no valid points");
}

#[test]
fn bad_unknown_property_types() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("int64.ply");
    std::fs::write(
        &p,
        "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nproperty int64 t\nend_header\n1 2 3 4\n",
    )
    .unwrap();
    assert_names(&scan_err(&p), "int64.ply", "line 7");
    assert_names(
        &scan_err(&p),
        "int64.ply",
        "unknown PLY property type 'int64'",
    );
    let p = dir.path().join("f2.pcd");
    let s = pcd_header(
        &[("x", 'F', 4, 1), ("y", 'F', 4, 1), ("z", 'F', 2, 1)],
        1,
        1,
        "ascii",
    ) + "1 2 3\n";
    std::fs::write(&p, s).unwrap();
    assert_names(
        &scan_err(&p),
        "f2.pcd",
        "field 'z' has unknown type F of size 2",
    );
    let p = dir.path().join("q.pcd");
    let s = pcd_header(
        &[("x", 'F', 4, 1), ("y", 'F', 4, 1), ("z", 'Q', 4, 1)],
        1,
        1,
        "ascii",
    ) + "1 2 3\n";
    std::fs::write(&p, s).unwrap();
    assert_names(&scan_err(&p), "q.pcd", "unknown type Q");
}

#[test]
fn bad_directory_instead_of_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().join("scan.ply");
    std::fs::create_dir(&d).unwrap();
    assert_names(&scan_err(&d), "scan.ply", "is a directory");
    let e = read_scan(&ScanSource::Rgbd {
        depth: d.clone(),
        intrinsics: d.clone(),
        color: None,
        depth_settings: Default::default(),
    })
    .unwrap_err()
    .to_string();
    assert_names(&e, "scan.ply", "is a directory");
}

#[test]
fn bad_zero_byte_depth_png() {
    let dir = tempfile::tempdir().unwrap();
    let depth = dir.path().join("frame_depth.png");
    std::fs::write(&depth, b"").unwrap();
    let intr = dir.path().join("intr.json");
    std::fs::write(
        &intr,
        r#"{"fx": 525, "fy": 525, "cx": 320, "cy": 240, "depth_scale": 0.001}"#,
    )
    .unwrap();
    let e = read_scan(&ScanSource::Rgbd {
        depth: depth.clone(),
        intrinsics: intr,
        color: None,
        depth_settings: Default::default(),
    })
    .unwrap_err()
    .to_string();
    assert_names(&e, "frame_depth.png", "empty depth PNG (0 bytes)");
    // Given as a plain scan, a PNG needs its intrinsics.
    let png_as_scan = dir.path().join("d.png");
    std::fs::write(&png_as_scan, b"\x89PNG\r\n\x1a\n").unwrap();
    assert_names(&scan_err(&png_as_scan), "d.png", "--intrinsics");
}

/// A 6 x 4 x 2.5 m room's walls sampled on a grid, scaled by `s`.
fn room(s: f32) -> PointCloud {
    let mut pts = Vec::new();
    for i in 0..60 {
        for k in 0..25 {
            let (x, z) = (i as f32 * 0.1, k as f32 * 0.1);
            pts.push(Point3::new(x, 0.0, z) * s);
            pts.push(Point3::new(x, 4.0, z) * s);
            pts.push(Point3::new(x, k as f32 * 0.16, 0.0) * s);
        }
    }
    PointCloud::from_points(pts)
}

#[test]
fn bad_cloud_in_millimetres_is_detected_and_can_be_converted() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("room_mm.ply");
    write_ply(&p, &room(1000.0), PlyEncoding::BinaryLittleEndian).unwrap();
    let e = scan_err(&p);
    assert_names(&e, "room_mm.ply", "coordinates look like millimetres");
    assert_names(&e, "room_mm.ply", "rescale by 0.001");
    let opts = ReadOptions {
        units: Units::Millimetres,
        ..ReadOptions::default()
    };
    let c = read_scan_with(&scan(&p), &opts).unwrap();
    let want = room(1.0);
    let max_err = c
        .points
        .iter()
        .zip(&want.points)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0f32, f32::max);
    assert!(max_err < 1e-5, "{max_err}");
    // The same room in metres passes.
    let p = dir.path().join("room_m.ply");
    write_ply(&p, &room(1.0), PlyEncoding::Ascii).unwrap();
    assert_eq!(read_scan(&scan(&p)).unwrap().len(), want.len());
}

#[test]
fn content_decides_the_format_not_the_extension() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("really_a_ply.pcd");
    write_ply(&p, &room(1.0), PlyEncoding::BinaryLittleEndian).unwrap();
    assert_eq!(
        read_scan(&scan(&p)).unwrap().provenance.format,
        SourceFormat::Ply
    );
    let p = dir.path().join("really_a_pcd.ply");
    std::fs::write(&p, pcd_header(&XYZ, 1, 1, "ascii") + "1 2 3\n").unwrap();
    assert_eq!(
        read_scan(&scan(&p)).unwrap().provenance.format,
        SourceFormat::Pcd
    );
    let p = dir.path().join("noise.bin");
    std::fs::write(&p, b"\x00\x01garbage").unwrap();
    assert_names(&scan_err(&p), "noise.bin", "unknown scan format");
}

#[test]
fn ply_streamed_file_read_matches_in_memory_read() {
    // Big enough to cross read_ply's 1 MiB streaming steps, with a fixed-size element
    // before the vertices, big endian; and one whose header is longer than 64 KiB.
    let n = 70_001;
    let vals = |k: usize| {
        (0..n)
            .map(|i| ((i * 37 + k) % 1000) as f64 * 0.01 - 3.0)
            .collect::<Vec<_>>()
    };
    let cols = vec![
        Col::Scalar("x", Ty::F64, vals(0)),
        Col::Scalar("y", Ty::F32, vals(1)),
        Col::Scalar("z", Ty::F64, vals(2)),
        Col::Scalar("red", Ty::U8, (0..n).map(|i| (i % 256) as f64).collect()),
        Col::Scalar("green", Ty::U8, vec![3.0; n]),
        Col::Scalar("blue", Ty::U8, vec![4.0; n]),
    ];
    let body = build_ply(Enc::Be, n, &cols);
    let text_end = body.windows(11).position(|w| w == b"end_header\n").unwrap();
    let header = String::from_utf8(body[..text_end].to_vec()).unwrap();
    let before = header.replace(
        "element vertex",
        "element camera 2\nproperty float view_px\nproperty uchar flag\nelement vertex",
    );
    let mut with_camera = before.into_bytes();
    with_camera.extend_from_slice(b"end_header\n");
    for _ in 0..2 {
        with_camera.extend(Ty::F32.bytes(1.5, true));
        with_camera.push(1);
    }
    with_camera.extend_from_slice(&body[text_end + 11..]);
    let long_comments = "comment padding padding padding padding padding padding\n".repeat(2000);
    let mut long_header = header
        .replacen("comment", &format!("{long_comments}comment"), 1)
        .into_bytes();
    long_header.extend_from_slice(&body[text_end..]);
    let dir = tempfile::tempdir().unwrap();
    for (name, bytes) in [
        ("camera.ply", with_camera),
        ("long_header.ply", long_header),
    ] {
        let p = dir.path().join(name);
        std::fs::write(&p, &bytes).unwrap();
        let a = read_ply(&p).unwrap();
        let b = read_ply_bytes(&bytes, &p).unwrap();
        assert_eq!(a.len(), n, "{name}");
        assert_eq!(a.points, b.points, "{name}");
        assert_eq!(a.colors, b.colors, "{name}");
        let v = |k: usize| (((12345 * 37 + k) % 1000) as f64 * 0.01 - 3.0) as f32;
        assert_eq!(a.points[12345], Point3::new(v(0), v(1), v(2)), "{name}");
        assert_eq!(
            a.colors.as_ref().unwrap()[n - 1],
            [((n - 1) % 256) as u8, 3, 4],
            "{name}"
        );
    }
}
