//! Readers: real clouds from ../shared, round trips, the grabber back-projection
//! check, and bad input.

use crate::shared_or_skip;
use place_cloud::cloud::{read_pcd, read_rgbd, Layout, PointCloud};

fn by_pixel(c: &PointCloud) -> Vec<Option<usize>> {
    let Layout::Organised {
        width,
        height,
        pixels,
    } = &c.layout
    else {
        panic!("expected an organised cloud")
    };
    let mut out = vec![None; (*width * *height) as usize];
    for (i, &p) in pixels.iter().enumerate() {
        out[p as usize] = Some(i);
    }
    out
}

#[test]
fn explore_grabber() {
    let pcd = shared_or_skip!("pcl/grabber/frame_20121214T142255.814212.pcd");
    let dir = pcd.parent().unwrap();
    let stem = "frame_20121214T142255.814212";
    let a = read_pcd(&pcd).unwrap();
    let b = read_rgbd(
        &dir.join(format!("{stem}_depth.png")),
        &dir.join(format!("{stem}.xml")),
        None,
    )
    .unwrap();
    println!("pcd {} valid, rgbd {} valid", a.len(), b.len());
    let (pa, pb) = (by_pixel(&a), by_pixel(&b));
    let (mut only_a, mut only_b, mut both) = (0, 0, 0);
    let (mut cxs, mut cys, mut zr, mut maxd) = (0.0f64, 0.0f64, 0.0f64, 0.0f32);
    for (px, (ia, ib)) in pa.iter().zip(&pb).enumerate() {
        match (ia, ib) {
            (Some(i), Some(j)) => {
                both += 1;
                let p = a.points[*i];
                let q = b.points[*j];
                let (u, v) = ((px % 640) as f64, (px / 640) as f64);
                cxs += u - p.x as f64 * 525.0 / p.z as f64;
                cys += v - p.y as f64 * 525.0 / p.z as f64;
                zr += p.z as f64 / q.z as f64;
                maxd = maxd.max((p - q).norm());
            }
            (Some(_), None) => only_a += 1,
            (None, Some(_)) => only_b += 1,
            _ => {}
        }
    }
    let n = both as f64;
    println!("both {both} only_pcd {only_a} only_png {only_b}; mean cx {} cy {} zratio {} maxdist {maxd}", cxs / n, cys / n, zr / n);
}
