//! The world's ring loops ([`crate::ring_loop`]): attaching their memory, adding loops, their
//! incidence list, the loop stage of a step, their energy and their stiffness bound; ring shape
//! elements ([`crate::ring_shape`]) live in the same buffer.

use super::build::check_positive;
use super::{full, World};
use crate::columns::{ColumnsRef, MAX_BLOCKS};
use crate::error::{Error, Result, Store};
use crate::executor::Executor;
use crate::node::col;
use crate::real::{m, Real, Vec3};
use crate::ring_loop::{entry, LoopBuffers, LoopLaw, RingLoop, MAX_LOOP_NODES};
use crate::ring_shape::ShapeLaw;

impl<'a> World<'a> {
    /// Gives the world memory for ring loops (before any is added).
    pub fn attach_ring_loops(&mut self, buffers: LoopBuffers<'a>) -> Result<()> {
        if self.loops.n_loops > 0 {
            return Err(Error::InvalidParameter {
                name: "ring_loops",
                value: self.loops.n_loops as Real,
                constraint: "must be 0 (attach the loop buffers before adding any loop)",
            });
        }
        let n = buffers.loops.len();
        if buffers.incidence.len() < crate::ring_loop::incidence_for(n) {
            return Err(full(Store::Buffer, n));
        }
        self.loops = crate::ring_loop::Store::new(buffers);
        self.prepared = false;
        Ok(())
    }
}

impl World<'_> {
    /// Adds a ring loop through `nodes` (2 to [`MAX_LOOP_NODES`] distinct nodes, in order
    /// round the ring) of rest perimeter `rest` (m, > 0) and tension law `law`; returns its
    /// index. A full loop buffer ([`World::attach_ring_loops`]) is `CapacityFull { store:
    /// Buffer, .. }` with the loop capacity.
    pub fn add_ring_loop(&mut self, nodes: &[u32], rest: Real, law: LoopLaw) -> Result<u32> {
        check_positive("ring_loop.rest", rest)?;
        if nodes.len() < 2 || nodes.len() > MAX_LOOP_NODES {
            return Err(Error::InvalidParameter {
                name: "ring_loop.nodes",
                value: nodes.len() as Real,
                constraint: "must be 2 to 8 nodes",
            });
        }
        self.check_loop_nodes(nodes)?;
        self.push_loop(RingLoop::new(nodes, rest, law))
    }

    /// Adds a ring shape element ([`crate::ring_shape`]) on a ring's four link nodes in
    /// order round it (its diameters `nodes[0]`–`nodes[2]` and `nodes[1]`–`nodes[3]`, at
    /// rest as they are now) with `law`, in the loop buffer; returns its index. Errors as
    /// [`World::add_ring_loop`]'s.
    pub fn add_ring_shape(&mut self, nodes: [u32; 4], mut law: ShapeLaw) -> Result<u32> {
        self.check_loop_nodes(&nodes)?;
        let pos = |v: u32| self.position(v as usize);
        let diameter = |i: usize| m::sqrt((pos(nodes[i]) - pos(nodes[i + 2])).length_squared());
        law.rest = (diameter(0), diameter(1));
        self.push_loop(RingLoop::shape(&nodes, law))
    }

    /// Puts `lp` in the next free slot of the loop buffer.
    fn push_loop(&mut self, lp: RingLoop) -> Result<u32> {
        let st = &mut self.loops;
        let cap = st.loops.len();
        let slot = st
            .loops
            .get_mut(st.n_loops)
            .ok_or(full(Store::Buffer, cap))?;
        *slot = lp;
        st.n_loops += 1;
        self.prepared = false;
        Ok(st.n_loops as u32 - 1)
    }

    /// Checks a loop's nodes: present and distinct.
    fn check_loop_nodes(&self, nodes: &[u32]) -> Result<()> {
        for (k, &v) in nodes.iter().enumerate() {
            if v as usize >= self.n_nodes {
                return Err(Error::InvalidIndex {
                    what: "ring loop node",
                    index: v,
                });
            }
            if nodes[..k].contains(&v) {
                return Err(Error::InvalidParameter {
                    name: "ring_loop.nodes",
                    value: v as Real,
                    constraint: "must be distinct (this node is named twice)",
                });
            }
        }
        Ok(())
    }

    /// The ring loops.
    pub fn ring_loops(&self) -> &[RingLoop] {
        &self.loops.loops[..self.loops.n_loops]
    }

    /// The loop incidence list of the present loops.
    pub(super) fn build_loop_incidence(&mut self) {
        let st = &mut self.loops;
        let loops = &st.loops[..st.n_loops];
        super::nodepass::build_incidence(
            &mut self.info[..self.n_nodes],
            st.incidence,
            |inc| &mut inc.loops,
            |visit| {
                for (i, lp) in loops.iter().enumerate() {
                    for (k, &v) in lp.nodes().iter().enumerate() {
                        visit(v, (i as u32) << entry::BITS | k as u32);
                    }
                }
            },
        );
    }

    /// Every loop's tension and nodal forces from the positions now, in blocks on `executor`
    /// (each loop writes only its own record).
    pub(super) fn loop_pass<E: Executor>(&mut self, executor: &E) {
        // Blocks of fewer loops cost more to hand out than they save.
        const MIN_PER_BLOCK: usize = 256;
        let st = &mut self.loops;
        let n = st.n_loops;
        if n == 0 {
            return;
        }
        let c = self.nodes.view();
        let parts = executor
            .threads()
            .min(n / MIN_PER_BLOCK)
            .clamp(1, MAX_BLOCKS);
        let mut blocks: heapless::Vec<&mut [RingLoop], MAX_BLOCKS> = heapless::Vec::new();
        for b in st.loops[..n].chunks_mut(n.div_ceil(parts)) {
            let _ = blocks.push(b);
        }
        executor.for_each(&mut blocks, &|b| loop_block(b, &c));
    }

    /// The loops' potential, what broken loops released and what plastic loops dissipated,
    /// J.
    pub(super) fn loop_energy(&self) -> (Real, Real, Real) {
        let (mut strain, mut released, mut plastic) = (0.0, 0.0, 0.0);
        for lp in self.ring_loops() {
            strain += lp.energy;
            released += lp.released;
            plastic += lp.dissipated;
        }
        (strain, released, plastic)
    }

    /// Adds to each node's mass-normalised stiffness the Gershgorin bound of its loops:
    /// the law's steepest slope `k` (unloading included) times `|∇ₖL|·Σⱼ|∇ⱼL|` (each
    /// gradient at most 2, a node between two parallel strands), and the strands' geometric
    /// stiffness at the largest tension, `T·(1/l₋ + 1/l₊)` twice over, at the lengths now.
    pub(super) fn loop_stiffness(&mut self) {
        let st = &self.loops;
        let c = &self.nodes;
        let pos = |v: u32| Vec3::from_array(c.get3(col::POS, v as usize));
        for lp in st.loops[..st.n_loops].iter() {
            let ids = lp.nodes();
            if let Some(shape) = lp.shape_law() {
                let k = shape.stiffness_bound(&[0, 1, 2, 3].map(|i| pos(ids[i])));
                for &v in ids {
                    let node = &mut self.info[v as usize];
                    if node.is_free() {
                        node.stiffness[0] += k / node.mass;
                    }
                }
                continue;
            }
            let n = ids.len();
            let k = lp.law.max_slope();
            let t = lp.law.max_tension();
            let material = k * 2.0 * (2.0 * n as Real);
            for (j, &v) in ids.iter().enumerate() {
                let x = pos(v);
                let l_prev = m::sqrt((x - pos(ids[(j + n - 1) % n])).length_squared());
                let l_next = m::sqrt((x - pos(ids[(j + 1) % n])).length_squared());
                let geometric = 2.0
                    * t
                    * (1.0 / l_prev.max(Real::MIN_POSITIVE) + 1.0 / l_next.max(Real::MIN_POSITIVE));
                let node = &mut self.info[v as usize];
                if node.is_free() {
                    node.stiffness[0] += (material + geometric) / node.mass;
                }
            }
        }
    }
}

/// The forces of a block of loops.
fn loop_block(block: &mut [RingLoop], c: &ColumnsRef<'_, { col::COUNT }>) {
    for lp in block.iter_mut() {
        let mut x = [Vec3::ZERO; MAX_LOOP_NODES];
        for (k, &v) in lp.nodes().iter().enumerate() {
            x[k] = Vec3::from_array(c.get3(col::POS, v as usize));
        }
        let n = lp.nodes().len();
        lp.update(&x[..n]);
    }
}
