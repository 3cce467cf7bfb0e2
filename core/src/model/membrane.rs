//! A rectangular membrane panel (a flexible barrier of SPEC §6: fabric, rubber or steel sheet
//! nets), clamped along chosen edges, and what to read from it: the load it passes to its
//! frame and its deflection.
//!
//! The panel spans `width` along `axes.x` and `height` along `axes.y` from `origin` with
//! `nodes_x × nodes_y` nodes on a regular grid; each cell is cut into two triangles along
//! alternating diagonals (so the mesh has no preferred shear direction). Node masses are
//! lumped from the areal density: a third of each triangle's mass to each of its vertices.
//! Membrane nodes are no contact spheres: spheres touch the triangles.

use super::Axes;
use crate::error::{Error, Result};
use crate::membrane::TriangleSpec;
use crate::node::{Motion, Node};
use crate::real::{Real, Vec3};
use crate::world::World;

/// Which edges of a panel are clamped (their nodes fixed).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Edges {
    /// The edge along `axes.x` at the origin (`j = 0`: the bottom).
    pub bottom: bool,
    /// The opposite edge (`j = nodes_y − 1`).
    pub top: bool,
    /// The edge along `axes.y` at the origin (`i = 0`).
    pub left: bool,
    /// The opposite edge (`i = nodes_x − 1`).
    pub right: bool,
}

impl Edges {
    /// Clamped at the lateral edges and the bottom (the flume's barriers).
    pub const SIDES_AND_BOTTOM: Edges = Edges {
        bottom: true,
        top: false,
        left: true,
        right: true,
    };
    /// Clamped all round.
    pub const ALL: Edges = Edges {
        bottom: true,
        top: true,
        left: true,
        right: true,
    };
}

/// A rectangular panel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PanelParams {
    /// Extent along `axes.x`, m.
    pub width: Real,
    /// Extent along `axes.y`, m.
    pub height: Real,
    /// Nodes along `axes.x` (≥ 2).
    pub nodes_x: u32,
    /// Nodes along `axes.y` (≥ 2).
    pub nodes_y: u32,
    /// The membrane (E, ν, thickness, areal density, damping ratio, contact material).
    pub spec: TriangleSpec,
    /// Clamped edges.
    pub clamp: Edges,
}

/// What a panel needs of a world's stores.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PanelCapacity {
    /// Nodes.
    pub nodes: usize,
    /// Triangles (of the membrane storage, `MembraneStorage::new`).
    pub triangles: usize,
    /// Contact shapes (one per triangle).
    pub shapes: usize,
}

impl PanelParams {
    /// What the panel needs.
    pub fn capacity(&self) -> PanelCapacity {
        let (nx, ny) = (self.nodes_x as usize, self.nodes_y as usize);
        let t = 2 * nx.saturating_sub(1) * ny.saturating_sub(1);
        PanelCapacity {
            nodes: nx * ny,
            triangles: t,
            shapes: t,
        }
    }
}

/// Where a panel is in its world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PanelIndex {
    /// First node; node `(i, j)` is `first_node + j·nodes_x + i`.
    pub first_node: u32,
    /// First triangle; there are `2·(nodes_x − 1)·(nodes_y − 1)`.
    pub first_triangle: u32,
    /// Nodes along `axes.x`.
    pub nodes_x: u32,
    /// Nodes along `axes.y`.
    pub nodes_y: u32,
    /// Clamped edges.
    pub clamp: Edges,
    /// The panel's origin.
    pub origin: Vec3,
    /// Its axes (`z` the reference plane's normal).
    pub axes: Axes,
}

impl PanelIndex {
    /// Node `(i, j)`.
    pub fn node(&self, i: u32, j: u32) -> u32 {
        self.first_node + j * self.nodes_x + i
    }
    /// Node count.
    pub fn node_count(&self) -> u32 {
        self.nodes_x * self.nodes_y
    }
    /// Triangle count.
    pub fn triangle_count(&self) -> u32 {
        2 * (self.nodes_x - 1) * (self.nodes_y - 1)
    }
    /// True if node `(i, j)` is on a clamped edge.
    pub fn is_clamped(&self, i: u32, j: u32) -> bool {
        let c = &self.clamp;
        (c.bottom && j == 0)
            || (c.top && j + 1 == self.nodes_y)
            || (c.left && i == 0)
            || (c.right && i + 1 == self.nodes_x)
    }
    /// The clamped nodes, in index order.
    pub fn clamped_nodes(&self) -> impl Iterator<Item = u32> + '_ {
        (0..self.nodes_y).flat_map(move |j| {
            (0..self.nodes_x)
                .filter(move |&i| self.is_clamped(i, j))
                .map(move |i| self.node(i, j))
        })
    }
    /// The load the panel passes to its frame at the last step: the sum of the forces on its
    /// clamped nodes (membrane elements and contacts), N. The frame's reaction is its negative;
    /// a load cell between the clamps and the frame reads it.
    pub fn support_load(&self, world: &World<'_>) -> Vec3 {
        self.clamped_nodes()
            .map(|n| world.node(n as usize).force)
            .fold(Vec3::ZERO, |a, f| a + f)
    }
    /// Out-of-plane deflection of node `(i, j)` from the reference plane, along `axes.z`, m.
    pub fn deflection(&self, world: &World<'_>, i: u32, j: u32) -> Real {
        (world.position(self.node(i, j) as usize) - self.origin).dot(self.axes.z)
    }
    /// The largest out-of-plane deflection of the panel (signed: the deflection of largest
    /// magnitude), and the node `(i, j)` where it is.
    pub fn max_deflection(&self, world: &World<'_>) -> (Real, (u32, u32)) {
        let mut best: (Real, (u32, u32)) = (0.0, (0, 0));
        for j in 0..self.nodes_y {
            for i in 0..self.nodes_x {
                let d = self.deflection(world, i, j);
                if d.abs() > best.0.abs() {
                    best = (d, (i, j));
                }
            }
        }
        best
    }
}

/// Adds a panel at `origin` spanned by `axes.x`, `axes.y` (unit, orthogonal; `axes.z` their
/// cross product, the normal the deflection is read along), tagging its nodes `tag`. The world needs membrane
/// memory ([`World::attach_membranes`]) for [`PanelParams::capacity`]'s triangles.
pub fn add_panel(
    world: &mut World<'_>,
    origin: Vec3,
    axes: &Axes,
    p: &PanelParams,
    tag: u32,
) -> Result<PanelIndex> {
    let bad = |name, value, constraint| {
        Err(Error::InvalidParameter {
            name,
            value,
            constraint,
        })
    };
    if p.nodes_x < 2 {
        return bad("panel.nodes_x", p.nodes_x as Real, "must be at least 2");
    }
    if p.nodes_y < 2 {
        return bad("panel.nodes_y", p.nodes_y as Real, "must be at least 2");
    }
    if !(p.width > 0.0) {
        return bad("panel.width", p.width, "must be > 0");
    }
    if !(p.height > 0.0) {
        return bad("panel.height", p.height, "must be > 0");
    }
    let unit = |v: Vec3| (v.length_squared() - 1.0).abs() < 1e-6;
    if !unit(axes.x)
        || !unit(axes.y)
        || axes.x.dot(axes.y).abs() > 1e-6
        || !unit(axes.z)
        || (axes.x.cross(axes.y).dot(axes.z) - 1.0).abs() > 1e-6
    {
        return Err(Error::InvalidParameter {
            name: "axes",
            value: axes.x.dot(axes.y),
            constraint: "must be orthonormal with z = x × y (the value is x · y)",
        });
    }
    let (nx, ny) = (p.nodes_x, p.nodes_y);
    let (dx, dy) = (p.width / (nx - 1) as Real, p.height / (ny - 1) as Real);
    let cell_mass = p.spec.areal_density * dx * dy;
    let mut index = PanelIndex {
        first_node: world.node_count() as u32,
        first_triangle: world.triangles().len() as u32,
        nodes_x: nx,
        nodes_y: ny,
        clamp: p.clamp,
        origin,
        axes: *axes,
    };
    for j in 0..ny {
        for i in 0..nx {
            // Each cell's two triangles give a third of their mass to each vertex: a corner
            // of a cell takes a sixth of it through one triangle or a third through two.
            let cells = [
                (i > 0, j > 0),
                (i + 1 < nx, j > 0),
                (i > 0, j + 1 < ny),
                (i + 1 < nx, j + 1 < ny),
            ];
            let mut mass = 0.0;
            for (c, &(inx, iny)) in cells.iter().enumerate() {
                if inx && iny {
                    let (ci, cj) = (i - c.is_multiple_of(2) as u32, j - (c < 2) as u32);
                    mass += cell_mass / 6.0 * corner_triangles(ci, cj, c) as Real;
                }
            }
            let pos = origin + axes.x * (dx * i as Real) + axes.y * (dy * j as Real);
            let inertia = mass * (dx * dx + dy * dy) / 12.0;
            let mut n = Node::new(pos, 0.0, mass, inertia)
                .with_material(p.spec.material)
                .with_tag(tag);
            if index.is_clamped(i, j) {
                n = n.with_motion(Motion::Fixed);
            }
            world.add_node(n)?;
        }
    }
    index.first_triangle = world.triangles().len() as u32;
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let (a, b, c, d) = (
                index.node(i, j),
                index.node(i + 1, j),
                index.node(i, j + 1),
                index.node(i + 1, j + 1),
            );
            if (i + j).is_multiple_of(2) {
                world.add_triangle([a, b, d], p.spec)?;
                world.add_triangle([a, d, c], p.spec)?;
            } else {
                world.add_triangle([a, b, c], p.spec)?;
                world.add_triangle([b, d, c], p.spec)?;
            }
        }
    }
    Ok(index)
}

/// How many of the two triangles of cell `(ci, cj)` touch its corner `c` (0: the cell is
/// up-right of the node, 1: up-left, 2: down-right, 3: down-left; i.e. the node is the cell's
/// corner 3 − c in the order a, b, c, d of [`add_panel`]).
fn corner_triangles(ci: u32, cj: u32, c: usize) -> u32 {
    // Corner of the cell the node is: a (0,0), b (1,0), c (0,1), d (1,1).
    let corner = 3 - c;
    let diagonal_ad = (ci + cj).is_multiple_of(2);
    match (diagonal_ad, corner) {
        (true, 0) | (true, 3) => 2,
        (false, 1) | (false, 2) => 2,
        _ => 1,
    }
}
