//! The world's membranes ([`crate::membrane`]): attaching their memory, adding triangles,
//! preparing them (neighbours across edges, hinges, the incidence list, contact shapes), the
//! element stage of a step and their energy.

use super::build::{check_positive, check_range};
use super::{full, World};
use crate::columns::{ColumnsRef, MAX_BLOCKS};
use crate::contact::Shape;
use crate::error::{Error, Result, Store};
use crate::executor::Executor;
use crate::membrane::element::{self, Elastic, Reference};
use crate::membrane::{entry, hinge, Hinge, MembraneBuffers, Triangle, TriangleSpec};
use crate::node::col;
use crate::real::{m, Real, Vec3};

impl<'a> World<'a> {
    /// Gives the world memory for membrane triangles (before any is added).
    pub fn attach_membranes(&mut self, buffers: MembraneBuffers<'a>) -> Result<()> {
        if self.membrane.n_triangles > 0 {
            return Err(Error::InvalidParameter {
                name: "triangles",
                value: self.membrane.n_triangles as Real,
                constraint: "must be 0 (attach the membrane buffers before adding any triangle)",
            });
        }
        let t = buffers.triangles.len();
        if buffers.hinges.len() < crate::membrane::hinges_for(t)
            || buffers.incidence.len() < crate::membrane::incidence_for(t)
        {
            return Err(full(Store::Buffer, t));
        }
        self.membrane = crate::membrane::Store::new(buffers);
        self.prepared = false;
        Ok(())
    }
}

impl World<'_> {
    /// Adds a membrane triangle on nodes `nodes` (distinct), its reference (unstressed) shape
    /// their positions now; returns its index. A full triangle buffer
    /// ([`World::attach_membranes`]) is `CapacityFull { store: Shapes, .. }` with the triangle
    /// capacity; the world's shape buffer needs a slot per triangle too (at prepare).
    pub fn add_triangle(&mut self, nodes: [u32; 3], spec: TriangleSpec) -> Result<u32> {
        check_positive("triangle.young", spec.young)?;
        check_range(
            "triangle.poisson",
            spec.poisson,
            -0.999,
            0.499,
            "must be -0.999 to 0.499",
        )?;
        check_positive("triangle.thickness", spec.thickness)?;
        check_positive("triangle.areal_density", spec.areal_density)?;
        check_range(
            "triangle.damping_ratio",
            spec.damping_ratio,
            0.0,
            100.0,
            "must be 0 to 100",
        )?;
        for &n in &nodes {
            if n as usize >= self.n_nodes {
                return Err(Error::InvalidIndex {
                    what: "triangle node",
                    index: n,
                });
            }
        }
        let [a, b, c] = nodes;
        let bad = Error::InvalidParameter {
            name: "triangle.nodes",
            value: 0.0,
            constraint: "must be three distinct nodes not on one line",
        };
        if a == b || b == c || a == c {
            return Err(bad);
        }
        let built = nodes.map(|v| self.position(v as usize));
        let reference = Reference::of(built[0], built[1], built[2]).ok_or(bad)?;
        let k = spec.young * spec.thickness / (1.0 - spec.poisson * spec.poisson);
        let mass = spec.areal_density * reference.area / 3.0;
        let st = &mut self.membrane;
        let cap = st.triangles.len();
        let slot = st
            .triangles
            .get_mut(st.n_triangles)
            .ok_or(full(Store::Shapes, cap))?;
        *slot = Triangle {
            nodes,
            spec,
            reference,
            built,
            tau: 2.0 * spec.damping_ratio * m::sqrt(mass / k),
            ..Triangle::EMPTY
        };
        st.n_triangles += 1;
        self.prepared = false;
        Ok(st.n_triangles as u32 - 1)
    }

    /// The membrane triangles.
    pub fn triangles(&self) -> &[Triangle] {
        &self.membrane.triangles[..self.membrane.n_triangles]
    }

    /// The membrane hinges (made by [`World::prepare`]).
    pub fn hinges(&self) -> &[Hinge] {
        &self.membrane.hinges[..self.membrane.n_hinges]
    }

    /// Appends a contact shape for every triangle after the `k` shapes built; returns the
    /// shape count.
    pub(super) fn build_triangle_shapes(&mut self, mut k: usize) -> Result<usize> {
        let cap = self.shapes.len();
        self.membrane.first_shape = k as u32;
        for t in self.membrane.triangles[..self.membrane.n_triangles].iter() {
            let slot = self.shapes.get_mut(k).ok_or(full(Store::Shapes, cap))?;
            *slot = Shape {
                a: t.nodes[0],
                b: t.nodes[1],
                c: t.nodes[2],
                radius: 0.5 * t.spec.thickness,
                material: t.spec.material,
                bond: u32::MAX,
            };
            for v in t.nodes {
                let node = &mut self.info[v as usize];
                if node.vertex_owner == u32::MAX {
                    node.vertex_owner = k as u32;
                }
            }
            k += 1;
        }
        Ok(k)
    }

    /// The membrane incidence list of the present triangles and hinges.
    fn build_membrane_incidence(&mut self) {
        let st = &mut self.membrane;
        let (tris, hinges) = (&st.triangles[..st.n_triangles], &st.hinges[..st.n_hinges]);
        super::nodepass::build_incidence(
            &mut self.info[..self.n_nodes],
            st.incidence,
            |inc| &mut inc.membrane,
            |visit| {
                for (i, t) in tris.iter().enumerate() {
                    for (k, &v) in t.nodes.iter().enumerate() {
                        visit(v, (i as u32) << entry::BITS | k as u32);
                    }
                }
                for (i, h) in hinges.iter().enumerate() {
                    for (k, &v) in h.nodes.iter().enumerate() {
                        visit(v, (i as u32) << entry::BITS | entry::HINGE | k as u32);
                    }
                }
            },
        );
    }

    /// Finds each triangle's neighbours across its edges, makes the hinges of the triangles
    /// added since the last prepare (rest angles from the positions the triangles were built
    /// at; the hinges made before are kept, with what they dissipated), and builds the
    /// membrane incidence list.
    pub(super) fn prepare_membranes(&mut self) -> Result<()> {
        let nt = self.membrane.n_triangles;
        if nt == 0 {
            self.membrane.n_hinges = 0;
            self.build_membrane_incidence();
            return Ok(());
        }
        // Hinges are kept: the triangles they join are those before the newest.
        let hinged = self.membrane.hinged;
        let n_old = self.membrane.n_hinges;
        self.membrane.n_hinges = 0;
        self.build_membrane_incidence();
        let st = &mut self.membrane;
        for t in 0..nt {
            for k in 0..3 {
                let [p, q] = [
                    st.triangles[t].nodes[(k + 1) % 3],
                    st.triangles[t].nodes[(k + 2) % 3],
                ];
                let r = self.info[p as usize].incidence.membrane;
                let other = st.incidence[r[0] as usize..r[1] as usize]
                    .iter()
                    .map(|&e| (e >> entry::BITS) as usize)
                    .find(|&o| o != t && st.triangles[o].nodes.contains(&q));
                st.triangles[t].across[k] = other.map_or(u32::MAX, |o| o as u32);
            }
        }
        let mut nh = n_old;
        let cap = st.hinges.len();
        for t in 0..nt {
            for k in 0..3 {
                let o = st.triangles[t].across[k];
                if o == u32::MAX || (o as usize) < t || (o as usize) < hinged {
                    continue;
                }
                let (ta, tb) = (st.triangles[t], st.triangles[o as usize]);
                let [p, q] = [ta.nodes[(k + 1) % 3], ta.nodes[(k + 2) % 3]];
                let j = tb.nodes.iter().position(|&v| v != p && v != q).unwrap_or(0);
                let wing = tb.nodes[j];
                let x = [
                    ta.built[(k + 1) % 3],
                    ta.built[(k + 2) % 3],
                    ta.built[k],
                    tb.built[j],
                ];
                let Some((theta, grad)) = hinge::angle(x) else {
                    continue;
                };
                let sa = &ta.spec;
                let d = |s: &TriangleSpec| {
                    s.young * s.thickness * s.thickness * s.thickness
                        / (12.0 * (1.0 - s.poisson * s.poisson))
                };
                let (area, len2) = (ta.area() + tb.area(), (x[1] - x[0]).length_squared());
                let k_b = 0.5 * (d(sa) + d(&tb.spec)) * len2 / area;
                let g2: Real = grad.iter().map(|g| g.length_squared()).sum();
                let mass = sa.areal_density * ta.area() / 3.0;
                let slot = st.hinges.get_mut(nh).ok_or(full(Store::Buffer, cap))?;
                *slot = Hinge {
                    nodes: [p, q, ta.nodes[k], wing],
                    rest: theta,
                    stiffness: k_b,
                    damping: 2.0 * sa.damping_ratio * m::sqrt(mass * k_b * g2) / g2,
                    ..Hinge::EMPTY
                };
                nh += 1;
            }
        }
        st.n_hinges = nh;
        st.hinged = nt;
        self.build_membrane_incidence();
        Ok(())
    }

    /// Every membrane element's forces from the positions and velocities now (damping only
    /// if `rates`), its energy, and over `dt` its damping's dissipation; in blocks on
    /// `executor` (each element writes only its own record).
    pub(super) fn membrane_pass<E: Executor>(&mut self, dt: Real, rates: bool, executor: &E) {
        // Blocks of fewer elements cost more to hand out than they save.
        const MIN_PER_BLOCK: usize = 256;
        let st = &mut self.membrane;
        let c = self.nodes.view();
        let (nt, nh) = (st.n_triangles, st.n_hinges);
        if nt == 0 {
            return;
        }
        let parts = |n: usize| {
            executor
                .threads()
                .min(n / MIN_PER_BLOCK)
                .clamp(1, MAX_BLOCKS)
        };
        let mut tris: heapless::Vec<&mut [Triangle], MAX_BLOCKS> = heapless::Vec::new();
        let size = nt.div_ceil(parts(nt)).max(1);
        for b in st.triangles[..nt].chunks_mut(size) {
            let _ = tris.push(b);
        }
        executor.for_each(&mut tris, &|b| triangle_block(b, &c, dt, rates));
        let mut hinges: heapless::Vec<&mut [Hinge], MAX_BLOCKS> = heapless::Vec::new();
        let size = nh.div_ceil(parts(nh)).max(1);
        for b in st.hinges[..nh].chunks_mut(size) {
            let _ = hinges.push(b);
        }
        executor.for_each(&mut hinges, &|b| hinge_block(b, &c, dt, rates));
    }
    /// Strain energy of the membranes and what their damping dissipated, J.
    pub(super) fn membrane_energy(&self) -> (Real, Real) {
        let (mut strain, mut dissipated) = (0.0, 0.0);
        for t in self.triangles() {
            strain += t.energy;
            dissipated += t.dissipated;
        }
        for h in self.hinges() {
            strain += h.energy;
            dissipated += h.dissipated;
        }
        (strain, dissipated)
    }

    /// Adds to each node's mass-normalised stiffness the bound of its membrane elements: the
    /// trace of each triangle's stiffness (`A·h·E/(1−ν²)·(3−ν)/2·Σ|∇Nₖ|²`, at least its
    /// largest eigenvalue) and each hinge's `k·|∇θ|²`.
    pub(super) fn membrane_stiffness(&mut self) {
        let st = &self.membrane;
        let c = &self.nodes;
        let pos = |v: u32| Vec3::from_array(c.get3(col::POS, v as usize));
        for t in st.triangles[..st.n_triangles].iter() {
            let s = &t.spec;
            let x = t.nodes.map(pos);
            let l2: Real = (0..3)
                .map(|k| (x[(k + 1) % 3] - x[(k + 2) % 3]).length_squared())
                .sum();
            let a = t.area();
            let trace = a * s.thickness * s.young / (1.0 - s.poisson * s.poisson)
                * (3.0 - s.poisson)
                * 0.5
                * l2
                / (4.0 * a * a);
            for v in t.nodes {
                let n = &mut self.info[v as usize];
                if n.is_free() {
                    n.stiffness[0] += trace / n.mass;
                }
            }
        }
        for h in st.hinges[..st.n_hinges].iter() {
            let x = h.nodes.map(pos);
            if let Some((_, g)) = hinge::angle(x) {
                let g2: Real = g.iter().map(|g| g.length_squared()).sum();
                for v in h.nodes {
                    let n = &mut self.info[v as usize];
                    if n.is_free() {
                        n.stiffness[0] += h.stiffness * g2 / n.mass;
                    }
                }
            }
        }
    }
}

/// The forces of a block of triangles.
fn triangle_block(
    block: &mut [Triangle],
    c: &ColumnsRef<'_, { col::COUNT }>,
    dt: Real,
    rates: bool,
) {
    let at = |v: u32, k: usize| Vec3::from_array(c.get3(k, v as usize));
    for t in block.iter_mut() {
        let x = t.nodes.map(|v| at(v, col::POS));
        let v = t.nodes.map(|v| at(v, col::VEL));
        let s = &t.spec;
        let el = Elastic::new(s.young, s.poisson);
        let tau = if rates { t.tau } else { 0.0 };
        let l = element::loads(x, v, &t.reference, &el, s.thickness, tau);
        t.force = l.force;
        t.energy = l.energy;
        t.dissipated += l.damping_power * dt;
    }
}

/// The forces of a block of hinges.
fn hinge_block(block: &mut [Hinge], c: &ColumnsRef<'_, { col::COUNT }>, dt: Real, rates: bool) {
    let at = |v: u32, k: usize| Vec3::from_array(c.get3(k, v as usize));
    for h in block.iter_mut() {
        let x = h.nodes.map(|v| at(v, col::POS));
        let Some((theta, g)) = hinge::angle(x) else {
            h.force = [Vec3::ZERO; 4];
            continue;
        };
        // The angle's change, wrapped to (−π, π] (a rest angle near ±π, a mesh of opposite
        // orientations, must not see a jump of 2π).
        let mut d = theta - h.rest;
        if d > crate::real::PI {
            d -= 2.0 * crate::real::PI;
        } else if d <= -crate::real::PI {
            d += 2.0 * crate::real::PI;
        }
        let mut moment = h.stiffness * d;
        h.energy = 0.5 * h.stiffness * d * d;
        if rates {
            let rate: Real = (0..4).map(|k| g[k].dot(at(h.nodes[k], col::VEL))).sum();
            moment += h.damping * rate;
            h.dissipated += h.damping * rate * rate * dt;
        }
        h.force = g.map(|gk| gk * -moment);
    }
}
