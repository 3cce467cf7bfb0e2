//! The double-twisted (DT) hexagonal wire mesh panel of SPEC §6 (issue 20), with its selvedge.
//!
//! Geometry (local coordinates `u` along the pattern, the twists' direction, and `v` across):
//! twisted segments of length `b` stand in columns `v = k·D/2`, one every period
//! `P = H + b` along each column, odd columns shifted by `P/2`; the top of each twist sends
//! one single wire up-left and one up-right to the bottoms of the twists of the next columns,
//! and its bottom one down-left and one down-right, so that each opening is a hexagon of width
//! `D` (between its twisted sides) and height `H` (tip to tip). SPEC gives no mesh; the default
//! is an 8 × 10 rockfall mesh (D = 80 mm, H = 100 mm) of 2.7 mm wire (an assumption). The
//! twist length, the wire's apparent modulus and its bending scale are calibrated on the
//! in-plane rigs' K1, K2 and K_shear ([`super::mesh_rigs`]; docs/wire-mesh.md has the
//! procedure and the values).
//!
//! Elements: every single wire between twists is one [`MeshWireParams`] element (two nodes per
//! wire piece, as the paper's PFC3D wires); a double-twisted segment is one element with twice
//! the single wire's properties (area, forces, bending) and its stiffness times
//! `twist_stiffness_factor` (1 by default: two straight wires). The panel is `n·P + b` long in `u` and
//! `m·D/2` wide in `v` (`m` even), so that its four corners are twist ends.
//!
//! Selvedge: the edges are intertwined with a selvedge wire (16 mm, 120 GPa, no bending), a
//! tension-only elastic cable through the mesh's edge nodes (the mesh wires wrap around it:
//! they share its nodes, which is the lacing): along `u = 0` and `u = L_u` through the twist
//! ends of the even columns, along `v = 0` and `v = L_v` through the twists of the edge
//! columns.

use super::Axes;
use crate::bond::MeshWireParams;
use crate::error::{Error, Result};
use crate::node::Node;
use crate::real::{m, Real, Vec3, PI};
use crate::world::{BondSpec, World};
use serde::{Deserialize, Serialize};

/// Parameters of a DT mesh panel.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MeshParams {
    /// Nominal length along the pattern (u, the twists' direction), m.
    pub length_m: Real,
    /// Nominal width across the pattern (v), m.
    pub width_m: Real,
    /// Opening D: the distance between the twisted sides of a hexagon, m.
    pub opening_m: Real,
    /// Opening height H, tip to tip along the twists, m.
    pub height_m: Real,
    /// Twist length b, m (calibrated on K1/K2: the hexagon's shape sets the mesh's in-plane
    /// anisotropy).
    pub twist_m: Real,
    /// Wire diameter, m.
    pub wire_diameter_m: Real,
    /// Apparent Young's modulus of the wires in the mesh, Pa (calibrated on K2).
    pub wire_young_pa: Real,
    /// Stiffness of a double twist over that of two straight wires (1: not calibrated, it
    /// barely moves K1/K2).
    pub twist_stiffness_factor: Real,
    /// Yield force of a single wire, N.
    pub wire_yield_n: Real,
    /// Hardening slope after yield over the elastic slope.
    pub wire_hardening_ratio: Real,
    /// Plateau force of a single wire, N (SPEC §6: 5 kN).
    pub wire_plateau_n: Real,
    /// Factor on the wire's second moment of area (calibrated on the shear test).
    pub wire_bending_scale: Real,
    /// Selvedge wire diameter, m.
    pub selvedge_diameter_m: Real,
    /// Selvedge Young's modulus, Pa.
    pub selvedge_young_pa: Real,
    /// Build the selvedge.
    pub selvedge: bool,
    /// Steel density, kg/m³.
    pub density_kg_m3: Real,
    /// Density scaling: every node's mass and inertia times this (quasi-static runs).
    pub mass_scale: Real,
    /// Damping ratio of the wires' axial mode.
    pub damping_ratio: Real,
}

impl Default for MeshParams {
    fn default() -> Self {
        MeshParams {
            length_m: 3.0,
            width_m: 3.0,
            opening_m: 0.08,
            height_m: 0.10,
            twist_m: 0.0645,
            wire_diameter_m: 0.0027,
            wire_young_pa: 1.03e11,
            twist_stiffness_factor: 1.0,
            wire_yield_n: 4000.0,
            wire_hardening_ratio: 0.05,
            wire_plateau_n: 5000.0,
            wire_bending_scale: 3.5,
            selvedge_diameter_m: 0.016,
            selvedge_young_pa: 1.2e11,
            selvedge: true,
            density_kg_m3: 7850.0,
            mass_scale: 1.0,
            damping_ratio: 0.1,
        }
    }
}

/// The lattice of a panel: how many twists, where, and which node is which.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshGeometry {
    /// Period along a column, `H + b`, m.
    pub period: Real,
    /// Twist length b, m.
    pub twist: Real,
    /// Column pitch `D/2`, m.
    pub pitch: Real,
    /// Highest twist index of an even column (even columns have `rows + 1` twists, odd
    /// ones `rows`).
    pub rows: u32,
    /// Last column index `m` (even): columns `0..=m`.
    pub columns: u32,
}

impl MeshGeometry {
    /// The lattice of `p` (checked).
    pub fn of(p: &MeshParams) -> Result<Self> {
        let bad = |name, value, constraint| {
            Err(Error::InvalidParameter {
                name,
                value,
                constraint,
            })
        };
        if !(p.twist_m > 0.0) {
            return bad("mesh.twist_m", p.twist_m, "must be > 0");
        }
        if !(p.height_m > p.twist_m) {
            return bad("mesh.height_m", p.height_m, "must be above mesh.twist_m");
        }
        if !(p.opening_m > 0.0) {
            return bad("mesh.opening_m", p.opening_m, "must be > 0");
        }
        let period = p.height_m + p.twist_m;
        let rows = m::floor_clamped((p.length_m - p.twist_m) / period + 0.5);
        let columns = 2 * m::floor_clamped(p.width_m / p.opening_m + 0.5);
        if rows < 1 {
            return bad(
                "mesh.length_m",
                p.length_m,
                "must hold at least one opening (at least mesh.twist_m + (mesh.height_m + mesh.twist_m) / 2)",
            );
        }
        if columns < 2 {
            return bad(
                "mesh.width_m",
                p.width_m,
                "must hold at least one opening (at least mesh.opening_m / 2)",
            );
        }
        Ok(MeshGeometry {
            period,
            twist: p.twist_m,
            pitch: 0.5 * p.opening_m,
            rows: rows as u32,
            columns: columns as u32,
        })
    }
    /// Length along u, m.
    pub fn length(&self) -> Real {
        self.rows as Real * self.period + self.twist
    }
    /// Width along v, m.
    pub fn width(&self) -> Real {
        self.columns as Real * self.pitch
    }
    /// Twists in column `k`.
    pub fn twists(&self, k: u32) -> u32 {
        if k.is_multiple_of(2) {
            self.rows + 1
        } else {
            self.rows
        }
    }
    /// Nodes in all.
    pub fn nodes(&self) -> u32 {
        self.offset(self.columns + 1)
    }
    /// First node (relative) of column `k`.
    fn offset(&self, k: u32) -> u32 {
        let even = k.div_ceil(2);
        let odd = k / 2;
        2 * (even * (self.rows + 1) + odd * self.rows)
    }
    /// Relative index of the node at end `end` (0 bottom, 1 top) of twist `i` of column `k`,
    /// or `None` if there is no such twist.
    pub fn node(&self, k: i64, i: i64, end: u32) -> Option<u32> {
        if k < 0 || k > self.columns as i64 || i < 0 || i >= self.twists(k as u32) as i64 {
            return None;
        }
        Some(self.offset(k as u32) + 2 * i as u32 + end)
    }
    /// Local (u, v) of that node.
    pub fn position(&self, k: u32, i: u32, end: u32) -> (Real, Real) {
        let shift = if k % 2 == 1 { 0.5 * self.period } else { 0.0 };
        let u = shift + i as Real * self.period + end as Real * self.twist;
        (u, k as Real * self.pitch)
    }
    /// The twists a wire from end `end` of twist `i` in column `k` reaches in column `k + 1`:
    /// top ends go up to a bottom, bottom ends down to a top.
    pub fn neighbour(&self, k: u32, i: u32, end: u32) -> Option<u32> {
        let (k1, i) = (k as i64 + 1, i as i64);
        let j = match (k % 2, end) {
            (0, 1) => i,
            (1, 1) => i + 1,
            (0, _) => i - 1,
            _ => i,
        };
        self.node(k1, j, 1 - end)
    }
    /// Relative node indices along the edge `u = 0` (0), `u = L_u` (1), `v = 0` (2) or
    /// `v = L_v` (3), in order along it; `f` gets each.
    pub fn edge(&self, edge: u32, mut f: impl FnMut(u32)) {
        match edge {
            0 | 1 => {
                for k in (0..=self.columns).step_by(2) {
                    let i = if edge == 0 { 0 } else { self.rows as i64 };
                    if let Some(n) = self.node(k as i64, i, edge) {
                        f(n)
                    }
                }
            }
            _ => {
                let k = if edge == 2 { 0 } else { self.columns };
                for n in self.offset(k)..self.offset(k + 1) {
                    f(n)
                }
            }
        }
    }
}

/// Where a panel is in the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshIndex {
    /// The lattice.
    pub geometry: MeshGeometry,
    /// First node.
    pub first_node: u32,
    /// First mesh wire bond (twists first, then the single wires).
    pub first_bond: u32,
    /// Mesh wire bonds.
    pub bonds: u32,
    /// First selvedge bond.
    pub first_selvedge: u32,
    /// Selvedge bonds.
    pub selvedge_bonds: u32,
}

impl MeshIndex {
    /// World index of the corner node at (u = 0 or L_u, v = 0 or L_v) (`top`, `right`).
    pub fn corner(&self, top: bool, right: bool) -> u32 {
        let g = &self.geometry;
        let k = if right { g.columns } else { 0 };
        let i = if top { g.rows } else { 0 };
        self.first_node + g.node(k as i64, i as i64, top as u32).unwrap_or(0)
    }
}

/// The single-wire element of a panel.
pub fn single_wire(p: &MeshParams) -> MeshWireParams {
    MeshWireParams {
        young: p.wire_young_pa,
        radius: 0.5 * p.wire_diameter_m,
        strands: 1.0,
        yield_force: p.wire_yield_n,
        hardening_ratio: p.wire_hardening_ratio,
        plateau_force: p.wire_plateau_n,
        bending_scale: p.wire_bending_scale,
        damping_ratio: p.damping_ratio,
    }
}

/// The double-twist element of a panel.
pub fn twist_wire(p: &MeshParams) -> MeshWireParams {
    let mut w = single_wire(p).times(2.0);
    w.young *= p.twist_stiffness_factor;
    w
}

/// The selvedge element (tension-only, elastic: its yield force is far above any load).
pub fn selvedge_wire(p: &MeshParams) -> MeshWireParams {
    MeshWireParams {
        young: p.selvedge_young_pa,
        radius: 0.5 * p.selvedge_diameter_m,
        strands: 1.0,
        yield_force: 1e12,
        hardening_ratio: 0.0,
        plateau_force: 1e12,
        bending_scale: 0.0,
        damping_ratio: p.damping_ratio,
    }
}

/// Builds a panel with its corner `(u, v) = (0, 0)` at `origin`, u along `axes.x`, v along
/// `axes.y`; wires touch through capsules of their radius, of contact material `material`.
pub fn add_mesh(
    world: &mut World<'_>,
    origin: Vec3,
    axes: &Axes,
    p: &MeshParams,
    material: u8,
) -> Result<MeshIndex> {
    let g = MeshGeometry::of(p)?;
    let wire_rho = p.density_kg_m3 * PI * 0.25 * p.wire_diameter_m * p.wire_diameter_m;
    let sel_rho = p.density_kg_m3 * PI * 0.25 * p.selvedge_diameter_m * p.selvedge_diameter_m;
    let at = |k: u32, i: u32, end: u32| {
        let (u, v) = g.position(k, i, end);
        origin + axes.at(u, v, 0.0)
    };
    let incline =
        m::sqrt(g.pitch * g.pitch + 0.25 * (p.height_m - p.twist_m) * (p.height_m - p.twist_m));
    // Nodes: the mass of half of each element they end (twist: two wires; selvedge pieces).
    let first_node = world.node_count() as u32;
    for k in 0..=g.columns {
        for i in 0..g.twists(k) {
            for end in 0..2 {
                let mut mass = wire_rho * g.twist; // half of the twist's two wires
                let ki = k as i64;
                let ii = i as i64;
                let up = end == 1;
                // The wires to the left and right column.
                let right = g.neighbour(k, i, end).is_some();
                let left = (ki > 0)
                    && (0..g.twists(k - 1))
                        .any(|j| g.neighbour(k - 1, j, 1 - end) == g.node(ki, ii, end));
                mass += 0.5 * wire_rho * incline * (right as u32 + left as u32) as Real;
                if p.selvedge {
                    mass += 0.5 * sel_rho * selvedge_share(&g, k, i, up);
                }
                let mass = mass * p.mass_scale;
                let l = g.twist.max(incline);
                world.add_node(
                    Node::new(
                        at(k, i, end),
                        0.5 * p.wire_diameter_m,
                        mass,
                        mass * l * l / 12.0,
                    )
                    .with_material(material),
                )?;
            }
        }
    }
    let node = |k: u32, i: u32, end: u32| first_node + g.node(k as i64, i as i64, end).unwrap_or(0);
    let r = 0.5 * p.wire_diameter_m;
    let first_bond = world.bonds().len() as u32;
    let twist = twist_wire(p);
    for k in 0..=g.columns {
        for i in 0..g.twists(k) {
            world.add_bond(
                node(k, i, 0),
                node(k, i, 1),
                BondSpec::MeshWire(twist),
                r,
                material,
            )?;
        }
    }
    let single = single_wire(p);
    for k in 0..g.columns {
        for i in 0..g.twists(k) {
            for end in [1, 0] {
                if let Some(n) = g.neighbour(k, i, end) {
                    let a = node(k, i, end);
                    world.add_bond(a, first_node + n, BondSpec::MeshWire(single), r, material)?;
                }
            }
        }
    }
    let bonds = world.bonds().len() as u32 - first_bond;
    let first_selvedge = world.bonds().len() as u32;
    if p.selvedge {
        let sel = selvedge_wire(p);
        let rs = 0.5 * p.selvedge_diameter_m;
        for edge in 0..4 {
            let mut last: Option<u32> = None;
            let mut err = Ok(());
            g.edge(edge, |n| {
                if let (Some(a), Ok(())) = (last, &err) {
                    let b = first_node + n;
                    err = world
                        .add_bond(a, b, BondSpec::MeshWire(sel), rs, material)
                        .map(|_| ());
                }
                last = Some(first_node + n);
            });
            err?;
        }
    }
    Ok(MeshIndex {
        geometry: g,
        first_node,
        first_bond,
        bonds,
        first_selvedge,
        selvedge_bonds: world.bonds().len() as u32 - first_selvedge,
    })
}

/// The length of selvedge a node ends (the sum of its selvedge pieces' lengths), m.
fn selvedge_share(g: &MeshGeometry, k: u32, i: u32, top: bool) -> Real {
    let mut s = 0.0;
    let last_col = k == 0 || k == g.columns;
    if last_col {
        // Along the edge column: pieces of b and P − b alternate.
        let first = i == 0 && !top;
        let last = i + 1 == g.twists(k) && top;
        s += g.twist;
        if !first && !last {
            s += g.period - g.twist;
        }
    }
    let on_u_edge = k.is_multiple_of(2) && ((i == 0 && !top) || (i == g.rows && top));
    if on_u_edge {
        let ends = if k == 0 || k == g.columns { 1.0 } else { 2.0 };
        s += ends * 2.0 * g.pitch;
    }
    s
}
