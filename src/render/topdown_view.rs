//! Where a top-down map lies in a picture: world (x, y) metres to pixels, shared by
//! every top-down picture, and their background and floor colours.

use super::canvas::Rgba;
use super::raster::Pt;

/// The picture's background colour.
pub const BACKGROUND: Rgba = Rgba::rgb(250, 249, 246);
/// The room floor's colour (under points, furniture and placements).
pub const FLOOR: Rgba = Rgba::rgb(238, 235, 228);

/// Where the map lies in the picture: world (x, y) metres -> pixel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TopdownView {
    /// Pixels per metre.
    pub px_per_m: f32,
    /// Pixel of the world point (`world_min[0]`, `world_max[1]`), the map's top-left.
    pub origin: Pt,
    /// Smallest world (x, y) shown, metres.
    pub world_min: [f32; 2],
    /// Largest world (x, y) shown, metres.
    pub world_max: [f32; 2],
}

impl TopdownView {
    /// The pixel position of world point `(x, y)`.
    pub fn to_pixel(&self, x: f32, y: f32) -> Pt {
        [
            self.origin[0] + (x - self.world_min[0]) * self.px_per_m,
            self.origin[1] + (self.world_max[1] - y) * self.px_per_m,
        ]
    }

    /// The world footprint of a box (bottom centre `c`, yaw, width `w` along local x,
    /// depth `d` along local y) as four pixel corners, counter-clockwise in the world.
    pub fn footprint(&self, c: [f32; 2], yaw: f32, w: f32, d: f32) -> [Pt; 4] {
        let (s, co) = yaw.sin_cos();
        let corner =
            |lx: f32, ly: f32| self.to_pixel(c[0] + co * lx - s * ly, c[1] + s * lx + co * ly);
        let (hw, hd) = (w * 0.5, d * 0.5);
        [
            corner(-hw, -hd),
            corner(hw, -hd),
            corner(hw, hd),
            corner(-hw, hd),
        ]
    }
}
