//! Neighbour search: a kd-tree whose nodes carry the largest smoothing length below them.
//!
//! Two queries are needed:
//! - *gather*: all j with |r_i − r_j| < R (the density sum of particle i, R ≈ 2h_i);
//! - *symmetric*: all j with |r_ij| < 2 max(h_i, h_j), the pairs that exert forces on each
//!   other, so that i lists j exactly when j lists i (momentum conservation).
//!
//! The tree is rebuilt from the current positions, which costs O(N log N); a query costs
//! O(log N + k). Smoothing lengths that vary by orders of magnitude across a disc are handled
//! because each node's pruning radius uses the node's own largest h. Results come out in the
//! tree's traversal order, which depends only on the positions: sums over them are therefore
//! identical whatever the number of threads.

use crate::Vector;
use crate::boundary::Domain;
use crate::particles::Renumbering;
use rayon::prelude::*;

/// Particles per leaf (at most; a leaf holds 4 to 8).
const LEAF_SIZE: usize = 8;

/// `LEFT_PACK[m]` lists the set bits of the `LEAF_SIZE`-bit mask m in increasing order
/// (the rest of the row is zero): the slots a leaf keeps, packed to the front.
const LEFT_PACK: [[u8; LEAF_SIZE]; 1 << LEAF_SIZE] = {
    let mut table = [[0u8; LEAF_SIZE]; 1 << LEAF_SIZE];
    let mut mask = 0;
    while mask < 1 << LEAF_SIZE {
        let (mut len, mut bit) = (0, 0);
        while bit < LEAF_SIZE {
            if mask & (1 << bit) != 0 {
                table[mask][len] = bit as u8;
                len += 1;
            }
            bit += 1;
        }
        mask += 1;
    }
    table
};

#[derive(Debug, Clone)]
struct Node<const D: usize> {
    lo: Vector<D>,
    hi: Vector<D>,
    h_max: f64,
    /// Bounding box of the particles' supports, the balls of radius 2h_j: a point outside
    /// it is reached by no particle of the node.
    reach_lo: Vector<D>,
    reach_hi: Vector<D>,
    start: u32,
    end: u32,
    /// Index of the first child; the second is `right`. Zero for a leaf.
    left: u32,
    right: u32,
}

/// Number of nodes of the subtree over `count` particles: a node over more than
/// `LEAF_SIZE` particles splits them at the median, count/2 to the left.
fn subtree_size(count: usize) -> usize {
    if count > LEAF_SIZE {
        1 + subtree_size(count / 2) + subtree_size(count - count / 2)
    } else {
        1
    }
}

/// Subtrees over fewer particles than this are built on one thread.
const PARALLEL_BUILD_MIN: usize = 4096;

/// Builds the subtree over `order` (the particles of slots `start..start + order.len()`)
/// into `nodes`, its first node being node `id`.
fn build_into<const D: usize>(
    nodes: &mut [Node<D>],
    order: &mut [u32],
    position: &[Vector<D>],
    id: u32,
    start: usize,
) {
    let mut lo = Vector::<D>::repeat(f64::INFINITY);
    let mut hi = Vector::<D>::repeat(f64::NEG_INFINITY);
    for &p in order.iter() {
        let x = &position[p as usize];
        lo = lo.inf(x);
        hi = hi.sup(x);
    }
    let count = order.len();
    let (head, children) = nodes.split_at_mut(1);
    head[0] = Node {
        lo,
        hi,
        h_max: 0.0,
        reach_lo: lo,
        reach_hi: hi,
        start: start as u32,
        end: (start + count) as u32,
        left: 0,
        right: 0,
    };
    if count <= LEAF_SIZE {
        return;
    }
    let axis = (hi - lo).imax();
    let mid = count / 2;
    // Ties broken by index: the split is a pure function of the positions.
    order.select_nth_unstable_by(mid, |&a, &b| {
        position[a as usize][axis]
            .total_cmp(&position[b as usize][axis])
            .then(a.cmp(&b))
    });
    let left_size = subtree_size(mid);
    let (left_id, right_id) = (id + 1, id + 1 + left_size as u32);
    head[0].left = left_id;
    head[0].right = right_id;
    let (left_nodes, right_nodes) = children.split_at_mut(left_size);
    let (left_order, right_order) = order.split_at_mut(mid);
    let mut left = || build_into(left_nodes, left_order, position, left_id, start);
    let mut right = || build_into(right_nodes, right_order, position, right_id, start + mid);
    if count >= PARALLEL_BUILD_MIN {
        rayon::join(left, right);
    } else {
        left();
        right();
    }
}

/// Refits the subtree whose nodes are `nodes` (its root first, in the depth-first layout of
/// [`build_into`]) over the slots of `order`, whose positions go to `axes` and whose
/// recorded smoothing lengths are `h`: each leaf's box and reach box from its particles,
/// each inner node's from its children's; the halves of a subtree over at least
/// `PARALLEL_BUILD_MIN` particles on two threads.
fn refit_into<const D: usize>(
    nodes: &mut [Node<D>],
    axes: [&mut [f64]; D],
    order: &[u32],
    h: &[f64],
    position: &[Vector<D>],
) {
    let (head, children) = nodes.split_at_mut(1);
    let node = &mut head[0];
    if node.left == 0 {
        let mut axes = axes;
        let mut lo = Vector::<D>::repeat(f64::INFINITY);
        let mut hi = Vector::<D>::repeat(f64::NEG_INFINITY);
        let mut rlo = lo;
        let mut rhi = hi;
        let mut h_max: f64 = 0.0;
        for (k, &p) in order.iter().enumerate() {
            let x = position[p as usize];
            for (a, axis) in axes.iter_mut().enumerate() {
                axis[k] = x[a];
            }
            lo = lo.inf(&x);
            hi = hi.sup(&x);
            let r = Vector::<D>::repeat(2.0 * h[k]);
            rlo = rlo.inf(&(x - r));
            rhi = rhi.sup(&(x + r));
            h_max = h_max.max(h[k]);
        }
        (node.lo, node.hi, node.reach_lo, node.reach_hi, node.h_max) = (lo, hi, rlo, rhi, h_max);
        return;
    }
    let left_size = (node.right - node.left) as usize;
    let (left_nodes, right_nodes) = children.split_at_mut(left_size);
    // The left child's slots come first (its particle count is its own: accretion may have
    // taken some since the build).
    let mid = (left_nodes[0].end - left_nodes[0].start) as usize;
    let mut left_axes: [&mut [f64]; D] = std::array::from_fn(|_| Default::default());
    let mut right_axes: [&mut [f64]; D] = std::array::from_fn(|_| Default::default());
    for (a, axis) in axes.into_iter().enumerate() {
        (left_axes[a], right_axes[a]) = axis.split_at_mut(mid);
    }
    let (left_order, right_order) = order.split_at(mid);
    let (left_h, right_h) = h.split_at(mid);
    let left = || refit_into(left_nodes, left_axes, left_order, left_h, position);
    let right = || refit_into(right_nodes, right_axes, right_order, right_h, position);
    if order.len() >= PARALLEL_BUILD_MIN {
        rayon::join(left, right);
    } else {
        left();
        right();
    }
    let (a, b) = (&left_nodes[0], &right_nodes[0]);
    node.lo = a.lo.inf(&b.lo);
    node.hi = a.hi.sup(&b.hi);
    node.h_max = a.h_max.max(b.h_max);
    node.reach_lo = a.reach_lo.inf(&b.reach_lo);
    node.reach_hi = a.reach_hi.sup(&b.reach_hi);
}

/// Appends to every particle's list (`lists[i]` is particle i's, holding its sifted gather)
/// the particles j with R_i ≤ |r_ij| < 2h_j, R_i being the radius of i's gather: what
/// [`Tree::reaching_beyond`] returns, in the same order (by tree slot), found from the
/// gathers themselves when every particle has just made one (see [`sift_gather`]).
/// `batches` hold the pairs (i, j), in any number of batches and any order, each pair once.
///
/// In parallel, and in two passes that each touch a pair once: every batch files its pairs
/// by the run of `lists_per_task` consecutive lists their i falls in (a counting sort),
/// then every run of lists takes its pairs from each batch and sorts each list's new tail by
/// slot. The slots are distinct, so the order is that of the slots whatever the batches'.
pub fn append_reaching<const D: usize>(
    tree: &Tree<D>,
    batches: &[Vec<(u32, u32)>],
    lists: &mut [Vec<u32>],
    lists_per_task: usize,
) {
    assert!(lists_per_task > 0, "runs of at least one list");
    let runs = lists.len().div_ceil(lists_per_task);
    let run_of = |i: u32| i as usize / lists_per_task;
    // Per batch: its pairs ordered by run, and where each run's pairs start.
    let filed: Vec<_> = batches
        .par_iter()
        .map(|pairs| {
            let mut start = vec![0u32; runs + 1];
            for &(i, _) in pairs {
                start[run_of(i) + 1] += 1;
            }
            for run in 0..runs {
                start[run + 1] += start[run];
            }
            let mut next = start.clone();
            let mut by_run = vec![(0, 0); pairs.len()];
            for &(i, j) in pairs {
                let at = &mut next[run_of(i)];
                by_run[*at as usize] = (i, j);
                *at += 1;
            }
            (by_run, start)
        })
        .collect();
    lists
        .par_chunks_mut(lists_per_task)
        .enumerate()
        .for_each(|(run, lists)| {
            let first = run * lists_per_task;
            let sifted: Vec<usize> = lists.iter().map(Vec::len).collect();
            for (by_run, start) in &filed {
                for &(i, j) in &by_run[start[run] as usize..start[run + 1] as usize] {
                    lists[i as usize - first].push(j);
                }
            }
            for (list, &from) in lists.iter_mut().zip(&sifted) {
                list[from..].sort_unstable_by_key(|&j| tree.slot_of[j as usize]);
            }
        });
}

/// Where [`sift_gather`] records the pairs beyond the other particles' gathers.
pub struct ReachedPairs<'a> {
    /// Every particle's gather radius R_j (> 2h_j).
    pub radius: &'a [f64],
    /// The pairs (j, i) found, appended.
    pub pairs: &'a mut Vec<(u32, u32)>,
}

/// Where i's gather (every j with r_ij < R_i, in slot order, i among them) becomes i's
/// neighbour list: keeps, in place and in order, the j ≠ i with r_ij < 2 max(h_i, h_j),
/// the symmetric neighbours the gather holds (the others reach i from beyond R_i, and are
/// found by [`Tree::reaching_beyond`]).
///
/// With `reached` given, it also appends to `reached.pairs` the (j, i) with
/// R_j ≤ r_ij < 2h_i: the particles i reaches from beyond their own gathers. Such a pair,
/// r_ij < 2h_i < R_i, is in i's gather, so when every particle has just gathered, these
/// pairs, filed by [`append_reaching`], are every reaching set: the tree need not be
/// walked again. They pass `reaching_beyond`'s own test, on the same squared distance
/// (x_i − x_j summed over axes in order, whose square is that of x_j − x_i) against the
/// same R_j² and (2h_i)², so the sets are the walk's to the last particle. Open space only
/// (a periodic box's nearest image is not the walk's image).
pub fn sift_gather<const D: usize>(
    domain: &Domain<D>,
    position: &[Vector<D>],
    smoothing_length: &[f64],
    i: usize,
    gather: &mut Vec<u32>,
    reached: Option<ReachedPairs<'_>>,
) {
    let xi = position[i];
    let hi = smoothing_length[i];
    let keep = |j: u32, r2: f64| {
        // max(h_i, h_j) as a compare and a select: the smoothing lengths are finite, so
        // `f64::max`'s care for NaN is not needed. (With the open-space distance below:
        // the 2D bench's lists phase −3 to −5 %, in two sets of interleaved runs.)
        let hj = smoothing_length[j as usize];
        let reach = 2.0 * if hj > hi { hj } else { hi };
        (j as usize != i) & (r2 < reach * reach)
    };
    match reached {
        None => retain_unbranched(gather, |j| {
            keep(
                j,
                domain.separation(&position[j as usize], &xi).norm_squared(),
            )
        }),
        Some(ReachedPairs { radius, pairs }) => {
            assert!(domain.period.is_none(), "reaching pairs in a periodic box");
            // (2h_i)² as `Tree::refresh_h_max` computes it.
            let reach_i = 2.0 * hi;
            let reach_sq_i = reach_i * reach_i;
            retain_unbranched(gather, |j| {
                // x_j − x_i, as `Domain::separation` takes it in open space.
                let r2 = (position[j as usize] - xi).norm_squared();
                let r = radius[j as usize];
                // All three tests taken (`&`, not `&&`): the one branch is on their rare
                // conjunction, not on r2 < (2h_i)², which is a coin toss.
                if (j as usize != i) & (r2 >= r * r) & (r2 < reach_sq_i) {
                    pairs.push((j, i as u32));
                }
                keep(j, r2)
            })
        }
    }
}

/// Asks the processor to bring the first cache lines of `list` in (a hint, no effect on results).
#[inline]
pub fn prefetch<T>(list: &[T]) {
    #[cfg(target_arch = "x86_64")]
    prefetch_lines::<{ std::arch::x86_64::_MM_HINT_T0 }, T>(list);
}

/// [`prefetch`] for a list about to be overwritten (the cache lines fetched for ownership).
#[inline]
pub fn prefetch_for_write<T>(list: &[T]) {
    #[cfg(target_arch = "x86_64")]
    prefetch_lines::<{ std::arch::x86_64::_MM_HINT_ET0 }, T>(list);
}

/// Prefetches the cache lines of `list`'s first 512 bytes with the given hint.
#[cfg(target_arch = "x86_64")]
#[inline]
fn prefetch_lines<const HINT: i32, T>(list: &[T]) {
    let bytes = std::mem::size_of_val(list).min(512);
    let start = list.as_ptr() as *const i8;
    for offset in (0..bytes).step_by(64) {
        // SAFETY: a prefetch never faults; the address lies inside `list`.
        unsafe { std::arch::x86_64::_mm_prefetch::<HINT>(start.add(offset)) };
    }
}

/// `list.retain(keep)` without a branch per element: each element is written to the next
/// free slot and the slot advanced by the test's outcome. A neighbour candidate passes the
/// symmetric-list test three times in four, at random, and `retain`'s branch on it was a
/// tenth of the 3D bench (perf).
fn retain_unbranched(list: &mut Vec<u32>, mut keep: impl FnMut(u32) -> bool) {
    let mut len = 0;
    for k in 0..list.len() {
        let j = list[k];
        list[len] = j;
        len += usize::from(keep(j));
    }
    list.truncate(len);
}

/// A kd-tree over particle positions.
#[derive(Debug, Clone)]
pub struct Tree<const D: usize> {
    nodes: Vec<Node<D>>,
    order: Vec<u32>,
    /// Positions copied in tree order one axis at a time, followed by `LEAF_SIZE` slots of
    /// padding: a walk reads leaves from contiguous memory, and a leaf's distances are
    /// computed as one vector operation per axis over `LEAF_SIZE` slots (those past the
    /// leaf's end masked out).
    sorted_axes: [Vec<f64>; D],
    /// Smoothing lengths in tree order.
    sorted_h: Vec<f64>,
    /// (2h_j)² in tree order, padded like `sorted_axes`.
    sorted_reach_sq: Vec<f64>,
    /// The leaf node holding each particle (indexed by particle).
    leaf_of: Vec<u32>,
    /// Each particle's slot (indexed by particle): the inverse of `order`.
    slot_of: Vec<u32>,
    /// Each node's parent (the root's is itself), for raising h_max and the reach boxes
    /// from a leaf up ([`Tree::raise_smoothing_lengths`]).
    parent: Vec<u32>,
}

impl<const D: usize> Default for Tree<D> {
    /// The empty tree.
    fn default() -> Self {
        Tree {
            nodes: Vec::new(),
            order: Vec::new(),
            sorted_axes: std::array::from_fn(|_| Vec::new()),
            sorted_h: Vec::new(),
            sorted_reach_sq: Vec::new(),
            leaf_of: Vec::new(),
            slot_of: Vec::new(),
            parent: Vec::new(),
        }
    }
}

impl<const D: usize> Tree<D> {
    /// Builds the tree over `position`, with node h_max taken from `smoothing_length`.
    ///
    /// Nodes are numbered in depth-first order, left first: node `id`'s left child is
    /// `id + 1` and its right child follows the left subtree, whose size depends only on its
    /// particle count. So the two halves of a large node are built in parallel into their
    /// own parts of the node array, and the tree is the same whatever the thread count.
    pub fn build(position: &[Vector<D>], smoothing_length: &[f64]) -> Self {
        let n = position.len();
        let mut tree = Tree {
            order: (0..n as u32).collect(),
            ..Tree::default()
        };
        if n > 0 {
            let zero = Vector::<D>::zeros();
            let blank = Node {
                lo: zero,
                hi: zero,
                h_max: 0.0,
                reach_lo: zero,
                reach_hi: zero,
                start: 0,
                end: 0,
                left: 0,
                right: 0,
            };
            tree.nodes = vec![blank; subtree_size(n)];
            build_into(&mut tree.nodes, &mut tree.order, position, 0, 0);
            tree.index_leaves();
            // The positions in tree order, h_max and the reach boxes (the boxes again, the
            // same minima and maxima as the build's).
            tree.refit(position, smoothing_length);
        }
        tree
    }

    /// Fills `leaf_of` and `slot_of` from the topology.
    fn index_leaves(&mut self) {
        self.slot_of = vec![0; self.order.len()];
        for (k, &p) in self.order.iter().enumerate() {
            self.slot_of[p as usize] = k as u32;
        }
        self.leaf_of = vec![0; self.order.len()];
        self.parent = vec![0; self.nodes.len()];
        for (id, node) in self.nodes.iter().enumerate() {
            if node.left != 0 {
                self.parent[node.left as usize] = id as u32;
                self.parent[node.right as usize] = id as u32;
            }
            if node.left == 0 {
                for k in node.start as usize..node.end as usize {
                    self.leaf_of[self.order[k] as usize] = id as u32;
                }
            }
        }
    }

    /// The leaf node that holds particle `i` (its identity as a group of neighbours in
    /// space, for [`Tree::leaves_near`] and [`Tree::leaves_reaching`]).
    pub fn leaf_of(&self, i: usize) -> u32 {
        self.leaf_of[i]
    }

    /// The node `up` levels above the leaf that holds particle `i` (the root if the tree is
    /// shallower): a coarser group of neighbours in space.
    pub fn ancestor_of(&self, i: usize, up: u32) -> u32 {
        let mut id = self.leaf_of[i];
        for _ in 0..up {
            id = self.parent[id as usize];
        }
        id
    }

    /// Recomputes every node's bounding box from the current positions and its largest
    /// smoothing length, keeping the tree's topology. Queries stay exact (every box bounds
    /// its particles); only the tree's quality decays as particles move, so the caller
    /// rebuilds it from time to time.
    pub fn refit(&mut self, position: &[Vector<D>], smoothing_length: &[f64]) {
        self.record_smoothing_lengths(smoothing_length);
        self.refit_positions(position);
    }

    /// [`Tree::refit`] with the smoothing lengths on record (those of the last build,
    /// refresh or raise): the positions copied in tree order, every bounding box, and every
    /// h_max and reach box (of the balls of radius 2h_j about the new positions), in one
    /// pass over the leaves, the two halves of a large node on two threads (each node's
    /// boxes are minima and maxima, exact in any order, so the tree is the same whatever the
    /// thread count). A step calls [`Tree::raise_smoothing_lengths`] after its density solve.
    pub fn refit_positions(&mut self, position: &[Vector<D>]) {
        let n = self.order.len();
        if self.nodes.is_empty() {
            return;
        }
        for axis in &mut self.sorted_axes {
            // (Sized, with the padding, on the first refit of a tree from its topology.)
            axis.resize(n, 0.0);
            axis.extend([f64::INFINITY; LEAF_SIZE]);
        }
        let axes: [&mut [f64]; D] = {
            let mut it = self.sorted_axes.iter_mut();
            std::array::from_fn(|_| &mut it.next().expect("D axes")[..n])
        };
        refit_into(
            &mut self.nodes,
            axes,
            &self.order,
            &self.sorted_h[..n],
            position,
        );
    }

    /// The position of the particle in tree slot `k`.
    #[inline]
    fn sorted_position(&self, k: usize) -> Vector<D> {
        Vector::<D>::from_fn(|a, _| self.sorted_axes[a][k])
    }

    /// Recomputes h_max and the reach boxes from `sorted_h`, children before parents.
    fn refresh_reach(&mut self) {
        for k in (0..self.nodes.len()).rev() {
            let (left, right) = (self.nodes[k].left as usize, self.nodes[k].right as usize);
            let (h, rlo, rhi) = if left == 0 {
                let node = &self.nodes[k];
                let mut rlo = Vector::<D>::repeat(f64::INFINITY);
                let mut rhi = Vector::<D>::repeat(f64::NEG_INFINITY);
                let mut h: f64 = 0.0;
                for k in node.start as usize..node.end as usize {
                    let x = &self.sorted_position(k);
                    let r = Vector::<D>::repeat(2.0 * self.sorted_h[k]);
                    rlo = rlo.inf(&(x - r));
                    rhi = rhi.sup(&(x + r));
                    h = h.max(self.sorted_h[k]);
                }
                (h, rlo, rhi)
            } else {
                let (a, b) = (&self.nodes[left], &self.nodes[right]);
                (
                    a.h_max.max(b.h_max),
                    a.reach_lo.inf(&b.reach_lo),
                    a.reach_hi.sup(&b.reach_hi),
                )
            };
            let node = &mut self.nodes[k];
            node.h_max = h;
            node.reach_lo = rlo;
            node.reach_hi = rhi;
        }
    }

    /// Appends, in slot order, the particles of leaf `node` for which `keep(d2, slot)`
    /// holds, d2 being the squared distance from `x` (summed over axes in order, as
    /// nalgebra's `norm_squared` does, so it is the same number to the last bit). The
    /// distances and tests of the whole leaf are computed at once (vector instructions), and
    /// the kept slots packed to the list's end through [`LEFT_PACK`]: no branch depends on
    /// which particles pass, which is a coin toss the processor cannot predict.
    #[inline(always)]
    fn push_leaf(
        &self,
        node: &Node<D>,
        x: &Vector<D>,
        out: &mut Vec<u32>,
        keep: impl Fn(f64, f64) -> bool,
    ) {
        let start = node.start as usize;
        let count = node.end as usize - start;
        let mut d2 = [0.0; LEAF_SIZE];
        for (a, axis) in self.sorted_axes.iter().enumerate() {
            let coordinate: &[f64; LEAF_SIZE] = axis[start..start + LEAF_SIZE]
                .try_into()
                .expect("axes are padded by a leaf");
            for s in 0..LEAF_SIZE {
                let d = coordinate[s] - x[a];
                d2[s] = if a == 0 { d * d } else { d2[s] + d * d };
            }
        }
        let reach_sq: &[f64; LEAF_SIZE] = self.sorted_reach_sq[start..start + LEAF_SIZE]
            .try_into()
            .expect("reaches are padded by a leaf");
        let mut mask = 0usize;
        for s in 0..LEAF_SIZE {
            mask |= usize::from(keep(d2[s], reach_sq[s])) << s;
        }
        mask &= (1 << count) - 1;
        let base = out.len();
        out.resize(base + LEAF_SIZE, 0);
        let slots = &mut out[base..base + LEAF_SIZE];
        for (slot, &s) in slots.iter_mut().zip(&LEFT_PACK[mask]) {
            *slot = self.order[start + s as usize];
        }
        out.truncate(base + mask.count_ones() as usize);
    }

    fn outside_reach(node: &Node<D>, x: &Vector<D>) -> bool {
        (0..D).any(|a| x[a] < node.reach_lo[a] || x[a] > node.reach_hi[a])
    }

    /// Takes the particles that `new_index` maps to `u32::MAX` out of the tree and
    /// renumbers the rest (`new_index[old]` is the new index; `renumbering` is the same
    /// map, applied to the per-particle arrays), keeping the topology: each removed
    /// particle's slot leaves its leaf and the slots after it move down by one, so the
    /// survivors keep their slot order and with it the order of every neighbour sum. The
    /// boxes are left as they were: they still bound what they hold (a leaf may be left
    /// empty, and holds nothing a query could find), and the next refit tightens them.
    pub fn remove_particles(&mut self, new_index: &[u32], renumbering: &Renumbering) {
        let slots = self.order.len();
        // removed_before[k]: removed particles in the slots below k.
        let mut removed_before = Vec::with_capacity(slots + 1);
        let mut kept = Vec::with_capacity(slots);
        let mut count = 0u32;
        for &p in &self.order {
            removed_before.push(count);
            let keep = new_index[p as usize] != u32::MAX;
            kept.push(keep);
            count += u32::from(!keep);
        }
        removed_before.push(count);
        for node in &mut self.nodes {
            node.start -= removed_before[node.start as usize];
            node.end -= removed_before[node.end as usize];
        }
        // The slot arrays lose the removed slots (their padding beyond `slots` stays).
        let retain_slots = |values: &mut Vec<f64>| {
            let mut k = 0;
            values.retain(|_| {
                k += 1;
                k > slots || kept[k - 1]
            });
        };
        for axis in &mut self.sorted_axes {
            retain_slots(axis);
        }
        retain_slots(&mut self.sorted_h);
        retain_slots(&mut self.sorted_reach_sq);
        self.order.retain_mut(|p| {
            *p = new_index[*p as usize];
            *p != u32::MAX
        });
        renumbering.apply(&mut self.leaf_of);
        renumbering.apply(&mut self.slot_of);
        for slot in &mut self.slot_of {
            *slot -= removed_before[*slot as usize];
        }
    }

    /// The tree's topology: the particle order and, per node, (start, end, left, right).
    /// With the current positions and smoothing lengths it determines the tree completely
    /// (boxes are recomputed by [`Tree::refit`]), so a checkpoint can restore it exactly.
    pub fn topology(&self) -> (Vec<u32>, Vec<[u32; 4]>) {
        let links = self
            .nodes
            .iter()
            .map(|n| [n.start, n.end, n.left, n.right])
            .collect();
        (self.order.clone(), links)
    }

    /// Rebuilds a tree from its [`Tree::topology`], refitted to `position` and
    /// `smoothing_length`. `None` if the topology does not fit the particle count.
    pub fn from_topology(
        order: Vec<u32>,
        links: &[[u32; 4]],
        position: &[Vector<D>],
        smoothing_length: &[f64],
    ) -> Option<Self> {
        let n = position.len();
        let nodes_ok = links.iter().all(|l| {
            l[0] <= l[1]
                && l[1] as usize <= n
                && (l[2] != 0 || (l[1] - l[0]) as usize <= LEAF_SIZE)
                && (l[2] as usize) < links.len().max(1)
                && (l[3] as usize) < links.len().max(1)
        });
        if order.len() != n || order.iter().any(|&p| p as usize >= n) || !nodes_ok {
            return None;
        }
        let zero = Vector::<D>::zeros();
        let nodes = links
            .iter()
            .map(|l| Node {
                lo: zero,
                hi: zero,
                h_max: 0.0,
                reach_lo: zero,
                reach_hi: zero,
                start: l[0],
                end: l[1],
                left: l[2],
                right: l[3],
            })
            .collect();
        let mut tree = Tree {
            nodes,
            order,
            ..Tree::default()
        };
        if !tree.nodes.is_empty() {
            tree.index_leaves();
            tree.refit(position, smoothing_length);
        }
        Some(tree)
    }

    /// Particle indices in tree order: neighbours in space are neighbours in this list.
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    /// The number of nodes (leaf ids, as [`Tree::leaf_of`] gives them, are below it).
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// True before the first build.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Recomputes every node's largest smoothing length and reach box after the smoothing
    /// lengths changed (every one of them, or most: see [`Tree::raise_smoothing_lengths`]
    /// for a few).
    pub fn refresh_h_max(&mut self, smoothing_length: &[f64]) {
        self.record_smoothing_lengths(smoothing_length);
        self.refresh_reach();
    }

    /// Takes `smoothing_length` into `sorted_h` and `sorted_reach_sq` (tree order).
    fn record_smoothing_lengths(&mut self, smoothing_length: &[f64]) {
        self.sorted_h.clear();
        self.sorted_h
            .extend(self.order.iter().map(|&p| smoothing_length[p as usize]));
        self.sorted_reach_sq.clear();
        self.sorted_reach_sq.extend(self.sorted_h.iter().map(|&h| {
            let reach = 2.0 * h;
            reach * reach
        }));
        self.sorted_reach_sq.extend([0.0; LEAF_SIZE]);
    }

    /// Records the new smoothing lengths of the particles `which` (the others' are
    /// unchanged) and widens h_max and the reach boxes from their leaves up to the root
    /// where the new h needs it: work in proportion to the particles that changed, not to
    /// N. A box is not narrowed where an h shrank, so it may bound the supports loosely
    /// until the next refit or refresh; every query opens nodes on these bounds only and
    /// tests each particle on its own (2h_j)², so what it finds, and in what order, is the
    /// same as with exact boxes.
    pub fn raise_smoothing_lengths(&mut self, which: &[u32], smoothing_length: &[f64]) {
        for &p in which {
            let p = p as usize;
            let k = self.slot_of[p] as usize;
            let h = smoothing_length[p];
            let reach = 2.0 * h;
            self.sorted_h[k] = h;
            self.sorted_reach_sq[k] = reach * reach;
            let x = self.sorted_position(k);
            let r = Vector::<D>::repeat(reach);
            let (lo, hi) = (x - r, x + r);
            let mut id = self.leaf_of[p] as usize;
            loop {
                let node = &mut self.nodes[id];
                let inside = h <= node.h_max
                    && (0..D).all(|a| lo[a] >= node.reach_lo[a] && hi[a] <= node.reach_hi[a]);
                if inside {
                    // Its ancestors' boxes hold this node's.
                    break;
                }
                node.h_max = node.h_max.max(h);
                node.reach_lo = node.reach_lo.inf(&lo);
                node.reach_hi = node.reach_hi.sup(&hi);
                if id == 0 {
                    break;
                }
                id = self.parent[id] as usize;
            }
        }
    }

    fn box_distance_sq(node: &Node<D>, x: &Vector<D>) -> f64 {
        let mut d2 = 0.0;
        for a in 0..D {
            let d = (node.lo[a] - x[a]).max(0.0).max(x[a] - node.hi[a]);
            d2 += d * d;
        }
        d2
    }

    /// The largest smoothing length in the tree (as of the last refresh); 0 if empty.
    pub fn h_max(&self) -> f64 {
        self.nodes.first().map_or(0.0, |n| n.h_max)
    }

    /// Appends to `out` every particle j (including the query particle itself, if it is in
    /// the tree) with |x − r_j| < radius, using the positions the tree was built or refitted
    /// with.
    pub fn gather(&self, x: &Vector<D>, radius: f64, out: &mut Vec<u32>) {
        let r2 = radius * radius;
        self.walk(
            |node| Self::box_distance_sq(node, x) < r2,
            |_, leaf| self.push_leaf(leaf, x, out, |d2, _| d2 < r2),
        );
    }

    /// Appends to `out` every particle j with R ≤ |x − r_j| < 2h_j: the particles beyond a
    /// gather of radius R that still reach x with their own support. Only nodes holding an
    /// h_j > R/2 are opened, so in a smooth h field the walk ends almost at once.
    pub fn reaching_beyond(&self, x: &Vector<D>, radius: f64, out: &mut Vec<u32>) {
        let r2_min = radius * radius;
        self.walk(
            |node| 2.0 * node.h_max > radius && !Self::outside_reach(node, x),
            |_, leaf| {
                self.push_leaf(leaf, x, out, |d2, reach_sq| {
                    (d2 >= r2_min) & (d2 < reach_sq)
                })
            },
        );
    }

    /// Squared distance between two boxes, summed over axes in the same order as
    /// [`Tree::box_distance_sq`], so that it is never larger than the distance from the node
    /// to a point of the box `[lo, hi]`.
    fn box_box_distance_sq(node: &Node<D>, lo: &Vector<D>, hi: &Vector<D>) -> f64 {
        let mut d2 = 0.0;
        for a in 0..D {
            let d = (node.lo[a] - hi[a]).max(0.0).max(lo[a] - node.hi[a]);
            d2 += d * d;
        }
        d2
    }

    /// Appends to `leaves`, in slot order, every leaf that [`Tree::gather`] of radius at
    /// most `radius` about some point of the box `[lo, hi]` would open: one walk for a group
    /// of neighbouring query points, which [`Tree::gather_among`] then serves one by one.
    pub fn leaves_near(&self, lo: &Vector<D>, hi: &Vector<D>, radius: f64, leaves: &mut Vec<u32>) {
        self.walk_leaves(leaves, |node| {
            Self::box_box_distance_sq(node, lo, hi) < radius * radius
        });
    }

    /// Appends to `leaves`, in slot order, every leaf that [`Tree::reaching_beyond`] with a
    /// radius of at least `radius` about some point of the box `[lo, hi]` would open.
    pub fn leaves_reaching(
        &self,
        lo: &Vector<D>,
        hi: &Vector<D>,
        radius: f64,
        leaves: &mut Vec<u32>,
    ) {
        self.walk_leaves(leaves, |node| {
            2.0 * node.h_max > radius
                && (0..D).all(|a| hi[a] >= node.reach_lo[a] && lo[a] <= node.reach_hi[a])
        });
    }

    /// Appends to `leaves` the leaves [`Tree::walk`] reaches with `open`.
    fn walk_leaves(&self, leaves: &mut Vec<u32>, open: impl Fn(&Node<D>) -> bool) {
        self.walk(open, |id, _| leaves.push(id));
    }

    /// Depth-first, left first (so leaves come in slot order), opening the nodes for which
    /// `open` holds and calling `visit(id, leaf)` on each leaf opened: the one walk every
    /// query of the tree makes.
    fn walk(&self, open: impl Fn(&Node<D>) -> bool, mut visit: impl FnMut(u32, &Node<D>)) {
        if self.nodes.is_empty() {
            return;
        }
        let mut stack = [0u32; 128];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let id = stack[top];
            let node = &self.nodes[id as usize];
            if !open(node) {
                continue;
            }
            if node.left == 0 {
                visit(id, node);
            } else {
                // Right pushed first so the left subtree is visited first.
                stack[top] = node.right;
                stack[top + 1] = node.left;
                top += 2;
            }
        }
    }

    /// The same particles, in the same order, as [`Tree::gather`]`(x, radius, out)`, found
    /// among `leaves` from [`Tree::leaves_near`] for a box holding `x` and a radius of at
    /// least `radius`. Each leaf passes the test `gather` applies to it (every ancestor of
    /// a leaf passes whatever the leaf passes), then each particle the same distance test.
    pub fn gather_among(&self, leaves: &[u32], x: &Vector<D>, radius: f64, out: &mut Vec<u32>) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has just been found to support AVX2.
            return unsafe { self.gather_among_avx2(leaves, x, radius, out) };
        }
        self.gather_among_impl(leaves, x, radius, out)
    }

    /// [`Tree::gather_among`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn gather_among_avx2(&self, leaves: &[u32], x: &Vector<D>, radius: f64, out: &mut Vec<u32>) {
        self.gather_among_impl(leaves, x, radius, out)
    }

    #[inline(always)]
    fn gather_among_impl(&self, leaves: &[u32], x: &Vector<D>, radius: f64, out: &mut Vec<u32>) {
        let r2 = radius * radius;
        for &id in leaves {
            let node = &self.nodes[id as usize];
            if Self::box_distance_sq(node, x) >= r2 {
                continue;
            }
            self.push_leaf(node, x, out, |d2, _| d2 < r2);
        }
    }

    /// The same particles, in the same order, as [`Tree::reaching_beyond`]`(x, radius, out)`,
    /// found among `leaves` from [`Tree::leaves_reaching`] for a box holding `x` and a
    /// radius of at most `radius`.
    pub fn reaching_beyond_among(
        &self,
        leaves: &[u32],
        x: &Vector<D>,
        radius: f64,
        out: &mut Vec<u32>,
    ) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has just been found to support AVX2.
            return unsafe { self.reaching_beyond_among_avx2(leaves, x, radius, out) };
        }
        self.reaching_beyond_among_impl(leaves, x, radius, out)
    }

    /// [`Tree::reaching_beyond_among`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn reaching_beyond_among_avx2(
        &self,
        leaves: &[u32],
        x: &Vector<D>,
        radius: f64,
        out: &mut Vec<u32>,
    ) {
        self.reaching_beyond_among_impl(leaves, x, radius, out)
    }

    #[inline(always)]
    fn reaching_beyond_among_impl(
        &self,
        leaves: &[u32],
        x: &Vector<D>,
        radius: f64,
        out: &mut Vec<u32>,
    ) {
        let r2_min = radius * radius;
        for &id in leaves {
            let node = &self.nodes[id as usize];
            if 2.0 * node.h_max <= radius || Self::outside_reach(node, x) {
                continue;
            }
            // (Both tests taken, `&` not `&&`: the leaf's eight slots are tested as one
            // vector, with no branch on either outcome.)
            self.push_leaf(node, x, out, |d2, reach_sq| {
                (d2 >= r2_min) & (d2 < reach_sq)
            });
        }
    }

    /// Appends to `out` every particle j ≠ `i` with |r_i − r_j| < 2 max(h_i, h_j), for a
    /// particle at `x` with smoothing length `hi` (h_j as of the last refresh).
    pub fn symmetric(&self, i: usize, x: &Vector<D>, hi: f64, out: &mut Vec<u32>) {
        let own = 2.0 * hi;
        self.walk(
            |node| Self::box_distance_sq(node, x) < own * own || !Self::outside_reach(node, x),
            |_, leaf| {
                for k in leaf.start as usize..leaf.end as usize {
                    let p = self.order[k];
                    if p as usize == i {
                        continue;
                    }
                    let reach = 2.0 * hi.max(self.sorted_h[k]);
                    if (self.sorted_position(k) - x).norm_squared() < reach * reach {
                        out.push(p);
                    }
                }
            },
        );
    }
}
