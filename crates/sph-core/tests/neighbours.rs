//! The grouped queries of the tree (one walk per leaf, then a scan per particle) return the
//! same particles in the same order as the per-particle walks they replace, so that every
//! neighbour sum is unchanged: on random particles whose smoothing lengths vary 10x, in 2D
//! and 3D, freshly built and after the particles moved and the tree was refitted. And the
//! reaching sets read off every particle's gather (`sift_gather`, `append_reaching`)
//! are those of the reaching query, particle for particle and in the same order.
mod common;
use sph_core::Vector;
use sph_core::boundary::Domain;
use sph_core::neighbours::{ReachedPairs, Tree, append_reaching, sift_gather};

fn groups_by_leaf<const D: usize>(tree: &Tree<D>, n: usize) -> Vec<Vec<usize>> {
    let mut by_leaf = std::collections::BTreeMap::<u32, Vec<usize>>::new();
    for i in 0..n {
        by_leaf.entry(tree.leaf_of(i)).or_default().push(i);
    }
    by_leaf.into_values().collect()
}

fn bounding_box<const D: usize>(x: &[Vector<D>], members: &[usize]) -> (Vector<D>, Vector<D>) {
    let mut lo = Vector::<D>::repeat(f64::INFINITY);
    let mut hi = Vector::<D>::repeat(f64::NEG_INFINITY);
    for &i in members {
        lo = lo.inf(&x[i]);
        hi = hi.sup(&x[i]);
    }
    (lo, hi)
}

/// Every particle's grouped gather and reaching query against the per-particle walks, and
/// both against a test of every particle;
/// returns the number of (particle, query) results that were not empty.
fn check<const D: usize>(tree: &Tree<D>, x: &[Vector<D>], h: &[f64]) -> usize {
    let mut nonempty = 0;
    for members in groups_by_leaf(tree, x.len()) {
        let (lo, hi) = bounding_box(x, &members);
        let radius = |i: usize| 2.2 * h[i];
        let r_max = members.iter().map(|&i| radius(i)).fold(0.0, f64::max);
        let r_min = members
            .iter()
            .map(|&i| radius(i))
            .fold(f64::INFINITY, f64::min);
        let (mut near, mut reaching) = (Vec::new(), Vec::new());
        tree.leaves_near(&lo, &hi, r_max, &mut near);
        tree.leaves_reaching(&lo, &hi, r_min, &mut reaching);
        for &i in &members {
            // Every particle tested, in tree order: what both queries must return.
            let d2 = |j: u32| (x[j as usize] - x[i]).norm_squared();
            let r2 = radius(i) * radius(i);
            let brute: Vec<u32> = tree
                .order()
                .iter()
                .copied()
                .filter(|&j| d2(j) < r2)
                .collect();
            let (mut walked, mut grouped) = (Vec::new(), Vec::new());
            tree.gather(&x[i], radius(i), &mut walked);
            tree.gather_among(&near, &x[i], radius(i), &mut grouped);
            assert_eq!(walked, brute, "gather of particle {i}");
            assert_eq!(walked, grouped, "gather of particle {i}");
            nonempty += usize::from(!walked.is_empty());
            let brute: Vec<u32> = tree
                .order()
                .iter()
                .copied()
                .filter(|&j| {
                    let reach = 2.0 * h[j as usize];
                    d2(j) >= r2 && d2(j) < reach * reach
                })
                .collect();
            let (mut walked, mut grouped) = (Vec::new(), Vec::new());
            tree.reaching_beyond(&x[i], radius(i), &mut walked);
            tree.reaching_beyond_among(&reaching, &x[i], radius(i), &mut grouped);
            assert_eq!(walked, brute, "reaching query of particle {i}");
            assert_eq!(walked, grouped, "reaching query of particle {i}");
            nonempty += usize::from(!walked.is_empty());
        }
    }
    nonempty
}

/// `check` on `n` random particles in the unit box whose h run from 0.02 to 0.2,
/// log-uniform (so that many pairs reach each other only one way): on a fresh tree, then
/// after every particle moved by up to 0.05 and the tree was refitted, not rebuilt (its
/// boxes now overlap). Returns what `check` returned, fresh and moved.
fn fresh_and_moved<const D: usize>(
    n: usize,
    seed: u64,
    check: impl Fn(&Tree<D>, &[Vector<D>], &[f64]) -> usize,
) -> (usize, usize) {
    let mut rng = common::Rng(seed);
    let mut x = common::random_box::<D>(n, 1.0, seed);
    let h: Vec<f64> = (0..n).map(|_| 0.02 * 10f64.powf(rng.uniform())).collect();
    let mut tree = Tree::build(&x, &h);
    let fresh = check(&tree, &x, &h);
    for xi in x.iter_mut() {
        for a in 0..D {
            xi[a] += 0.1 * (rng.uniform() - 0.5);
        }
    }
    tree.refit(&x, &h);
    (fresh, check(&tree, &x, &h))
}

fn grouped_queries_equal_walks<const D: usize>(n: usize, seed: u64) {
    let (fresh, moved) = fresh_and_moved::<D>(n, seed, check);
    // Both kinds of query found something for most particles: the comparison is not of
    // empty lists.
    assert!(
        fresh > n && moved > n,
        "{fresh} and {moved} non-empty results"
    );
}

#[test]
fn grouped_queries_equal_per_particle_walks_2d() {
    grouped_queries_equal_walks::<2>(3000, 11);
}

#[test]
fn grouped_queries_equal_per_particle_walks_3d() {
    grouped_queries_equal_walks::<3>(3000, 12);
}

/// Every particle gathers within R_i = 2.2 h_i; sifting the gathers gives each particle's
/// symmetric neighbours within its gather (against a test of every particle) and, filed,
/// every reaching set the tree's query returns (same particles, same order); returns the
/// number of non-empty reaching sets.
fn check_sifted<const D: usize>(tree: &Tree<D>, x: &[Vector<D>], h: &[f64]) -> usize {
    let n = x.len();
    let radius: Vec<f64> = h.iter().map(|&h| 2.2 * h).collect();
    let (mut pairs, mut lists) = (Vec::new(), Vec::new());
    for i in 0..n {
        let mut list = Vec::new();
        tree.gather(&x[i], radius[i], &mut list);
        let gathered = list.clone();
        sift_gather(
            &Domain::open(),
            x,
            h,
            i,
            &mut list,
            Some(ReachedPairs {
                radius: &radius,
                pairs: &mut pairs,
            }),
        );
        let symmetric: Vec<u32> = gathered
            .into_iter()
            .filter(|&j| {
                let reach = 2.0 * h[i].max(h[j as usize]);
                j as usize != i && (x[j as usize] - x[i]).norm_squared() < reach * reach
            })
            .collect();
        assert_eq!(list, symmetric, "sifted gather of particle {i}");
        lists.push(list);
    }
    // Filed in two batches, the later particles' first, by runs of 7 lists (which do not
    // divide the particle number): neither may matter.
    let (early, late) = pairs.split_at(pairs.len() / 2);
    let sifted: Vec<usize> = lists.iter().map(Vec::len).collect();
    append_reaching(tree, &[late.to_vec(), early.to_vec()], &mut lists, 7);
    let mut nonempty = 0;
    for i in 0..n {
        let mut walked = Vec::new();
        tree.reaching_beyond(&x[i], radius[i], &mut walked);
        let reaching = &lists[i][sifted[i]..];
        assert_eq!(reaching, &walked[..], "reaching set of particle {i}");
        nonempty += usize::from(!walked.is_empty());
        // The two parts make the whole symmetric list, each pair once.
        let mut all = lists[i].clone();
        let brute = (0..n as u32).filter(|&j| {
            let reach = 2.0 * h[i].max(h[j as usize]);
            j as usize != i && (x[j as usize] - x[i]).norm_squared() < reach * reach
        });
        all.sort_unstable();
        assert!(
            all.iter().copied().eq(brute),
            "symmetric list of particle {i}"
        );
    }
    nonempty
}

fn reaching_sets_from_gathers<const D: usize>(n: usize, seed: u64) {
    let (fresh, moved) = fresh_and_moved::<D>(n, seed, check_sifted);
    assert!(
        fresh > n / 4 && moved > n / 4,
        "{fresh} and {moved} non-empty reaching sets"
    );
}

#[test]
fn reaching_sets_from_gathers_equal_the_reaching_query_2d() {
    reaching_sets_from_gathers::<2>(2000, 21);
}

#[test]
fn reaching_sets_from_gathers_equal_the_reaching_query_3d() {
    reaching_sets_from_gathers::<3>(2000, 22);
}

/// Particles taken out of a tree (`Tree::remove_particles`, as accretion does) leave a tree
/// whose queries are exact for the survivors, in their old slot order: `check` against a
/// test of every survivor, with the removed slots' boxes left as they were, and again
/// after a refit. A third of the particles go, some of them whole leaves, with the
/// survivors beyond the new count moved into the holes (the engine's renumbering).
fn removal_keeps_queries_exact<const D: usize>(n: usize, seed: u64) {
    use sph_core::particles::{Renumbering, removal_moves};
    let mut rng = common::Rng(seed);
    let mut x = common::random_box::<D>(n, 1.0, seed);
    let mut h: Vec<f64> = (0..n).map(|_| 0.02 * 10f64.powf(rng.uniform())).collect();
    let mut tree = Tree::build(&x, &h);
    // Every particle of the leaves among the first 40 nodes (whole leaves), then a random
    // third of the rest.
    let leaf_cut = tree.leaf_of(tree.order()[0] as usize) + 40;
    let removed: Vec<bool> = (0..n)
        .map(|i| tree.leaf_of(i) < leaf_cut || rng.uniform() < 0.3)
        .collect();
    let (moves, len, new_index) = removal_moves(&removed);
    // Every survivor keeps its number or moves from the end into a hole.
    for (k, &to) in new_index.iter().enumerate() {
        assert_eq!(to == u32::MAX, removed[k]);
        assert!(to == u32::MAX || to as usize == k || (k >= len && (to as usize) < len));
    }
    let expected_order: Vec<u32> = tree
        .order()
        .iter()
        .map(|&p| new_index[p as usize])
        .filter(|&p| p != u32::MAX)
        .collect();
    let renumbering = Renumbering::FillHoles { moves: &moves, len };
    renumbering.apply(&mut x);
    renumbering.apply(&mut h);
    tree.remove_particles(&new_index, &renumbering);
    assert_eq!(
        tree.order(),
        expected_order.as_slice(),
        "survivors' slot order"
    );
    assert!(len < n * 3 / 4, "{len} of {n} survive");
    assert!(check(&tree, &x, &h) > len, "queries found too little");
    tree.refit(&x, &h);
    assert!(check(&tree, &x, &h) > len, "queries found too little");
}

#[test]
fn removing_particles_keeps_the_queries_exact_2d() {
    removal_keeps_queries_exact::<2>(3000, 21);
}

#[test]
fn removing_particles_keeps_the_queries_exact_3d() {
    removal_keeps_queries_exact::<3>(3000, 22);
}
