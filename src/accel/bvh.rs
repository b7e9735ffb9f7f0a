//! Binned-SAH bounding volume hierarchy over triangles, spheres and disks.
//!
//! Build (Wald 2007, "On fast construction of SAH-based bounding volume hierarchies"):
//! centroids binned into [`BINS`] bins per axis, the split minimising
//! `C_T + (A_L N_L + A_R N_R) / A` against the leaf cost `N`; subtrees above
//! [`PAR_THRESHOLD`] primitives are built with `rayon::join`, and binning of nodes above
//! [`PAR_BIN_THRESHOLD`] primitives is itself parallel. Primitive references are partitioned in
//! place, so the final order is the leaf order and the primitive records are gathered in it.
//!
//! Layout: the binary tree is collapsed into [`WIDTH`]-wide nodes (each node repeatedly
//! absorbs the children of its largest-area interior child, as Embree's and pbrt's wide-BVH
//! collapses do) and flattened depth-first into [`WideNode`] records of `32·WIDTH` bytes: the
//! child boxes as SoA lanes `b[side][axis][child]` (side 0 the lower corner, 1 the upper), and each child's
//! `(index, count)`: `count == 0` → `index` is the child's own node; otherwise the child is a
//! leaf of `count & !(MIXED | SPHERES)` primitives starting at `index` in the leaf-ordered primitive
//! arrays. Unused slots hold an inverted (empty) box that no ray hits. A node's eight boxes are
//! tested in one pass of 256-bit AVX where the build has it, four at a time with SSE (glam
//! `Vec4`) otherwise, with the same results. Primitive geometry is pre-gathered in [`Packet`]s
//! of 4 slots in SoA form (triangle vertices; a sphere's or disk's parameters in the same 9 floats); a leaf
//! of up to 4 primitives shares a packet with the leaves before it when it fits in the packet's
//! free lanes, any other leaf starts a packet. A triangle leaf is tested 4 triangles at a time,
//! lanes outside the leaf masked
//! ([`TriRay::prefilter4`], the scalar watertight test's own arithmetic lane by lane, so the
//! hits are bit-identical to testing one triangle at a time, in the same order); a leaf of
//! spheres only (flag `SPHERES`) likewise 4 spheres at a time ([`Sphere::roots4`], each root then
//! chosen in slot order), any other leaf with spheres or disks one primitive at a time. ids
//! live in a side array read once per ray, prefetched at each hit.
//!
//! Packets against one triangle at a time (interleaved A/B of whole renders, paths/s):
//! torus_knot 1.079 (95 % 1.057–1.100), cornell_box 1.010 (0.991–1.030). Leaves average about
//! 2 triangles on large meshes: with every leaf starting a packet, slots were 2.2× the
//! triangles on a 4.3M-triangle mesh (peak RSS 1.27×, build slower from the extra page
//! faults); sharing packets between small leaves brings RSS back to 0.99× the one-triangle
//! layout at the same trace speed (torus_knot 1.006, 0.990–1.022). An SAH that prices a leaf by packets (⌈n/4⌉) makes fuller
//! leaves and less padding, but traced 0.91× on cornell_box (bigger leaves, less culling) and
//! 1.02× on the knot: not kept.
//!
//! Why 8-wide (1M-triangle benchmark, single-thread CPU time, Mrays/s incoherent / primary):
//! binary with 64-byte sibling pairs 0.61 / 3.5 → 4-wide 0.79 / 4.0 (same hit-record code);
//! then, with hit records built from the cached vertices, 4-wide 0.85 / 4.3 → 8-wide
//! 1.07 / 4.3 → 16-wide 0.96 / 4.9. Incoherent traversal is bound by the latency of dependent
//! node fetches (perf: ~70 % of samples on node and triangle loads), so fewer levels win until
//! the box tests dominate.

use crate::geometry::{Aabb, Ray};
use crate::shape::triangle::TriRay;
use crate::shape::{DiskFrame, PreliminaryIntersection, Primitive, Shape, Sphere};
use glam::{Vec3, Vec4};
use rayon::prelude::*;
use std::mem::MaybeUninit;

/// Bins per axis for the SAH sweep.
pub const BINS: usize = 16;
/// Largest leaf allowed by the node format's users (a node with more primitives is split).
pub const MAX_LEAF: usize = 8;

/// Build settings; [`BuildParams::default`] is what [`crate::accel::Aggregate::new`] uses.
/// (On the 1M-triangle benchmark, `traversal_cost` 0.5–3 and `max_leaf` 4–8 all traced within
/// the measurement noise of each other.)
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BuildParams {
    /// SAH cost of a traversal step relative to one primitive test.
    pub traversal_cost: f32,
    /// Largest leaf, ≤ [`MAX_LEAF`].
    pub max_leaf: usize,
}

impl Default for BuildParams {
    fn default() -> Self {
        BuildParams {
            traversal_cost: 1.0,
            max_leaf: MAX_LEAF,
        }
    }
}

/// Subtrees with more primitives than this are built in parallel.
pub const PAR_THRESHOLD: usize = 4096;
/// Nodes with more primitives than this are binned in parallel.
pub const PAR_BIN_THRESHOLD: usize = 1 << 17;
/// Below this depth the SAH decides; deeper, splits are object medians, which bounds the
/// binary depth by `SAH_DEPTH + 30` (ids have 30 bits). A wide node spans at least one binary
/// level and pushes at most `WIDTH − 1` entries, so `(WIDTH − 1)·(SAH_DEPTH + 32)` stack
/// entries ([`STACK`]) always suffice.
const SAH_DEPTH: u32 = 48;
const STACK: usize = (WIDTH - 1) * (SAH_DEPTH as usize + 32);

const KIND_TRIANGLE: u32 = 0;
const KIND_SPHERE: u32 = 1;
const KIND_DISK: u32 = 2;

/// A primitive during the build (48 bytes): triangle vertices `a, b, c`; sphere centre `a`,
/// radius `b[0]`; disk centre `a`, normal `b`, radius² `c[0]`; with its ids and kind.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(16))]
pub(crate) struct Prim {
    a: [f32; 3],
    shape: u32,
    b: [f32; 3],
    index: u32,
    c: [f32; 3],
    kind: u32,
}

/// Children per node: a multiple of 4 (one SSE register of boxes per 4 children).
pub const WIDTH: usize = 8;

/// A `WIDTH`-wide interior node (see the module doc).
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct WideNode {
    /// `b[0]` the children's lower corners, `b[1]` their upper ones, `[axis][child]`.
    b: [[[f32; WIDTH]; 3]; 2],
    index: [u32; WIDTH],
    count: [u32; WIDTH],
}

const EMPTY_NODE: WideNode = WideNode {
    b: [[[f32::INFINITY; WIDTH]; 3], [[f32::NEG_INFINITY; WIDTH]; 3]],
    index: [0; WIDTH],
    count: [0; WIDTH],
};

const _: () = assert!(std::mem::size_of::<WideNode>() == 32 * WIDTH && WIDTH.is_multiple_of(4));
const _: () = assert!(std::mem::size_of::<Prim>() == 48);

/// What traversal reads of a primitive (36 bytes): the geometry of [`Prim`] without ids.
#[derive(Clone, Copy, Debug)]
#[repr(C)]
struct PrimGeom {
    p: [[f32; 3]; 3],
}

/// The geometry of four consecutive slots in SIMD form (144 bytes): `p[vertex][axis]` holds
/// the coordinate of each lane's [`PrimGeom`] vertex. Every leaf starts at a multiple of 4
/// slots, so a triangle leaf of n primitives is ⌈n/4⌉ packets tested 4 lanes at a time
/// ([`TriRay::prefilter4`]); the lanes past a leaf's end are padding, never tested.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
struct Packet {
    p: [[Vec4; 3]; 3],
}

impl Packet {
    const PAD: Packet = Packet {
        p: [[Vec4::ZERO; 3]; 3],
    };

    #[inline(always)]
    fn lane(&self, k: usize) -> PrimGeom {
        PrimGeom {
            p: self.p.map(|v| v.map(|a| a[k])),
        }
    }

    fn set_lane(&mut self, k: usize, g: &PrimGeom) {
        for (v, pv) in g.p.iter().enumerate() {
            for (a, &x) in pv.iter().enumerate() {
                self.p[v][a][k] = x;
            }
        }
    }
}

/// Slots per [`Packet`].
const LANES: usize = 4;

/// Leaf flag in a child's `count`: the leaf holds a sphere or disk (slow path reads `kinds`).
const MIXED: u32 = 1 << 31;
/// Leaf flag beside [`MIXED`]: every primitive of the leaf is a sphere, tested 4 at a time.
const SPHERES: u32 = 1 << 30;

/// The closest hit during traversal: where on the ray, barycentrics, and the primitive's
/// position in the BVH's own (leaf-ordered) arrays.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct RawHit {
    t: f32,
    b1: f32,
    b2: f32,
    slot: u32,
}

/// Size and quality figures of a built BVH.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BvhStats {
    pub primitives: usize,
    pub interior_nodes: usize,
    pub leaves: usize,
    pub max_depth: u32,
    pub max_leaf_size: u32,
    /// SAH cost with `C_T` = [`BuildParams::traversal_cost`], `C_I` = 1.
    pub sah_cost: f32,
}

pub struct Bvh {
    nodes: Vec<WideNode>,
    /// Leaf-ordered primitive geometry in packets of 4 slots, and per slot the ids `(shape,
    /// index in shape)` and kind; each leaf starts at a multiple of 4 slots (padding between).
    packets: Vec<Packet>,
    ids: Vec<(u32, u32)>,
    kinds: Vec<u8>,
    /// The root as a child reference `(index, count)`; `count == 0` → `nodes[index]`.
    root: (u32, u32),
    bounds: Aabb,
    stats: BvhStats,
}

/// A box in SIMD form for the build (the `w` lanes carry no geometry).
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
struct B4 {
    min: Vec4,
    max: Vec4,
}

impl B4 {
    const EMPTY: B4 = B4 {
        min: Vec4::splat(f32::INFINITY),
        max: Vec4::splat(f32::NEG_INFINITY),
    };
    #[inline]
    fn union(self, o: B4) -> B4 {
        B4 {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }
    #[inline]
    fn area(&self) -> f32 {
        let e = (self.max - self.min).max(Vec4::ZERO);
        if self.max.x < self.min.x {
            return 0.0;
        }
        2.0 * (e.x * e.y + e.y * e.z + e.z * e.x)
    }
    fn aabb(&self) -> Aabb {
        Aabb::new(self.min.truncate(), self.max.truncate())
    }
}

/// Primitive reference during the build: its box, and its index in the unordered `Prim` list
/// stored in the `w` lane of `min` as the bits `0x4000_0000 | id` (a normal float or NaN, never
/// a denormal, which would slow SIMD arithmetic down), so that a reference is 32 bytes.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
struct Ref(B4);

/// Primitive ids must fit in 30 bits.
const MAX_PRIMS: usize = 1 << 30;

impl Ref {
    fn new(b: Aabb, id: u32) -> Ref {
        Ref(B4 {
            min: b.min.extend(f32::from_bits(id | 0x4000_0000)),
            max: b.max.extend(0.0),
        })
    }
    #[inline]
    fn id(&self) -> u32 {
        self.0.min.w.to_bits() & 0x3fff_ffff
    }
    /// Twice the centroid (the factor ½ cancels in binning).
    #[inline]
    fn centroid2(&self) -> Vec4 {
        self.0.min + self.0.max
    }
}

enum Node {
    Leaf { first: u32, count: u32 },
    Inner { kids: Box<[(Aabb, Node); 2]> },
}

#[derive(Clone, Copy)]
struct Bin {
    b: B4,
    count: u32,
}

const EMPTY_BIN: Bin = Bin {
    b: B4::EMPTY,
    count: 0,
};

type Bins = [[Bin; BINS]; 3];

/// Bins of a (doubled) centroid on all axes, of `nb` bins: the same formula when binning and
/// partitioning.
#[inline]
fn bins_of(c2: Vec4, lo: Vec4, scale: Vec4, nb: usize) -> [usize; 3] {
    let k = ((c2 - lo) * scale).max(Vec4::ZERO);
    [k.x, k.y, k.z].map(|v| (v as usize).min(nb - 1))
}

fn bin_refs(refs: &[Ref], lo: Vec4, scale: Vec4, nb: usize) -> Bins {
    let mut bins = [[EMPTY_BIN; BINS]; 3];
    for r in refs {
        let k = bins_of(r.centroid2(), lo, scale, nb);
        for axis in 0..3 {
            let b = &mut bins[axis][k[axis]];
            b.b = b.b.union(r.0);
            b.count += 1;
        }
    }
    bins
}

fn merge_bins(mut a: Bins, b: Bins) -> Bins {
    for axis in 0..3 {
        for i in 0..BINS {
            a[axis][i].b = a[axis][i].b.union(b[axis][i].b);
            a[axis][i].count += b[axis][i].count;
        }
    }
    a
}

/// Bounds of the doubled centroids.
fn centroid_bounds(refs: &[Ref]) -> B4 {
    let f = |refs: &[Ref]| {
        refs.iter().fold(B4::EMPTY, |b, r| {
            let c = r.centroid2();
            B4 {
                min: b.min.min(c),
                max: b.max.max(c),
            }
        })
    };
    if refs.len() > PAR_BIN_THRESHOLD {
        refs.par_chunks(1 << 14)
            .map(f)
            .reduce(|| B4::EMPTY, B4::union)
    } else {
        f(refs)
    }
}

fn refs_bounds(refs: &[Ref]) -> Aabb {
    refs.iter().fold(B4::EMPTY, |b, r| b.union(r.0)).aabb()
}

/// In-place partition; returns the number of elements for which `left` holds (moved first).
fn partition(refs: &mut [Ref], left: impl Fn(&Ref) -> bool) -> usize {
    let (mut i, mut j) = (0, refs.len());
    loop {
        while i < j && left(&refs[i]) {
            i += 1;
        }
        while i < j && !left(&refs[j - 1]) {
            j -= 1;
        }
        if i >= j {
            return i;
        }
        refs.swap(i, j - 1);
        i += 1;
        j -= 1;
    }
}

fn build_rec(refs: &mut [Ref], first: u32, bounds: Aabb, depth: u32, bp: &BuildParams) -> Node {
    let n = refs.len();
    let leaf = Node::Leaf {
        first,
        count: n as u32,
    };
    if n <= 1 {
        return leaf;
    }
    let cb = centroid_bounds(refs);
    let ext = (cb.max - cb.min).truncate().max(Vec3::ZERO);
    let mut mid = 0;
    let mut kid_bounds = [Aabb::EMPTY; 2];
    if ext.max_element() > 0.0 && depth < SAH_DEPTH {
        // Small nodes need fewer bins (the sweep dominates their cost).
        let nb = n.clamp(4, BINS);
        // 1 − ε keeps the top centroid inside the last bin.
        let scale = Vec3::select(
            ext.cmpgt(Vec3::ZERO),
            Vec3::splat(nb as f32 * (1.0 - 1e-6)) / ext,
            Vec3::ZERO,
        )
        .extend(0.0);
        let bins = if n > PAR_BIN_THRESHOLD {
            refs.par_chunks(1 << 14)
                .map(|c| bin_refs(c, cb.min, scale, nb))
                .reduce(|| [[EMPTY_BIN; BINS]; 3], merge_bins)
        } else {
            bin_refs(refs, cb.min, scale, nb)
        };
        // Sweep: cost of splitting between bin i−1 and bin i.
        let mut best = (f32::INFINITY, 0usize, 0usize, B4::EMPTY, B4::EMPTY);
        for axis in 0..3 {
            if ext[axis] <= 0.0 {
                continue;
            }
            let b = &bins[axis];
            let mut right_area = [0.0f32; BINS];
            let mut right_box = [B4::EMPTY; BINS];
            let mut acc = B4::EMPTY;
            for i in (1..nb).rev() {
                acc = acc.union(b[i].b);
                right_box[i] = acc;
                right_area[i] = acc.area();
            }
            let (mut lbox, mut lcount) = (B4::EMPTY, 0u32);
            let mut rcount = n as u32;
            for i in 1..nb {
                lbox = lbox.union(b[i - 1].b);
                lcount += b[i - 1].count;
                rcount -= b[i - 1].count;
                if lcount == 0 || rcount == 0 {
                    continue;
                }
                let cost = lbox.area() * lcount as f32 + right_area[i] * rcount as f32;
                if cost < best.0 {
                    best = (cost, axis, i, lbox, right_box[i]);
                }
            }
        }
        let (cost, axis, split, lb, rb) = best;
        if cost.is_finite() {
            let area = bounds.surface_area();
            let split_cost = bp.traversal_cost + if area > 0.0 { cost / area } else { 0.0 };
            if n <= bp.max_leaf && (n as f32) <= split_cost {
                return leaf;
            }
            mid = partition(refs, |r| {
                bins_of(r.centroid2(), cb.min, scale, nb)[axis] < split
            });
            kid_bounds = [lb.aabb(), rb.aabb()];
        }
    } else if n <= bp.max_leaf {
        return leaf; // all centroids coincide: no split can help
    }
    if mid == 0 || mid == n {
        // No useful SAH split (coincident centroids, or too deep): object median on the
        // widest centroid axis.
        if n <= bp.max_leaf {
            return leaf;
        }
        let axis = ext.max_position();
        mid = n / 2;
        refs.select_nth_unstable_by(mid, |a, b| {
            a.centroid2()[axis].total_cmp(&b.centroid2()[axis])
        });
        kid_bounds = [refs_bounds(&refs[..mid]), refs_bounds(&refs[mid..])];
    }
    let (l, r) = refs.split_at_mut(mid);
    let (lb, rb) = (kid_bounds[0], kid_bounds[1]);
    let (ln, rn) = if n > PAR_THRESHOLD {
        rayon::join(
            || build_rec(l, first, lb, depth + 1, bp),
            || build_rec(r, first + mid as u32, rb, depth + 1, bp),
        )
    } else {
        (
            build_rec(l, first, lb, depth + 1, bp),
            build_rec(r, first + mid as u32, rb, depth + 1, bp),
        )
    };
    Node::Inner {
        kids: Box::new([(lb, ln), (rb, rn)]),
    }
}

/// Depth-first flattening into 4-wide nodes; returns the node as a child reference
/// `(index, count)`.
/// Where [`flatten`] puts each leaf: `(first, count)` in the build's order, and its first slot
/// in the packed arrays (increasing in flattening order; a multiple of [`LANES`] unless the leaf
/// shares a packet with the leaves before it).
struct LeafSlots {
    leaves: Vec<(u32, u32, u32)>,
    slots: usize,
}

fn flatten(
    node: &Node,
    nodes: &mut Vec<WideNode>,
    depth: u32,
    st: &mut BvhStats,
    kinds: &[u8],
    out: &mut LeafSlots,
) -> (u32, u32) {
    st.max_depth = st.max_depth.max(depth);
    match node {
        Node::Leaf { first, count } => {
            st.leaves += 1;
            st.max_leaf_size = st.max_leaf_size.max(*count);
            let range = *first as usize..(*first + *count) as usize;
            let mixed = kinds[range.clone()]
                .iter()
                .any(|&k| k as u32 != KIND_TRIANGLE);
            let spheres = kinds[range].iter().all(|&k| k as u32 == KIND_SPHERE);
            // A leaf of at most LANES primitives shares the current packet if it fits in its
            // free lanes; any other leaf starts a packet. Traversal masks the lanes outside the
            // leaf, so sharing changes no hit, only the padding (leaves average ~2 primitives
            // on large meshes: packets per leaf would double the slots).
            let n = *count as usize;
            let used = out.slots % LANES;
            let start = if used != 0 && n <= LANES && used + n <= LANES {
                out.slots
            } else {
                out.slots.next_multiple_of(LANES)
            };
            out.slots = start + n;
            assert!(out.slots < 1 << 32, "more than 2³² BVH slots");
            out.leaves.push((*first, *count, start as u32));
            let flags = match (mixed, spheres) {
                (true, true) => MIXED | SPHERES,
                (true, false) => MIXED,
                _ => 0,
            };
            (start as u32, *count | flags)
        }
        Node::Inner { kids } => {
            st.interior_nodes += 1;
            // Open the largest-area interior child until there are 4 children.
            let mut ch: Vec<&(Aabb, Node)> = vec![&kids[0], &kids[1]];
            while ch.len() < WIDTH {
                let open = ch
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| matches!(c.1, Node::Inner { .. }))
                    .max_by(|a, b| a.1.0.surface_area().total_cmp(&b.1.0.surface_area()))
                    .map(|(i, _)| i);
                let Some(i) = open else { break };
                let Node::Inner { kids } = &ch[i].1 else {
                    unreachable!()
                };
                ch[i] = &kids[0];
                ch.insert(i + 1, &kids[1]);
            }
            let at = nodes.len();
            nodes.push(EMPTY_NODE);
            let mut n = EMPTY_NODE;
            for (k, c) in ch.iter().enumerate() {
                let (index, count) = flatten(&c.1, nodes, depth + 1, st, kinds, out);
                for axis in 0..3 {
                    n.b[0][axis][k] = c.0.min[axis];
                    n.b[1][axis][k] = c.0.max[axis];
                }
                n.index[k] = index;
                n.count[k] = count;
            }
            nodes[at] = n;
            (at as u32, 0)
        }
    }
}

fn sah_cost(node: &Node, bounds: Aabb, ct: f32) -> f32 {
    // Σ over interior nodes of C_T·A + Σ over leaves of N·A, divided by the root area.
    fn rec(node: &Node, b: Aabb, ct: f32) -> f32 {
        match node {
            Node::Leaf { count, .. } => *count as f32 * b.surface_area(),
            Node::Inner { kids } => {
                ct * b.surface_area()
                    + rec(&kids[0].1, kids[0].0, ct)
                    + rec(&kids[1].1, kids[1].0, ct)
            }
        }
    }
    let a = bounds.surface_area();
    if a > 0.0 {
        rec(node, bounds, ct) / a
    } else {
        0.0
    }
}

/// The BVH's primitive records, in shape order: what each shape hands over
/// ([`Shape::primitive`]: one per non-degenerate triangle, sphere, disk), packed.
fn gather_prims(shapes: &[(u32, &Shape)]) -> Vec<Prim> {
    let pack = |shape: u32, index: u32, p: Primitive| match p {
        Primitive::Triangle([p0, p1, p2]) => Prim {
            a: p0.to_array(),
            shape,
            b: p1.to_array(),
            index,
            c: p2.to_array(),
            kind: KIND_TRIANGLE,
        },
        Primitive::Sphere { center, radius } => Prim {
            a: center.to_array(),
            shape,
            b: [radius, 0.0, 0.0],
            index,
            c: [0.0; 3],
            kind: KIND_SPHERE,
        },
        Primitive::Disk { center, n, radius2 } => Prim {
            a: center.to_array(),
            shape,
            b: n.to_array(),
            index,
            c: [radius2, 0.0, 0.0],
            kind: KIND_DISK,
        },
    };
    let mut prims = Vec::new();
    for &(shape, s) in shapes {
        let n = s.primitive_count();
        let get = |i: usize| s.primitive(i).map(|p| pack(shape, i as u32, p));
        if n > 1 << 16 {
            prims.par_extend((0..n).into_par_iter().filter_map(get));
        } else {
            prims.extend((0..n).filter_map(get));
        }
    }
    prims
}

/// The bounds a shape gives for a packed primitive.
fn prim_bounds(p: &Prim) -> Aabb {
    let (a, b, c) = (Vec3::from(p.a), Vec3::from(p.b), Vec3::from(p.c));
    match p.kind {
        KIND_TRIANGLE => Primitive::Triangle([a, b, c]),
        KIND_SPHERE => Primitive::Sphere {
            center: a,
            radius: b.x,
        },
        _ => Primitive::Disk {
            center: a,
            n: b,
            radius2: c.x,
        },
    }
    .bounds()
}

/// Per-ray constants of the traversal.
struct RayCtx {
    o: Vec3,
    d: Vec3,
    /// `1/d`, infinite components clamped to ±`f32::MAX`.
    inv: Vec3,
    /// Per axis, where the eight children's entry planes start in a node's boxes, as an
    /// offset into `WideNode::b` flattened to 48 f32 (`(side·3 + axis)·WIDTH`): side 1 (the
    /// upper corner) where the direction is negative. Chosen per ray rather than baked into one
    /// monomorphised loop per octant: eight copies of the traversal (~50 KB of code per query
    /// kind) thrashed the instruction cache on incoherent rays. Kept as offsets, not sides, so
    /// a node test's six loads need no address arithmetic.
    near: [usize; 3],
    /// The exit planes' offsets likewise (the other side).
    far: [usize; 3],
    tri: TriRay,
}

/// Per axis, the offset of the entry planes (`exit`: the exit planes) of a node's boxes in
/// `WideNode::b` flattened, for a ray with inverse direction `inv` (see `RayCtx::near`).
#[inline(always)]
fn plane_offsets(inv: Vec3, exit: bool) -> [usize; 3] {
    let at = |negative: bool, a: usize| ((negative != exit) as usize * 3 + a) * WIDTH;
    [at(inv.x < 0.0, 0), at(inv.y < 0.0, 1), at(inv.z < 0.0, 2)]
}

/// `1 + 2γ₃` (pbrt-v4 §6.8.2): enlarging the far slab distance makes the f32 slab test
/// conservative, so rounding never culls a box the ray actually crosses.
const ROBUST: f32 = 1.0 + 2.0 * (3.0 * f32::EPSILON * 0.5) / (1.0 - 3.0 * f32::EPSILON * 0.5);

impl RayCtx {
    #[inline]
    fn new(o: Vec3, d: Vec3) -> Self {
        // Zero components give ±inf; clamp to ±MAX so that 0·inv is 0, never NaN.
        let inv = d.recip();
        let inv = Vec3::select(
            inv.is_finite_mask(),
            inv,
            Vec3::splat(f32::MAX).copysign(inv),
        );
        RayCtx {
            o,
            d,
            inv,
            near: plane_offsets(inv, false),
            far: plane_offsets(inv, true),
            tri: TriRay::new(o, d),
        }
    }

    /// Scalar slab test of one box; entry distance if hit within `(0, t_max)`.
    #[inline]
    fn hit_box(&self, b: &Aabb, t_max: f32) -> bool {
        let t0 = (b.min - self.o) * self.inv;
        let t1 = (b.max - self.o) * self.inv;
        let tn = t0.min(t1).max_element().max(0.0);
        let tf = t0.max(t1).min_element() * ROBUST;
        tn <= tf.min(t_max)
    }
}

/// Slab test of the children of `n`: hit mask (bit k = child k) and entry distances. With AVX
/// the eight children are tested in one 256-bit pass, otherwise as two halves of four: the same
/// operations in the same order on each lane, so the same masks and distances (tested).
#[inline(always)]
fn test_children(n: &WideNode, r: &RayCtx, t_max: f32) -> (u32, [f32; WIDTH]) {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
    {
        // SAFETY: the `avx` target feature is enabled for this build.
        unsafe { test_children_avx(n, r, t_max) }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx")))]
    test_children_sse(n, r, t_max)
}

/// [`test_children`] four children at a time (any target).
#[cfg_attr(all(target_arch = "x86_64", target_feature = "avx"), allow(dead_code))]
#[inline(always)]
fn test_children_sse(n: &WideNode, r: &RayCtx, t_max: f32) -> (u32, [f32; WIDTH]) {
    let mut mask = 0;
    let mut t = [0.0f32; WIDTH];
    let tmax = Vec4::splat(t_max);
    let (ox, oy, oz) = (Vec4::splat(r.o.x), Vec4::splat(r.o.y), Vec4::splat(r.o.z));
    let (ix, iy, iz) = (
        Vec4::splat(r.inv.x),
        Vec4::splat(r.inv.y),
        Vec4::splat(r.inv.z),
    );
    let planes = n.b.as_flattened().as_flattened();
    for h in 0..WIDTH / 4 {
        let pick = |a: usize| {
            let near = Vec4::from_slice(&planes[r.near[a] + 4 * h..]);
            let far = Vec4::from_slice(&planes[r.far[a] + 4 * h..]);
            (near, far)
        };
        let (nx, fx) = pick(0);
        let (ny, fy) = pick(1);
        let (nz, fz) = pick(2);
        let tn = ((nx - ox) * ix)
            .max((ny - oy) * iy)
            .max(((nz - oz) * iz).max(Vec4::ZERO));
        let tf = ((fx - ox) * ix).min((fy - oy) * iy).min((fz - oz) * iz) * ROBUST;
        mask |= tn.cmple(tf.min(tmax)).bitmask() << (4 * h);
        tn.write_to_slice(&mut t[4 * h..]);
    }
    (mask, t)
}

/// [`test_children`] for all eight children in 256-bit registers: [`test_children_sse`]'s
/// operations with the same operand order (`max`/`min` return their second operand on NaN,
/// as the SSE forms do), so lane by lane the same results.
///
/// # Safety
/// The CPU must support AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
unsafe fn test_children_avx(n: &WideNode, r: &RayCtx, t_max: f32) -> (u32, [f32; WIDTH]) {
    use std::arch::x86_64::*;
    const _: () = assert!(WIDTH == 8);
    let planes = n.b.as_flattened().as_flattened();
    let load = |at: usize| {
        debug_assert!(at + WIDTH <= planes.len());
        // SAFETY: `at` is a `plane_offsets` offset, `(side·3 + axis)·WIDTH` with side ≤ 1 and
        // axis ≤ 2, so the 8 f32 from it lie within the 48 of `planes`; AVX is enabled here.
        unsafe { _mm256_loadu_ps(planes.as_ptr().add(at)) }
    };
    let slab = |a: usize, o: f32, inv: f32| {
        let (o, inv) = (_mm256_set1_ps(o), _mm256_set1_ps(inv));
        let near = _mm256_mul_ps(_mm256_sub_ps(load(r.near[a]), o), inv);
        let far = _mm256_mul_ps(_mm256_sub_ps(load(r.far[a]), o), inv);
        (near, far)
    };
    let (nx, fx) = slab(0, r.o.x, r.inv.x);
    let (ny, fy) = slab(1, r.o.y, r.inv.y);
    let (nz, fz) = slab(2, r.o.z, r.inv.z);
    let tn = _mm256_max_ps(
        _mm256_max_ps(nx, ny),
        _mm256_max_ps(nz, _mm256_setzero_ps()),
    );
    let tf = _mm256_mul_ps(
        _mm256_min_ps(_mm256_min_ps(fx, fy), fz),
        _mm256_set1_ps(ROBUST),
    );
    let hit = _mm256_cmp_ps::<_CMP_LE_OS>(tn, _mm256_min_ps(tf, _mm256_set1_ps(t_max)));
    let mut t = [0.0f32; WIDTH];
    // SAFETY: `t` holds 8 f32.
    unsafe { _mm256_storeu_ps(t.as_mut_ptr(), tn) };
    (_mm256_movemask_ps(hit) as u32, t)
}

/// Hint the cache to fetch `lines` 64-byte lines from `p` (no-op off x86-64). Never faults.
#[inline(always)]
fn prefetch(p: *const u8, lines: usize) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: prefetch instructions do not access memory architecturally; any address is fine.
    unsafe {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        for l in 0..lines {
            _mm_prefetch(p.wrapping_add(64 * l) as *const i8, _MM_HINT_T0);
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (p, lines);
}

/// The packets of a leaf of `n` slots from slot `first`: each with the slot of its lane 0 and
/// the mask of its lanes that belong to the leaf (a leaf may share its packets with others,
/// see `flatten`, whose lanes are masked).
#[inline(always)]
fn leaf_packets(
    packets: &[Packet],
    first: usize,
    n: usize,
) -> impl Iterator<Item = (&Packet, usize, u32)> {
    let o = first % LANES;
    let base = first - o;
    (0..(o + n).div_ceil(LANES)).map(move |q| {
        let lo = o.saturating_sub(LANES * q);
        let hi = (o + n - LANES * q).min(LANES);
        let valid = ((1 << hi) - 1) & !((1 << lo) - 1);
        (&packets[base / LANES + q], base + LANES * q, valid)
    })
}

/// Sphere or disk test (the slow path of a [`MIXED`] leaf).
#[cold]
#[inline(never)]
fn hit_analytic(g: &PrimGeom, kind: u8, r: &RayCtx, t_max: f32) -> Option<(f32, f32, f32)> {
    let a = Vec3::from(g.p[0]);
    let t = if kind as u32 == KIND_SPHERE {
        Sphere::intersect(a, g.p[1][0], r.o, r.d, t_max)
    } else {
        DiskFrame::intersect(a, Vec3::from(g.p[1]), g.p[2][0], r.o, r.d, t_max)
    }?;
    Some((t, 0.0, 0.0))
}

impl Bvh {
    /// Build over all primitives of `shapes`, in parallel, with the default settings.
    pub fn build(shapes: &[Shape]) -> Bvh {
        Self::build_with(shapes, &BuildParams::default())
    }

    pub fn build_with(shapes: &[Shape], bp: &BuildParams) -> Bvh {
        let all: Vec<(u32, &Shape)> = (0..).zip(shapes).collect();
        Self::build_indexed(&all, bp)
    }

    /// Build over the primitives of the given shapes, each with its id (what hits report as
    /// [`PreliminaryIntersection::shape`]). Primitives are taken as the shapes give them: in
    /// world space, or in object space for an animated shape.
    pub fn build_indexed(shapes: &[(u32, &Shape)], bp: &BuildParams) -> Bvh {
        let bp = BuildParams {
            max_leaf: bp.max_leaf.clamp(1, MAX_LEAF),
            ..*bp
        };
        let prims = gather_prims(shapes);
        assert!(prims.len() < MAX_PRIMS, "more than 2³⁰ primitives");
        let mut refs: Vec<Ref> = prims
            .par_iter()
            .enumerate()
            .map(|(i, p)| Ref::new(prim_bounds(p), i as u32))
            .collect();
        let bounds = refs
            .par_chunks(1 << 14)
            .map(refs_bounds)
            .reduce(|| Aabb::EMPTY, Aabb::union);
        let mut stats = BvhStats {
            primitives: prims.len(),
            ..Default::default()
        };
        if prims.is_empty() {
            return Bvh {
                nodes: Vec::new(),
                packets: Vec::new(),
                ids: Vec::new(),
                kinds: Vec::new(),
                root: (0, 0),
                bounds,
                stats,
            };
        }
        let tree = build_rec(&mut refs, 0, bounds, 0, &bp);
        let kinds: Vec<u8> = refs
            .par_iter()
            .map(|r| prims[r.id() as usize].kind as u8)
            .collect();
        let mut nodes = Vec::with_capacity(refs.len() / 4 + 1);
        let mut slots = LeafSlots {
            leaves: Vec::new(),
            slots: 0,
        };
        let root = flatten(&tree, &mut nodes, 0, &mut stats, &kinds, &mut slots);
        let n_slots = slots.slots.next_multiple_of(LANES);
        // Slot s of the packed arrays: the build-order index of the primitive it holds, or
        // u32::MAX for padding. Filled in one sequential pass over the leaves.
        let mut source = vec![u32::MAX; n_slots];
        for &(first, count, start) in &slots.leaves {
            let start = start as usize;
            for (k, s) in source[start..start + count as usize].iter_mut().enumerate() {
                *s = first + k as u32;
            }
        }
        let prim_at = |s: usize| -> Option<&Prim> {
            let i = *source.get(s)?;
            (i != u32::MAX).then(|| &prims[refs[i as usize].id() as usize])
        };
        // Collected in parallel, so each thread first-touches the pages it fills.
        let packets: Vec<Packet> = (0..n_slots / LANES)
            .into_par_iter()
            .map(|q| {
                let mut pk = Packet::PAD;
                for k in 0..LANES {
                    if let Some(p) = prim_at(LANES * q + k) {
                        pk.set_lane(k, &PrimGeom { p: [p.a, p.b, p.c] });
                    }
                }
                pk
            })
            .collect();
        let ids: Vec<(u32, u32)> = (0..n_slots)
            .into_par_iter()
            .map(|s| prim_at(s).map_or((u32::MAX, u32::MAX), |p| (p.shape, p.index)))
            .collect();
        let kinds: Vec<u8> = (0..n_slots)
            .into_par_iter()
            .map(|s| prim_at(s).map_or(KIND_TRIANGLE as u8, |p| p.kind as u8))
            .collect();
        drop(source);
        stats.sah_cost = sah_cost(&tree, bounds, bp.traversal_cost);
        // Freeing ~N/2 boxed nodes takes a while: do it off the caller's critical path.
        rayon::spawn(move || drop(tree));
        Bvh {
            nodes,
            packets,
            ids,
            kinds,
            root,
            bounds,
            stats,
        }
    }

    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    pub fn stats(&self) -> BvhStats {
        self.stats
    }

    /// Closest hit with `0 < t < t_max` along `ray.o + t ray.d` (the static BVH ignores
    /// `ray.time`).
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<PreliminaryIntersection> {
        let h = self.intersect_raw(ray, t_max)?;
        Some(self.preliminary(&h))
    }

    /// The preliminary intersection of a raw hit: ids and the triangle's cached vertices.
    #[inline(always)]
    pub(crate) fn preliminary(&self, h: &RawHit) -> PreliminaryIntersection {
        let slot = h.slot as usize;
        let (shape, prim) = self.ids[slot];
        PreliminaryIntersection {
            t: h.t,
            b1: h.b1,
            b2: h.b2,
            shape,
            prim,
            tri: self.packets[slot / LANES]
                .lane(slot % LANES)
                .p
                .map(Vec3::from),
        }
    }

    /// The closest hit as traversal leaves it (distance, barycentrics, slot): small enough to
    /// come back in registers, so the caller builds the [`PreliminaryIntersection`] inline.
    #[inline]
    pub(crate) fn intersect_raw(&self, ray: &Ray, t_max: f32) -> Option<RawHit> {
        // A non-finite ray hits nothing (its box tests would be NaN).
        if self.ids.is_empty() || !ray.is_finite() || t_max.is_nan() {
            return None;
        }
        let r = RayCtx::new(ray.o, ray.d);
        if !r.hit_box(&self.bounds, t_max) {
            return None;
        }
        let (found, hit) = self.traverse::<false>(&r, t_max);
        found.then_some(hit)
    }

    /// Any hit with `0 < t < t_max` along `ray.o + t ray.d`.
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        if self.ids.is_empty() || !ray.is_finite() || t_max.is_nan() {
            return false;
        }
        let r = RayCtx::new(ray.o, ray.d);
        if !r.hit_box(&self.bounds, t_max) {
            return false;
        }
        self.traverse::<true>(&r, t_max).0
    }

    /// The traversal loop. `ANY`: return at the first hit (shadow rays).
    #[inline(always)]
    fn traverse<const ANY: bool>(&self, r: &RayCtx, t_max: f32) -> (bool, RawHit) {
        // Not zero-initialised: only entries below `sp` are ever read.
        let mut stack = [const { MaybeUninit::<(u32, u32, f32)>::uninit() }; STACK];
        let mut sp = 0usize;
        let (mut index, mut count) = self.root;
        let mut closest = t_max;
        // Boxes are culled against a slightly enlarged closest distance: their entry distance
        // is rounded differently from a triangle's t, and a primitive a few ulps nearer than
        // the current hit (e.g. in a coplanar stack) must not be skipped.
        let mut cull = t_max * ROBUST;
        let mut hit = RawHit {
            t: t_max,
            b1: 0.0,
            b2: 0.0,
            slot: u32::MAX,
        };
        let mut found = false;
        let nodes = self.nodes.as_slice();
        let packets = self.packets.as_slice();
        loop {
            if count == 0 {
                let n = &nodes[index as usize];
                let (mask, tn) = test_children(n, r, cull);
                if mask != 0 {
                    let k = mask.trailing_zeros() as usize;
                    if mask & (mask - 1) == 0 {
                        (index, count) = (n.index[k], n.count[k]);
                        continue;
                    }
                    // Several hits: push them farthest first, continue with the nearest. Their
                    // data is prefetched first so that the cache misses overlap (+4 % on
                    // incoherent rays, −2 % on coherent ones, measured).
                    let mut bits = mask;
                    while bits != 0 {
                        let k = bits.trailing_zeros() as usize;
                        bits &= bits - 1;
                        if n.count[k] == 0 {
                            prefetch(
                                nodes.as_ptr().wrapping_add(n.index[k] as usize) as *const u8,
                                2,
                            );
                        } else {
                            prefetch(
                                packets.as_ptr().wrapping_add(n.index[k] as usize / LANES)
                                    as *const u8,
                                3,
                            );
                        }
                    }
                    if ANY {
                        // Any hit ends a shadow ray: no order to keep, so the children are
                        // pushed as they come, the last hit one visited next.
                        let mut bits = mask;
                        loop {
                            let k = bits.trailing_zeros() as usize;
                            bits &= bits - 1;
                            if bits == 0 {
                                (index, count) = (n.index[k], n.count[k]);
                                break;
                            }
                            stack[sp].write((n.index[k], n.count[k], tn[k]));
                            sp += 1;
                        }
                        continue;
                    }
                    let mut c = [(0.0f32, 0u32, 0u32); WIDTH];
                    let mut m = 0;
                    let mut bits = mask;
                    while bits != 0 {
                        let k = bits.trailing_zeros() as usize;
                        bits &= bits - 1;
                        let e = (tn[k], n.index[k], n.count[k]);
                        // Insertion sort, descending distance.
                        let mut j = m;
                        while j > 0 && c[j - 1].0 < e.0 {
                            c[j] = c[j - 1];
                            j -= 1;
                        }
                        c[j] = e;
                        m += 1;
                    }
                    for e in &c[..m - 1] {
                        stack[sp].write((e.1, e.2, e.0));
                        sp += 1;
                    }
                    (index, count) = (c[m - 1].1, c[m - 1].2);
                    continue;
                }
            } else {
                let first = index as usize;
                let n = (count & !(MIXED | SPHERES)) as usize;
                // Each hit in slot order, as a scalar loop over the slots would find them.
                macro_rules! accept {
                    ($slot:expr, $h:expr) => {
                        if let Some((t, b1, b2)) = $h {
                            let slot = $slot;
                            // The ids are read once traversal ends: start fetching them now.
                            prefetch(self.ids.as_ptr().wrapping_add(slot) as *const u8, 1);
                            closest = t;
                            cull = t * ROBUST;
                            found = true;
                            hit = RawHit {
                                t,
                                b1,
                                b2,
                                slot: slot as u32,
                            };
                            if ANY {
                                return (true, hit);
                            }
                        }
                    };
                }
                if count & MIXED == 0 {
                    for (pk, slot0, valid) in leaf_packets(packets, first, n) {
                        let quad = r.tri.prefilter4(&pk.p, closest, valid);
                        let mut lanes = quad.candidates | quad.exact_zero;
                        while lanes != 0 {
                            let k = lanes.trailing_zeros() as usize;
                            lanes &= lanes - 1;
                            let g = || pk.lane(k).p;
                            let h = if quad.exact_zero & (1 << k) != 0 {
                                let g = g();
                                r.tri.intersect(&g[0], &g[1], &g[2], closest)
                            } else {
                                r.tri.finish4(&quad, k, closest, g)
                            };
                            accept!(slot0 + k, h);
                        }
                    }
                } else if count & SPHERES != 0 {
                    // Spheres, 4 at a time (the roots of `Sphere::intersect`, lane by lane),
                    // each root then chosen in slot order against the current closest hit, as
                    // the scalar loop would.
                    for (pk, slot0, valid) in leaf_packets(packets, first, n) {
                        let (meets, t0, t1) = Sphere::roots4(pk.p[0], pk.p[1][0], r.o, r.d);
                        let mut lanes = meets & valid;
                        while lanes != 0 {
                            let k = lanes.trailing_zeros() as usize;
                            lanes &= lanes - 1;
                            let h = Sphere::nearest_root(t0[k], t1[k], closest);
                            accept!(slot0 + k, h.map(|t| (t, 0.0, 0.0)));
                        }
                    }
                } else {
                    for slot in first..first + n {
                        let g = packets[slot / LANES].lane(slot % LANES);
                        let kind = self.kinds[slot];
                        let h = if kind as u32 == KIND_TRIANGLE {
                            r.tri.intersect(&g.p[0], &g.p[1], &g.p[2], closest)
                        } else {
                            hit_analytic(&g, kind, r, closest)
                        };
                        accept!(slot, h);
                    }
                }
            }
            // Pop the next node that may still hold a closer hit.
            loop {
                if sp == 0 {
                    return (found, hit);
                }
                sp -= 1;
                // SAFETY: entries below `sp` were written before `sp` was raised past them.
                let (i, c, t) = unsafe { stack[sp].assume_init() };
                if t <= cull {
                    (index, count) = (i, c);
                    break;
                }
            }
        }
    }
}

#[cfg(test)]
mod node_tests {
    use super::*;
    use crate::sampling::Rng;

    /// The AVX node test (where this build has it) gives every mask bit and entry distance of
    /// the four-wide one, on random boxes (some empty, some degenerate, some behind the ray)
    /// and rays with zero, tiny and huge direction components.
    #[test]
    fn node_test_is_the_same_at_any_width() {
        let mut rng = Rng::from_u64(7);
        let mut f = |s: f32| (rng.next_1d() * 2.0 - 1.0) * s;
        let mut hits = 0;
        for case in 0..20_000 {
            let mut n = EMPTY_NODE;
            for k in 0..WIDTH {
                if case % 7 == 0 && k % 3 == 0 {
                    continue; // an empty slot
                }
                for a in 0..3 {
                    let (c, e) = (f(4.0), f(1.0).abs() * if k == 5 { 0.0 } else { 1.0 });
                    n.b[0][a][k] = c - e;
                    n.b[1][a][k] = c + e;
                }
            }
            let o = Vec3::new(f(6.0), f(6.0), f(6.0));
            // Mostly aimed near a child's centre, so that a fair share of boxes is hit.
            let k = case % WIDTH;
            let c = Vec3::from_array(std::array::from_fn(|a| n.b[0][a][k] + n.b[1][a][k])) * 0.5;
            let aim = if c.is_finite() && case % 3 != 0 {
                c - o
            } else {
                Vec3::ZERO
            };
            let mut d = aim + Vec3::new(f(0.3), f(0.3), f(0.3));
            match case % 5 {
                0 => d.x = 0.0,
                1 => d.y = 1e-30,
                2 => d.z = -1e30,
                _ => {}
            }
            let r = RayCtx::new(o, d);
            let t_max = if case % 4 == 0 {
                f32::MAX
            } else {
                f(24.0).abs()
            };
            let (m4, t4) = test_children_sse(&n, &r, t_max);
            let (m, t) = test_children(&n, &r, t_max);
            assert_eq!(m, m4, "case {case}");
            for k in 0..WIDTH {
                assert_eq!(t[k].to_bits(), t4[k].to_bits(), "case {case}, child {k}");
            }
            hits += m.count_ones();
        }
        // Not vacuous: a fair share of boxes is hit, and not all.
        assert!((2_000..120_000).contains(&hits), "{hits} hits");
    }
}
