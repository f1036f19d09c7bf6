//! Inputs in Open3D's conventions: its RGB-D frame set with its own intrinsics JSON
//! and JPEG colour, batched and listed in a manifest; and office1 written as Open3D
//! writes an unorganised PCD, read with `--single-view`.

use crate::shared_or_skip;
use place_cloud::cloud::{read_scan, ScanSource};
use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_place-cloud"))
        .args(args)
        .output()
        .expect("the place-cloud binary runs")
}

fn ok_json(args: &[&str]) -> Value {
    let o = run(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).expect("JSON on stdout")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Writes `cloud` as Open3D's `write_point_cloud` writes a PCD: `x y z rgb` floats,
/// binary, WIDTH = N, HEIGHT = 1, VIEWPOINT at the origin (NaNs were already dropped).
fn write_open3d_pcd(cloud: &place_cloud::cloud::PointCloud, path: &Path) {
    let n = cloud.len();
    let mut bytes = format!(
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\n\
         TYPE F F F F\nCOUNT 1 1 1 1\nWIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA binary\n"
    )
    .into_bytes();
    let colors = cloud.colors.as_ref().expect("office1 has colours");
    for (p, c) in cloud.points.iter().zip(colors) {
        for v in [p.x, p.y, p.z] {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        let packed = (c[0] as u32) << 16 | (c[1] as u32) << 8 | c[2] as u32;
        bytes.extend_from_slice(&f32::from_bits(packed).to_le_bytes());
    }
    std::fs::write(path, bytes).unwrap();
}

fn surfaces(v: &Value) -> Vec<(String, f64)> {
    v["surfaces"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| {
            (
                x["kind"].as_str().unwrap().to_string(),
                x["height"].as_f64().unwrap(),
            )
        })
        .collect()
}

#[test]
fn office1_through_open3d_with_single_view_keeps_its_surfaces() {
    let office1 = shared_or_skip!("pcl/office1.pcd");
    let cloud = read_scan(&ScanSource::File(office1.clone())).unwrap();
    assert!(cloud.is_organised());
    let dir = tempfile::tempdir().unwrap();
    let flat = dir.path().join("office1_open3d.pcd");
    write_open3d_pcd(&cloud, &flat);
    let back = read_scan(&ScanSource::File(flat.clone())).unwrap();
    assert!(!back.is_organised());
    assert_eq!(back.len(), cloud.len());

    let organised = ok_json(&["inspect", s(&office1), "--json"]);
    let single = ok_json(&["inspect", s(&flat), "--single-view", "0,0,0", "--json"]);
    let (a, b) = (surfaces(&organised), surfaces(&single));
    assert_eq!(a.len(), b.len(), "organised {a:?}\nsingle view {b:?}");
    for ((ka, ha), (kb, hb)) in a.iter().zip(&b) {
        assert_eq!(ka, kb, "organised {a:?}\nsingle view {b:?}");
        assert!((ha - hb).abs() <= 0.01, "heights {ha:.3} vs {hb:.3}");
    }
    let h = |v: &Value| v["floor"]["sensor_height"].as_f64().unwrap();
    assert!((h(&organised) - h(&single)).abs() <= 0.01);
    // Without the flag it is perceived as a fused scan, and the answer changes: the
    // flag is what makes the difference.
    let fused = ok_json(&["inspect", s(&flat), "--json"]);
    assert_ne!(surfaces(&fused), a, "a fused reading should differ");
}

#[test]
fn open3d_rgbd_frame_with_its_camera_json_and_jpeg_colour() {
    let depth = shared_or_skip!("open3d/rgbd/depth/00000.png");
    let color = shared_or_skip!("open3d/rgbd/color/00000.jpg");
    let camera = shared_or_skip!("open3d/camera_primesense.json");
    let v = ok_json(&[
        "inspect",
        s(&depth),
        "--intrinsics",
        s(&camera),
        "--color",
        s(&color),
        "--json",
    ]);
    // Open3D's create_from_rgbd_image at depth_scale 1000, depth_trunc 3.0 keeps
    // 267129 points of this frame (scripts/compare_open3d_rgbd.py).
    assert_eq!(v["scan"]["points"], 267129);
    assert_eq!(v["scan"]["image"], serde_json::json!([640, 480]));
    let cloud = read_scan(&ScanSource::Rgbd {
        depth: depth.clone(),
        intrinsics: camera.clone(),
        color: Some(color.clone()),
        depth_settings: Default::default(),
    })
    .unwrap();
    let colors = cloud.colors.unwrap();
    assert!(
        colors.iter().any(|c| c[0] != c[1] || c[1] != c[2]),
        "JPEG colour read"
    );
    // --units mm on a depth PNG leads to --depth-scale.
    let o = run(&[
        "inspect",
        s(&depth),
        "--intrinsics",
        s(&camera),
        "--units",
        "mm",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--depth-scale"));
    // Implausible intrinsics name the intrinsics file, not the PNG.
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad_cam.json");
    std::fs::write(
        &bad,
        r#"{"width": 640, "height": 480, "intrinsic_matrix": [1e-30, 0, 0, 0, 525, 0, 319.5, 239.5, 1]}"#,
    )
    .unwrap();
    let o = run(&["inspect", s(&depth), "--intrinsics", s(&bad)]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("bad_cam.json") && e.contains("focal"), "{e}");
    assert!(!e.contains("millimetres"), "{e}");
}

#[test]
fn batch_over_the_open3d_frame_set_and_a_manifest() {
    let set = shared_or_skip!("open3d/rgbd");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = run(&[
        "batch",
        s(&set),
        "--objects",
        "book,laptop",
        "--out",
        s(&out),
        "--no-pictures",
    ]);
    let so = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{so}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(so.contains("5 done"), "{so}");
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["done"], 5);
    let a: Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("depth/00000_png/arrangement.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(a["scan"]["format"], "rgbd");
    assert_eq!(a["scan"]["points"], 267129);

    // The same frames through a manifest with per-line flags: frame 0 keeps only
    // depths under 2 m and places its own objects.
    let manifest = dir.path().join("frames.txt");
    let d = set.join("depth");
    let c = set.join("color");
    let cam = set.parent().unwrap().join("camera_primesense.json");
    std::fs::write(
        &manifest,
        format!(
            "# frame 0 with its own flags\n\"{}\" --intrinsics \"{}\" --color \"{}\" --depth-trunc 2 --objects book\n\
             {} {}\n",
            s(&d.join("00000.png")),
            s(&cam),
            s(&c.join("00000.jpg")),
            s(&d.join("00001.png")),
            s(&c.join("00001.jpg")),
        ),
    )
    .unwrap();
    let out2 = dir.path().join("out2");
    let o = run(&[
        "batch",
        s(&manifest),
        "--objects",
        "laptop",
        "--intrinsics",
        s(&cam),
        "--out",
        s(&out2),
        "--no-pictures",
    ]);
    let so = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{so}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(so.contains("2 done"), "{so}");
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out2.join("summary.json")).unwrap()).unwrap();
    let outs = summary["outcomes"].as_array().unwrap();
    let report = |k: usize| -> Value {
        let dir = outs[k]["out"].as_str().unwrap();
        serde_json::from_str(
            &std::fs::read_to_string(Path::new(dir).join("arrangement.json")).unwrap(),
        )
        .unwrap()
    };
    let (r0, r1) = (report(0), report(1));
    let cats = |r: &Value| -> Vec<String> {
        r["objects"]
            .as_array()
            .unwrap()
            .iter()
            .map(|o| o["category"].as_str().unwrap().to_string())
            .collect()
    };
    assert_eq!(cats(&r0), ["book"]);
    assert_eq!(cats(&r1), ["laptop"]);
    assert!(
        r0["scan"]["points"].as_u64().unwrap() < 267129,
        "depth-trunc 2 drops points"
    );
    // A bad line names the manifest and the line.
    std::fs::write(&manifest, "# ok\nscan.ply --voxel x\n").unwrap();
    let o = run(&[
        "batch",
        s(&manifest),
        "--objects",
        "book",
        "--out",
        s(&out2),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("frames.txt") && e.contains("line 2"), "{e}");
}

#[test]
fn rate_export_takes_a_manifest_of_rgbd_frames() {
    let depth = shared_or_skip!("open3d/rgbd/depth/00000.png");
    let color = shared_or_skip!("open3d/rgbd/color/00000.jpg");
    let camera = shared_or_skip!("open3d/camera_primesense.json");
    let dir = tempfile::tempdir().unwrap();
    let manifest = dir.path().join("m.txt");
    std::fs::write(
        &manifest,
        format!(
            "# one frame\n\"{}\" --intrinsics \"{}\" --color \"{}\"\n",
            s(&depth),
            s(&camera),
            s(&color)
        ),
    )
    .unwrap();
    let sheets = dir.path().join("sheets");
    let args = |m: &Path, out: &Path| {
        run(&[
            "rate",
            "export",
            "--manifest",
            s(m),
            "--methods",
            "dp",
            "--objects",
            "book",
            "--out",
            s(out),
        ])
    };
    let o = args(&manifest, &sheets);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let key: Value =
        serde_json::from_str(&std::fs::read_to_string(sheets.join("key.json")).unwrap()).unwrap();
    let listed = key["sheets"].as_array().unwrap();
    assert_eq!(listed.len(), 1);
    assert_eq!(listed[0]["sheet"], "00000");
    assert!(sheets.join("00000.html").is_file());
    assert_eq!(listed[0]["objects"].as_array().unwrap().len(), 1);
    // A line's own --objects is that sheet's list (the paper's protocol), over --objects.
    std::fs::write(
        &manifest,
        format!(
            "\"{}\" --intrinsics \"{}\" --color \"{}\" --objects remote,cushion:2\n",
            s(&depth),
            s(&camera),
            s(&color)
        ),
    )
    .unwrap();
    let sheets2 = dir.path().join("sheets2");
    let o = args(&manifest, &sheets2);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let key: Value =
        serde_json::from_str(&std::fs::read_to_string(sheets2.join("key.json")).unwrap()).unwrap();
    let objects: Vec<String> = key["sheets"][0]["objects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| format!("{} {}", o["category"].as_str().unwrap(), o["instance"]))
        .collect();
    assert_eq!(objects, ["remote 0", "cushion 0", "cushion 1"]);
    let html = std::fs::read_to_string(sheets2.join("00000.html")).unwrap();
    assert!(
        html.contains("cushion 2") && !html.contains(">book<"),
        "the sheet lists its own objects"
    );
}
