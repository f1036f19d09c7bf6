//! A small BVH (Biovision hierarchy) motion-capture reader with forward kinematics,
//! to check the skeleton proportions against real mocap (SPEC 3.7, `../shared/data/
//! mocap`). Rotations are in degrees, applied in the order the channels list them
//! (`Zrotation Yrotation Xrotation` means R = Rz * Ry * Rx applied to child offsets).

use crate::{Error, Result};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use std::path::Path;

/// One channel of a joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    /// Translation along x, y or z (0, 1, 2).
    Position(usize),
    /// Rotation about x, y or z (0, 1, 2), degrees.
    Rotation(usize),
}

/// One joint of the hierarchy.
#[derive(Debug, Clone, PartialEq)]
pub struct BvhJoint {
    /// Its name.
    pub name: String,
    /// Parent index (`None` for the root).
    pub parent: Option<usize>,
    /// Offset from the parent in the parent's frame, file units.
    pub offset: Vector3<f64>,
    /// Its channels, in file order.
    pub channels: Vec<Channel>,
    /// The end site offset, for leaf joints.
    pub end_site: Option<Vector3<f64>>,
}

/// A parsed BVH file.
#[derive(Debug, Clone, PartialEq)]
pub struct Bvh {
    /// Joints, parents before children.
    pub joints: Vec<BvhJoint>,
    /// Channel values per frame (all joints' channels in hierarchy order).
    pub frames: Vec<Vec<f64>>,
    /// Seconds per frame.
    pub frame_time: f64,
}

/// World positions of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct BvhPose {
    /// Joint origins, indexed like [`Bvh::joints`].
    pub joints: Vec<Point3<f64>>,
    /// End site positions (`None` where a joint has no end site).
    pub end_sites: Vec<Option<Point3<f64>>>,
}

/// Reads a BVH file.
pub fn read_bvh(path: &Path) -> Result<Bvh> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_bvh(&text).map_err(|m| Error::format(path, m))
}

fn num(tok: Option<&str>, what: &str) -> std::result::Result<f64, String> {
    let t = tok.ok_or_else(|| format!("file ends inside {what}"))?;
    t.parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| format!("{what}: `{t}` is not a number"))
}

/// Parses BVH text.
pub fn parse_bvh(text: &str) -> std::result::Result<Bvh, String> {
    let mut it = text.split_whitespace().peekable();
    if it.next() != Some("HIERARCHY") {
        return Err("does not start with HIERARCHY".into());
    }
    let mut joints: Vec<BvhJoint> = Vec::new();
    // Stack of open blocks: Some(joint index) or None for an End Site.
    let mut stack: Vec<Option<usize>> = Vec::new();
    loop {
        let tok = it.next().ok_or("file ends inside HIERARCHY")?;
        match tok {
            "ROOT" | "JOINT" => {
                if tok == "ROOT" && !stack.is_empty() {
                    return Err("ROOT inside a joint".into());
                }
                if tok == "JOINT" && stack.last().copied().flatten().is_none() {
                    return Err("JOINT outside a joint".into());
                }
                let name = it.next().ok_or("joint without a name")?.to_string();
                if it.next() != Some("{") {
                    return Err(format!("joint {name}: expected {{"));
                }
                let parent = stack.last().copied().flatten();
                joints.push(BvhJoint {
                    name,
                    parent,
                    offset: Vector3::zeros(),
                    channels: Vec::new(),
                    end_site: None,
                });
                stack.push(Some(joints.len() - 1));
                if joints.len() > 10_000 {
                    return Err("more than 10000 joints".into());
                }
            }
            "End" => {
                if it.next() != Some("Site") || it.next() != Some("{") {
                    return Err("expected `End Site {`".into());
                }
                if stack.last().copied().flatten().is_none() {
                    return Err("End Site outside a joint".into());
                }
                stack.push(None);
            }
            "OFFSET" => {
                let v = Vector3::new(
                    num(it.next(), "OFFSET")?,
                    num(it.next(), "OFFSET")?,
                    num(it.next(), "OFFSET")?,
                );
                match stack.last() {
                    Some(Some(j)) => joints[*j].offset = v,
                    Some(None) => {
                        let j = stack[stack.len() - 2].ok_or("nested End Site")?;
                        joints[j].end_site = Some(v);
                    }
                    None => return Err("OFFSET outside a joint".into()),
                }
            }
            "CHANNELS" => {
                let j = stack
                    .last()
                    .copied()
                    .flatten()
                    .ok_or("CHANNELS outside a joint")?;
                let n = num(it.next(), "CHANNELS")?;
                if !(0.0..=6.0).contains(&n) || n.fract() != 0.0 {
                    return Err(format!("CHANNELS {n}: expected 0-6"));
                }
                for _ in 0..n as usize {
                    let c = it.next().ok_or("file ends inside CHANNELS")?;
                    let axis = match c.chars().next() {
                        Some('X') | Some('x') => 0,
                        Some('Y') | Some('y') => 1,
                        Some('Z') | Some('z') => 2,
                        _ => return Err(format!("unknown channel {c}")),
                    };
                    let ch = if c.ends_with("position") {
                        Channel::Position(axis)
                    } else if c.ends_with("rotation") {
                        Channel::Rotation(axis)
                    } else {
                        return Err(format!("unknown channel {c}"));
                    };
                    joints[j].channels.push(ch);
                }
            }
            "}" => {
                stack.pop().ok_or("unbalanced }")?;
            }
            "MOTION" => {
                if !stack.is_empty() {
                    return Err("MOTION inside a joint".into());
                }
                break;
            }
            other => return Err(format!("unexpected `{other}` in HIERARCHY")),
        }
    }
    if joints.is_empty() {
        return Err("no joints".into());
    }
    if it.next() != Some("Frames:") {
        return Err("expected `Frames:`".into());
    }
    let n = num(it.next(), "Frames")?;
    if n < 0.0 || n.fract() != 0.0 || n > 1e7 {
        return Err(format!("Frames: {n} is not a frame count"));
    }
    if it.next() != Some("Frame") || it.next() != Some("Time:") {
        return Err("expected `Frame Time:`".into());
    }
    let frame_time = num(it.next(), "Frame Time")?;
    let per_frame: usize = joints.iter().map(|j| j.channels.len()).sum();
    let mut frames = Vec::with_capacity((n as usize).min(100_000));
    for f in 0..n as usize {
        let mut row = Vec::with_capacity(per_frame);
        for _ in 0..per_frame {
            row.push(num(it.next(), &format!("frame {f}"))?);
        }
        frames.push(row);
    }
    Ok(Bvh {
        joints,
        frames,
        frame_time,
    })
}

impl Bvh {
    /// Index of the joint called `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Forward kinematics of `frame` (`None` past the last frame); with `frame`
    /// `None`, the rest pose (every channel 0).
    pub fn pose(&self, frame: Option<usize>) -> Option<BvhPose> {
        let zeros;
        let values: &[f64] = match frame {
            Some(f) => self.frames.get(f)?,
            None => {
                zeros = vec![0.0; self.joints.iter().map(|j| j.channels.len()).sum()];
                &zeros
            }
        };
        let mut world: Vec<Isometry3<f64>> = Vec::with_capacity(self.joints.len());
        let mut k = 0;
        for j in &self.joints {
            let mut t = j.offset;
            let mut r = UnitQuaternion::identity();
            for ch in &j.channels {
                let v = values[k];
                k += 1;
                match *ch {
                    Channel::Position(a) => t[a] += v,
                    Channel::Rotation(a) => {
                        r *= UnitQuaternion::from_axis_angle(&Vector3::ith_axis(a), v.to_radians())
                    }
                }
            }
            let local = Isometry3::from_parts(Translation3::from(t), r);
            world.push(match j.parent {
                Some(p) => world[p] * local,
                None => local,
            });
        }
        Some(BvhPose {
            joints: world.iter().map(|w| w * Point3::origin()).collect(),
            end_sites: self
                .joints
                .iter()
                .zip(&world)
                .map(|(j, w)| j.end_site.map(|e| w * Point3::from(e)))
                .collect(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO: &str = "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n JOINT Knee\n {\n  OFFSET 0 -1 0\n  CHANNELS 3 Zrotation Yrotation Xrotation\n  End Site\n  {\n   OFFSET 0 -1 0\n  }\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n0 2 0 0 0 0 0 0 0\n1 2 0 90 0 0 0 0 -90\n";

    #[test]
    fn forward_kinematics_follows_channel_order() {
        let b = parse_bvh(TWO).unwrap();
        assert_eq!(b.joints.len(), 2);
        let p0 = b.pose(Some(0)).unwrap();
        assert!((p0.joints[1] - Point3::new(0.0, 1.0, 0.0)).norm() < 1e-9);
        assert!((p0.end_sites[1].unwrap() - Point3::new(0.0, 0.0, 0.0)).norm() < 1e-9);
        // Root rotated 90 degrees about z: -y offsets point to +x.
        let p1 = b.pose(Some(1)).unwrap();
        assert!((p1.joints[1] - Point3::new(2.0, 2.0, 0.0)).norm() < 1e-9);
        // Knee: -90 about x turns its -y end offset to +z (in the root's frame), then
        // the root's z turn keeps z.
        assert!((p1.end_sites[1].unwrap() - Point3::new(2.0, 2.0, 1.0)).norm() < 1e-9);
        assert!(b.pose(Some(2)).is_none());
    }

    #[test]
    fn bad_files_are_errors() {
        for bad in [
            "",
            "HIERARCHY",
            "HIERARCHY ROOT a { OFFSET 0 0 }",
            "HIERARCHY ROOT a { OFFSET 0 0 0 CHANNELS 9 } MOTION",
            "HIERARCHY ROOT a { OFFSET 0 0 0 CHANNELS 1 Xposition } MOTION Frames: 2 Frame Time: 0.1 1",
            "HIERARCHY JOINT a { } MOTION",
            "HIERARCHY ROOT a { OFFSET 0 0 0 CHANNELS 1 Wrotation } MOTION",
        ] {
            assert!(parse_bvh(bad).is_err(), "{bad}");
        }
    }
}
