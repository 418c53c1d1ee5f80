//! The world in the side view: a height profile made of horizontal planes joined by
//! vertical faces. The solid is everything below the profile.

use crate::SnakeError;

/// Points closer than this to the surface count as on it, not inside.
pub const SURFACE_TOL: f64 = 1e-6;

/// A piecewise-constant height profile: `heights[0]` for `x < edges[0]`,
/// `heights[k]` for `edges[k-1] <= x < edges[k]`, the last height beyond the last edge.
#[derive(Debug, Clone, PartialEq)]
pub struct World {
    edges: Vec<f64>,
    heights: Vec<f64>,
}

/// One edge of the profile, as the climb sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    /// x of the vertical face, m.
    pub x: f64,
    /// Height before the face, m.
    pub z_before: f64,
    /// Height after the face, m.
    pub z_after: f64,
}

impl World {
    /// A profile from its edges (strictly increasing) and heights (one more than edges).
    pub fn new(edges: Vec<f64>, heights: Vec<f64>) -> Result<World, SnakeError> {
        if heights.len() != edges.len() + 1 {
            return Err(SnakeError::InvalidWorld("need exactly one more height than edges".into()));
        }
        if edges.iter().chain(heights.iter()).any(|v| !v.is_finite()) {
            return Err(SnakeError::InvalidWorld("edges and heights must be finite".into()));
        }
        if edges.windows(2).any(|w| w[1] <= w[0]) {
            return Err(SnakeError::InvalidWorld("edges must increase strictly".into()));
        }
        Ok(World { edges, heights })
    }

    /// Flat ground at height `z`, no edge.
    pub fn flat(z: f64) -> World {
        World { edges: Vec::new(), heights: vec![if z.is_finite() { z } else { 0.0 }] }
    }

    /// Flat ground at z = 0 and one step of height `h` whose face is at `x_s`.
    pub fn single_step(x_s: f64, h: f64) -> Result<World, SnakeError> {
        if !(h > 0.0) {
            return Err(SnakeError::InvalidWorld(format!("step height must be positive, got {h}")));
        }
        World::new(vec![x_s], vec![0.0, h])
    }

    /// `count` steps of height `h`, the first face at `x_s`, treads `tread` long.
    pub fn staircase(x_s: f64, h: f64, tread: f64, count: usize) -> Result<World, SnakeError> {
        if count == 0 || !(h > 0.0) || !(tread > 0.0) {
            return Err(SnakeError::InvalidWorld("staircase needs count ≥ 1, h > 0, tread > 0".into()));
        }
        let edges = (0..count).map(|k| x_s + k as f64 * tread).collect();
        let heights = (0..=count).map(|k| k as f64 * h).collect();
        World::new(edges, heights)
    }

    /// A step down of depth `d` (> 0) at `x_s`: ground at 0, then at `-d`.
    pub fn step_down(x_s: f64, d: f64) -> Result<World, SnakeError> {
        if !(d > 0.0) {
            return Err(SnakeError::InvalidWorld(format!("step depth must be positive, got {d}")));
        }
        World::new(vec![x_s], vec![0.0, -d])
    }

    /// The edges in order.
    pub fn edges(&self) -> impl Iterator<Item = Edge> + '_ {
        self.edges.iter().enumerate().map(|(k, &x)| Edge {
            x,
            z_before: self.heights[k],
            z_after: self.heights[k + 1],
        })
    }

    /// Number of edges.
    pub fn edge_count(&self) -> usize {
        self.edges.len()
    }

    /// Edge `k`, if any.
    pub fn edge(&self, k: usize) -> Option<Edge> {
        self.edges().nth(k)
    }

    /// Surface height at `x` (at a face, the height after it).
    pub fn height(&self, x: f64) -> f64 {
        let k = self.edges.partition_point(|&e| e <= x);
        self.heights[k]
    }

    /// Highest surface over `[x0, x1]`.
    pub fn max_height(&self, x0: f64, x1: f64) -> f64 {
        let (a, b) = if x0 <= x1 { (x0, x1) } else { (x1, x0) };
        let k0 = self.edges.partition_point(|&e| e <= a);
        let k1 = self.edges.partition_point(|&e| e <= b);
        self.heights[k0..=k1].iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }

    /// How deep `(x, z)` lies inside the solid (0 if outside or on the surface).
    ///
    /// Depth is the distance to the nearest surface point, so a point just past a face
    /// counts by its distance to that face, not by the plane height.
    pub fn penetration(&self, x: f64, z: f64) -> f64 {
        let top = self.height(x);
        if z >= top - SURFACE_TOL {
            return 0.0;
        }
        let mut d = top - z;
        // Distance to faces whose higher side contains the point.
        let k = self.edges.partition_point(|&e| e <= x);
        if k > 0 {
            let e = self.edges[k - 1];
            if self.heights[k - 1] <= z {
                d = d.min(x - e);
            }
        }
        if k < self.edges.len() {
            let e = self.edges[k];
            if self.heights[k + 1] <= z {
                d = d.min(e - x);
            }
        }
        if d <= SURFACE_TOL {
            0.0
        } else {
            d
        }
    }

    /// Nearest hit of the ray from `(x0, z0)` along angle `a` (rad, from +x towards +z)
    /// within `max_range`; `None` if it hits nothing.
    pub fn raycast(&self, x0: f64, z0: f64, a: f64, max_range: f64) -> Option<f64> {
        let (dx, dz) = (a.cos(), a.sin());
        let mut best = f64::INFINITY;
        // Horizontal pieces: plane k spans [edges[k-1], edges[k]).
        if dz.abs() > 1e-12 {
            for (k, &h) in self.heights.iter().enumerate() {
                let t = (h - z0) / dz;
                if t > 0.0 && t < best {
                    let x = x0 + t * dx;
                    let lo = if k == 0 { f64::NEG_INFINITY } else { self.edges[k - 1] };
                    let hi = if k == self.edges.len() { f64::INFINITY } else { self.edges[k] };
                    if x >= lo && x <= hi {
                        best = t;
                    }
                }
            }
        }
        // Vertical faces.
        if dx.abs() > 1e-12 {
            for (k, &e) in self.edges.iter().enumerate() {
                let t = (e - x0) / dx;
                if t > 0.0 && t < best {
                    let z = z0 + t * dz;
                    let (a0, a1) = (self.heights[k], self.heights[k + 1]);
                    if z >= a0.min(a1) && z <= a0.max(a1) {
                        best = t;
                    }
                }
            }
        }
        (best <= max_range).then_some(best)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heights_and_penetration() {
        let w = World::single_step(1.0, 0.1).unwrap();
        assert_eq!(w.height(0.5), 0.0);
        assert_eq!(w.height(1.0), 0.1);
        assert_eq!(w.penetration(0.9, 0.05), 0.0);
        assert!((w.penetration(1.02, 0.05) - 0.02).abs() < 1e-12);
        assert!((w.penetration(1.5, 0.08) - 0.02).abs() < 1e-12);
        assert_eq!(w.penetration(1.5, 0.1), 0.0);
        assert_eq!(w.max_height(0.0, 0.99), 0.0);
        assert_eq!(w.max_height(0.0, 1.0), 0.1);
    }

    #[test]
    fn raycast_hits_face_and_planes() {
        let w = World::single_step(1.0, 0.1).unwrap();
        let t = w.raycast(0.0, 0.05, 0.0, 4.0).unwrap();
        assert!((t - 1.0).abs() < 1e-12);
        let t = w.raycast(0.0, 0.2, -core::f64::consts::FRAC_PI_2, 4.0).unwrap();
        assert!((t - 0.2).abs() < 1e-12);
        let t = w.raycast(1.5, 0.2, -core::f64::consts::FRAC_PI_2, 4.0).unwrap();
        assert!((t - 0.1).abs() < 1e-12);
        assert!(w.raycast(0.0, 0.2, 0.5, 4.0).is_none());
    }

    #[test]
    fn bad_worlds_are_refused() {
        assert!(World::new(vec![1.0, 0.5], vec![0.0, 0.1, 0.2]).is_err());
        assert!(World::new(vec![1.0], vec![0.0]).is_err());
        assert!(World::single_step(1.0, -0.1).is_err());
        assert!(World::new(vec![f64::NAN], vec![0.0, 0.1]).is_err());
    }
}
