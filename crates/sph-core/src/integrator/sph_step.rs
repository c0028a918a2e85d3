//! The SPH phases of a step for the active particles: tree, h and ρ, symmetric neighbour
//! lists, velocity gradients, the switch, forces and the desired steps.

use super::substeps::desired_substep;
use super::{CourantSignal, PointMassForces, Simulation, schedule::desired_step};
use crate::Vector;
use crate::density::{self, DensityParams, DensityState};
use crate::error::SphError;
use crate::forces::{self, Viscosity};
use crate::gradients;
use crate::gravity::PointMass;
use crate::kernel::eta_for_neighbours;
use crate::neighbours::{self, Tree};
use crate::particles::{self, NeighbourView, divergence};
use crate::switch::SwitchContext;
use rayon::prelude::*;

/// The steps the active particles ask for at the end of an SPH step (in `active` order).
pub(super) struct DesiredSteps {
    /// The SPH step ([`desired_step`]).
    pub step: Vec<f64>,
    /// With substepped point-mass forces, the substep of the point masses' pull,
    /// f_orb 2π/Ω (dt_max where no point mass pulls); empty otherwise.
    pub substep: Vec<f64>,
}

/// Lists are handed to the threads in runs of this many, and the next but one is prefetched
/// while one is worked on: each list is its own allocation (laid out in particle order by
/// `Simulation::reindex_particles`, but moved when it outgrows its room).
const LISTS_PER_TASK: usize = 256;

/// What the density phase hands the neighbour-list phase: each active particle's gather
/// (in its own list buffer), its density solve, and the active particles' leaf groups.
type Gathers = (Vec<Vec<u32>>, Vec<DensityState>, NodeGroups);

/// Active particles grouped by the tree node that holds them ([`GROUP_LEVELS_ABOVE_LEAF`]
/// above their leaf), so that one walk of the tree serves every member of a group (the
/// members are neighbours in space).
struct NodeGroups {
    /// The positions in `active` of every group's members, group after group (groups in
    /// node order, members in `active` order), in one array rather than one per group.
    members: Vec<usize>,
    /// Group g's members are `members[start[g]..start[g + 1]]`.
    start: Vec<usize>,
    /// Per position in `active`, its group; empty when grouping is off.
    group_of: Vec<u32>,
}

/// Active particles are grouped by the tree node this many levels above their leaf (up to
/// 4 · 8 = 32 slots), so that in block steps, where a leaf holds about one active particle,
/// a walk still serves several: the gas that takes most steps (bound to the planet) is
/// active in clusters. The same candidates in the same order whatever the grouping; on
/// `planet2d-evolved` two levels up took 3 % off the time to solution against the leaf
/// itself (one level 2 %, three 2.5 %), and 2-3 % on `planet2d`, `disc3d-phantom` and the
/// all-active `ring2d`.
const GROUP_LEVELS_ABOVE_LEAF: u32 = 2;

impl NodeGroups {
    /// Groups `active` by node; no groups when `enabled` is false (periodic boxes, whose
    /// searches repeat about images of each particle).
    fn new<const D: usize>(tree: &Tree<D>, active: &[u32], enabled: bool) -> Self {
        if !enabled {
            return Self {
                members: Vec::new(),
                start: vec![0],
                group_of: Vec::new(),
            };
        }
        // Each active particle's group node, found once (a walk up from its leaf).
        let node_of: Vec<u32> = active
            .iter()
            .map(|&i| tree.ancestor_of(i as usize, GROUP_LEVELS_ABOVE_LEAF))
            .collect();
        // (node, position in `active`), sorted: by a counting sort over the node ids when
        // many particles are active (linear time; the comparison sort of all 80 000, on one
        // thread, was 0.8 % of the 2D bench's samples, the counting sort 0.3 %), else by a
        // comparison sort.
        let mut keyed: Vec<(u32, usize)> = Vec::with_capacity(active.len());
        let nodes = tree.node_count();
        if active.len() >= nodes / 4 {
            let mut start = vec![0usize; nodes + 1];
            for &node in &node_of {
                start[node as usize + 1] += 1;
            }
            for id in 0..nodes {
                start[id + 1] += start[id];
            }
            keyed.resize(active.len(), (0, 0));
            for (k, &node) in node_of.iter().enumerate() {
                keyed[start[node as usize]] = (node, k);
                start[node as usize] += 1;
            }
        } else {
            keyed.extend(node_of.iter().enumerate().map(|(k, &node)| (node, k)));
            keyed.sort_unstable();
        }
        let mut group_of = vec![0u32; active.len()];
        let mut start = vec![0];
        for (at, &(node, k)) in keyed.iter().enumerate() {
            if at > 0 && node != keyed[at - 1].0 {
                start.push(at);
            }
            group_of[k] = (start.len() - 1) as u32;
        }
        start.push(keyed.len());
        let members = keyed.into_iter().map(|(_, k)| k).collect();
        Self {
            members,
            start,
            group_of,
        }
    }

    /// The group of the particle at position `k` in `active`.
    fn of(&self, k: usize) -> Option<usize> {
        self.group_of.get(k).map(|&g| g as usize)
    }

    /// For every group, in parallel, the leaves `find(members, leaves)` appends to `leaves`
    /// and the radius it returns, gathered in one array. Each task fills one buffer for a
    /// run of groups, so that a step allocates once per run, not once per group (the 2D
    /// bench has 14 000 groups a step).
    fn find_leaves(&self, find: impl Fn(&[usize], &mut Vec<u32>) -> f64 + Sync) -> GroupLeaves {
        const GROUPS_PER_RUN: usize = 64;
        let groups = self.start.len() - 1;
        let runs: Vec<(Vec<u32>, Vec<usize>, Vec<f64>)> = (0..groups.div_ceil(GROUPS_PER_RUN))
            .into_par_iter()
            .map(|run| {
                let in_run = run * GROUPS_PER_RUN..((run + 1) * GROUPS_PER_RUN).min(groups);
                // Sized for the usual few dozen leaves a group.
                let mut leaves = Vec::with_capacity(64 * in_run.len());
                let mut ends = Vec::with_capacity(in_run.len());
                let mut radius = Vec::with_capacity(in_run.len());
                for g in in_run {
                    radius.push(find(
                        &self.members[self.start[g]..self.start[g + 1]],
                        &mut leaves,
                    ));
                    ends.push(leaves.len());
                }
                (leaves, ends, radius)
            })
            .collect();
        let total = runs.iter().map(|(leaves, _, _)| leaves.len()).sum();
        let mut found = GroupLeaves {
            leaves: Vec::with_capacity(total),
            start: Vec::with_capacity(groups + 1),
            radius: Vec::with_capacity(groups),
        };
        found.start.push(0);
        for (leaves, ends, radius) in runs {
            let base = found.leaves.len();
            found.start.extend(ends.iter().map(|&end| base + end));
            found.leaves.extend_from_slice(&leaves);
            found.radius.extend_from_slice(&radius);
        }
        found
    }
}

/// Leaves found for each leaf group ([`NodeGroups::find_leaves`]), with a radius each.
struct GroupLeaves {
    /// Group g's leaves are `leaves[start[g]..start[g + 1]]`.
    leaves: Vec<u32>,
    start: Vec<usize>,
    radius: Vec<f64>,
}

impl GroupLeaves {
    fn of(&self, g: usize) -> &[u32] {
        &self.leaves[self.start[g]..self.start[g + 1]]
    }
}

/// The smallest box holding every point.
fn bounding_box<const D: usize>(points: impl Iterator<Item = Vector<D>>) -> (Vector<D>, Vector<D>) {
    points.fold(
        (
            Vector::<D>::repeat(f64::INFINITY),
            Vector::<D>::repeat(f64::NEG_INFINITY),
        ),
        |(lo, hi), x| (lo.inf(&x), hi.sup(&x)),
    )
}

impl<const D: usize> Simulation<D> {
    /// Recomputes h, ρ, ∇v, the switch and accelerations of the active particles, using the
    /// predicted velocities; returns their desired time steps.
    /// Each gradient estimate is computed if the switch asks for it (the kernel estimate
    /// also for `av_only_where_converging`), and both if `all_gradients`.
    pub(super) fn compute(
        &mut self,
        active: &[u32],
        dt: &[f64],
        all_gradients: bool,
    ) -> Result<DesiredSteps, SphError> {
        // The velocities the sums read: the initial ones at t = 0, else the predicted ones,
        // moved out of `self` for the computation (not copied) and put back after it.
        if self.tick == 0 {
            let velocity = self.particles.velocity.clone();
            return self.compute_with(active, dt, all_gradients, &velocity);
        }
        let velocity = std::mem::take(&mut self.predicted);
        let result = self.compute_with(active, dt, all_gradients, &velocity);
        self.predicted = velocity;
        result
    }

    /// [`Self::compute`] with the velocities of every particle given: the step's pipeline
    /// for the active particles, each phase timed.
    /// 1. [`Self::update_tree`]: rebuild or refit the tree to the drifted positions;
    /// 2. [`Self::solve_densities`]: h and ρ (grad-h Newton-Raphson), each particle's gather;
    /// 3. [`Self::symmetric_lists`]: the gathers sifted into symmetric neighbour lists;
    /// 4. [`Self::store_gradients`]: the velocity-gradient estimates the switch reads;
    /// 5. [`Self::apply_switch`]: the AV multipliers;
    /// 6. [`Self::forces_and_steps`]: accelerations, AV heating, signal speeds and the
    ///    desired steps, with the finiteness check.
    fn compute_with(
        &mut self,
        active: &[u32],
        dt: &[f64],
        all_gradients: bool,
        velocity: &[Vector<D>],
    ) -> Result<DesiredSteps, SphError> {
        let wanted = gradients::Wanted {
            kernel_estimate: all_gradients
                || self.switch.needs_kernel_gradients()
                || self.config.av_only_where_converging,
            exact: all_gradients || self.switch.needs_exact_gradients(),
        };
        let mut phases = self.stats.phase_seconds;
        let mut clock = std::time::Instant::now();
        let mut lap = |slot: &mut f64| {
            let now = std::time::Instant::now();
            *slot += (now - clock).as_secs_f64();
            clock = now;
        };
        self.update_tree();
        lap(&mut phases.tree);
        let (mut lists, states, groups) = self.solve_densities(active, dt)?;
        lap(&mut phases.density);
        self.symmetric_lists(active, &states, &groups, &mut lists)?;
        lap(&mut phases.neighbour_lists);
        self.store_gradients(active, lists, velocity, wanted);
        lap(&mut phases.gradients);
        self.apply_switch(active, dt, velocity);
        lap(&mut phases.switch);
        let steps = self.forces_and_steps(active, dt, velocity)?;
        lap(&mut phases.forces);
        self.stats.phase_seconds = phases;
        self.stats.substeps += 1;
        self.stats.particle_updates += active.len() as u64;
        Ok(steps)
    }

    /// Rebuilds the tree at synchronisation points and at least every 16 substeps; in
    /// between refits it to the drifted positions (see `Tree::refit`). (Rebuilding also
    /// whenever an eighth or more of the particles were active cost 4 % of the 2D bench and
    /// 5 % of the 3D one, and made no query measurably faster.) The reach boxes follow the
    /// new h after the density solve (`Tree::raise_smoothing_lengths`).
    fn update_tree(&mut self) {
        let rebuild = self.tree.is_empty()
            || self.tick.is_multiple_of(self.step_ticks(0))
            || self.refits_since_build >= 16;
        if rebuild {
            self.tree = Tree::build(&self.particles.position, &self.particles.smoothing_length);
            self.refits_since_build = 0;
        } else {
            self.tree.refit_positions(&self.particles.position);
            self.refits_since_build += 1;
        }
    }

    /// Smoothing lengths and densities of the active particles (`density::solve`), written
    /// to the particles with their sound speed, pressure, h's rate and pair factors. Returns
    /// each active particle's gather (the candidates inside its search radius, in tree
    /// order, in its own reused list buffer), its solve's state, and the leaf groups.
    fn solve_densities(&mut self, active: &[u32], dt: &[f64]) -> Result<Gathers, SphError> {
        let cfg = &self.config;
        let domain = self.domain;
        let params = DensityParams {
            kernel: cfg.kernel,
            eta: eta_for_neighbours(cfg.neighbours, D),
            tolerance: cfg.h_tolerance,
            max_iterations: 100,
        };
        // Each active particle's neighbour list is taken out and reused as a buffer (first
        // for the density gather's candidates, then for the symmetric list), so that a
        // substep allocates nothing per particle once the lists have grown.
        let mut lists: Vec<Vec<u32>> = active
            .iter()
            .map(|&i| std::mem::take(&mut self.neighbours[i as usize]))
            .collect();
        // The first guess of each solve: h extrapolated along its rate of change over the
        // particle's last step, h + (dh/dt) Δt with Δt the step that ends now (the time
        // since its last solve), kept within 5 % of h (Newton then needs fewer iterations:
        // measured 6 % off the 3D bench's density phase, 5 % in 2D).
        let step_of = |k: usize| dt.get(k).copied().unwrap_or(0.0);
        let h_guess: Vec<f64> = active
            .iter()
            .enumerate()
            .map(|(k, &i)| {
                let i = i as usize;
                let h = self.particles.smoothing_length[i];
                let guess = h + self.smoothing_length_rate[i] * step_of(k);
                guess.clamp(0.95 * h, 1.05 * h)
            })
            .collect();
        let p = &self.particles;
        let tree = &self.tree;
        // In open space the tree is walked once per leaf's group of active particles, not
        // once per particle (the same candidates, in the same order; see `Tree::gather_among`).
        let groups = NodeGroups::new(tree, active, domain.period.is_none());
        let near = groups.find_leaves(|members, leaves| {
            let (lo, hi) = bounding_box(members.iter().map(|&k| p.position[active[k] as usize]));
            let radius = members
                .iter()
                .map(|&k| density::search_radius(h_guess[k]))
                .fold(0.0, f64::max);
            tree.leaves_near(&lo, &hi, radius, leaves);
            radius
        });
        let states: Vec<_> = lists
            .par_chunks_mut(LISTS_PER_TASK)
            .enumerate()
            .map_init(density::Scratch::default, |buf, (chunk, lists)| {
                let first = chunk * LISTS_PER_TASK;
                let mut states = Vec::with_capacity(lists.len());
                for c in 0..lists.len() {
                    if let Some(next) = lists.get(c + 2) {
                        neighbours::prefetch_for_write(next);
                    }
                    let k = first + c;
                    let state = density::solve(
                        tree,
                        &domain,
                        &p.position,
                        &p.mass,
                        active[k] as usize,
                        h_guess[k],
                        &params,
                        groups.of(k).map(|g| density::NearLeaves {
                            leaves: near.of(g),
                            radius: near.radius[g],
                        }),
                        buf,
                    )?;
                    lists[c].clear();
                    lists[c].extend_from_slice(&buf.indices);
                    states.push(state);
                }
                Ok(states)
            })
            .collect::<Result<Vec<_>, SphError>>()?
            .concat();
        for (k, (&i, s)) in active.iter().zip(&states).enumerate() {
            let i = i as usize;
            let c = cfg.sound_speed.at(&self.particles.position[i]);
            let elapsed = step_of(k);
            let part = &mut self.particles;
            self.smoothing_length_rate[i] = if elapsed > 0.0 {
                (s.smoothing_length - part.smoothing_length[i]) / elapsed
            } else {
                0.0
            };
            part.smoothing_length[i] = s.smoothing_length;
            part.density[i] = s.density;
            part.omega[i] = s.omega;
            part.neighbour_count[i] = s.neighbour_count;
            part.sound_speed[i] = c;
            part.pressure[i] = if cfg.pressure { c * c * s.density } else { 0.0 };
            self.pair_factors[i] = particles::pair_factors(part, i);
        }
        if self.tick == 0 {
            // Sound speeds of all particles are needed before the first force loop.
            for i in 0..self.particles.len() {
                let c = cfg.sound_speed.at(&self.particles.position[i]);
                self.particles.sound_speed[i] = c;
                self.pair_factors[i].sound_speed = c;
            }
        }
        // The tree's h_max and reach boxes follow the new h: raised from the leaves of the
        // few that changed, recomputed when many did (the same neighbours either way).
        if active.len() >= self.particles.len() / 8 {
            self.tree.refresh_h_max(&self.particles.smoothing_length);
        } else {
            self.tree
                .raise_smoothing_lengths(active, &self.particles.smoothing_length);
        }
        Ok((lists, states, groups))
    }

    /// Turns each active particle's gather (`lists[k]`, from [`Self::solve_densities`]) into
    /// its symmetric neighbour list, every j with |r_ij| < 2 max(h_i, h_j), in tree order.
    ///
    /// The density gather already holds every j closer than its search radius R; the pairs
    /// it misses are those beyond R that reach i with their own, larger h_j. (The distances
    /// are those the density solve computed, recomputed from the same positions rather than
    /// stored.) When every particle is active in open space, every gather was just made, and
    /// those pairs are read off the other particles' gathers as they are sifted instead of
    /// found by a second walk of the tree (the same particles in the same order; see
    /// `neighbours::sift_gather`): in the 2D bench's global steps, the lists phase −15 %.
    fn symmetric_lists(
        &self,
        active: &[u32],
        states: &[DensityState],
        groups: &NodeGroups,
        lists: &mut [Vec<u32>],
    ) -> Result<(), SphError> {
        let p = &self.particles;
        let tree = &self.tree;
        let domain = self.domain;
        let n = p.len();
        if active.len() == n && domain.period.is_none() {
            let mut radius = vec![0.0; n];
            for (&i, s) in active.iter().zip(states) {
                radius[i as usize] = s.search_radius;
            }
            let pairs: Vec<Vec<(u32, u32)>> = active
                .par_chunks(LISTS_PER_TASK)
                .zip(lists.par_chunks_mut(LISTS_PER_TASK))
                .map(|(active, lists)| {
                    let mut pairs = Vec::new();
                    let (x, h) = (&p.position, &p.smoothing_length);
                    for k in 0..active.len() {
                        if let Some(next) = lists.get(k + 2) {
                            neighbours::prefetch(next);
                        }
                        let (i, list) = (active[k], &mut lists[k]);
                        let reached = neighbours::ReachedPairs {
                            radius: &radius,
                            pairs: &mut pairs,
                        };
                        neighbours::sift_gather(&domain, x, h, i as usize, list, Some(reached));
                    }
                    pairs
                })
                .collect();
            // (Every particle is active, in order: list k is particle k's.)
            neighbours::append_reaching(tree, &pairs, lists, LISTS_PER_TASK);
            return Ok(());
        }
        let reaching_leaves = groups.find_leaves(|members, leaves| {
            let (lo, hi) = bounding_box(members.iter().map(|&k| p.position[active[k] as usize]));
            let radius = members
                .iter()
                .map(|&k| states[k].search_radius)
                .fold(f64::INFINITY, f64::min);
            tree.leaves_reaching(&lo, &hi, radius, leaves);
            radius
        });
        active
            .par_iter()
            .enumerate()
            .zip(lists.par_iter_mut())
            .try_for_each(|((k, &i), list)| {
                let i = i as usize;
                neighbours::sift_gather(&domain, &p.position, &p.smoothing_length, i, list, None);
                let xi = p.position[i];
                let radius = states[k].search_radius;
                match groups.of(k) {
                    Some(g) => {
                        tree.reaching_beyond_among(reaching_leaves.of(g), &xi, radius, list);
                        Ok(())
                    }
                    None => domain.for_images(&xi, 2.0 * tree.h_max(), |image| {
                        tree.reaching_beyond(image, radius, list)
                    }),
                }
            })
    }

    /// Puts the active particles' symmetric lists back in place and stores their velocity
    /// gradients: each estimate only if `wanted` (zeros otherwise, written in place rather
    /// than through an array of them: allocating and zeroing it was half of this phase in
    /// the 2D bench).
    fn store_gradients(
        &mut self,
        active: &[u32],
        lists: Vec<Vec<u32>>,
        velocity: &[Vector<D>],
        wanted: gradients::Wanted,
    ) {
        let (kernel, domain) = (self.config.kernel, self.domain);
        let view = NeighbourView {
            particles: &self.particles,
            velocity,
            factors: &self.pair_factors,
        };
        let grads: Vec<_> = if wanted.any() {
            active
                .par_iter()
                .zip(lists.par_iter())
                .map(|(&i, list)| {
                    gradients::velocity_gradients(kernel, &domain, &view, i as usize, list, wanted)
                })
                .collect()
        } else {
            Vec::new()
        };
        let zeros = gradients::Gradients::zeros();
        for (k, (&i, list)) in active.iter().zip(lists).enumerate() {
            let i = i as usize;
            let g = grads.get(k).unwrap_or(&zeros);
            self.neighbours[i] = list;
            self.particles.velocity_gradient[i] = g.kernel_estimate;
            self.particles.velocity_gradient_exact[i] = g.exact;
            self.particles.acceleration_gradient_exact[i] = g.acceleration_exact;
        }
    }

    /// The switch's AV multiplier f_i for each active particle (zero where
    /// `av_only_where_converging` and the kernel ∇·v > 0).
    fn apply_switch(&mut self, active: &[u32], dt: &[f64], velocity: &[Vector<D>]) {
        let ctx = SwitchContext {
            particles: &self.particles,
            velocity,
            neighbours: &self.neighbours,
            time: self.time(),
            domain: self.domain,
        };
        let multipliers = self.switch.update(&ctx, active, dt);
        let gate = self.config.av_only_where_converging;
        for (&i, f) in active.iter().zip(multipliers) {
            let i = i as usize;
            let gated = gate && divergence(&self.particles.velocity_gradient[i]) > 0.0;
            let f = if gated { 0.0 } else { f };
            // Written only where it changed (compared bit for bit): a switch that leaves
            // most multipliers as they were (`none` leaves every one at 1) then touches
            // none of the pair factors' cache lines.
            if self.particles.av_multiplier[i].to_bits() != f.to_bits() {
                self.particles.av_multiplier[i] = f;
                self.pair_factors[i].av_multiplier = f;
            }
        }
    }

    /// Hydrodynamic plus point-mass accelerations of the active particles, their AV heating
    /// and signal speeds, and their desired steps ([`desired_step`], counted by criterion);
    /// the run aborts, naming the particle and the step, if any state is not finite.
    fn forces_and_steps(
        &mut self,
        active: &[u32],
        dt: &[f64],
        velocity: &[Vector<D>],
    ) -> Result<DesiredSteps, SphError> {
        let cfg = &self.config;
        let domain = self.domain;
        let visc = Viscosity {
            alpha: cfg.alpha,
            beta: cfg.beta,
            form: self.pair_form(),
        };
        let p = &self.particles;
        let view = NeighbourView {
            particles: p,
            velocity,
            factors: &self.pair_factors,
        };
        let neighbours = &self.neighbours;
        let masses: Vec<(PointMass, Vector<D>)> = self
            .point_masses
            .iter()
            .copied()
            .zip(self.point_mass_positions())
            .collect();
        let substepped = cfg.point_mass_forces == PointMassForces::Substepped;
        let results: Vec<_> = active
            .par_iter()
            .enumerate()
            .map(|(k, &i)| {
                if let Some(&next) = active.get(k + 2) {
                    neighbours::prefetch(&neighbours[next as usize]);
                }
                let i = i as usize;
                let mut f =
                    forces::hydro_force(cfg.kernel, &visc, &domain, &view, i, &neighbours[i]);
                let signal = match cfg.courant_signal {
                    CourantSignal::Monaghan => f.signal_speed,
                    CourantSignal::Phantom => p.sound_speed[i] + cfg.beta * f.approach_speed,
                };
                let x = p.position[i];
                let mut omega2 = 0.0;
                if substepped {
                    // The SPH step sees the SPH acceleration alone; the pull is kicked in
                    // substeps of f_orb 2π/Ω.
                    let hydro = f.acceleration;
                    let mut pull = Vector::<D>::zeros();
                    for (m, at) in &masses {
                        pull += m.acceleration(&x, at);
                        omega2 += m.omega_squared(&x, at);
                    }
                    let (dt, criterion) =
                        desired_step(cfg, p.smoothing_length[i], &hydro, signal, 0.0);
                    let substep = desired_substep(cfg, omega2);
                    f.acceleration += pull;
                    return (f, dt, criterion, (hydro, pull, substep));
                }
                for (m, at) in &masses {
                    f.acceleration += m.acceleration(&x, at);
                    omega2 += m.omega_squared(&x, at);
                }
                let (dt, criterion) =
                    desired_step(cfg, p.smoothing_length[i], &f.acceleration, signal, omega2);
                (f, dt, criterion, (Vector::zeros(), Vector::zeros(), 0.0))
            })
            .collect();
        let mut interactions = 0u64;
        let mut heating = 0.0;
        let mut new_dt = Vec::with_capacity(active.len());
        let mut substep = Vec::with_capacity(if substepped { active.len() } else { 0 });
        let step = self.stats.substeps;
        for (k, (&i, (f, dt_i, criterion, parts))) in active.iter().zip(results).enumerate() {
            self.stats.step_criteria.count(criterion);
            let i = i as usize;
            let part = &mut self.particles;
            part.acceleration[i] = f.acceleration;
            part.av_heating[i] = f.av_heating;
            part.signal_speed[i] = f.signal_speed;
            interactions += self.neighbours[i].len() as u64;
            heating += part.mass[i] * f.av_heating * dt.get(k).copied().unwrap_or(0.0);
            let bad = if !part.position[i].iter().all(|x| x.is_finite()) {
                Some("position")
            } else if !velocity[i].iter().all(|x| x.is_finite()) {
                Some("velocity")
            } else if !f.acceleration.iter().all(|x| x.is_finite()) {
                Some("acceleration")
            } else if !(part.density[i].is_finite() && part.smoothing_length[i].is_finite()) {
                Some("density")
            } else {
                None
            };
            if let Some(quantity) = bad {
                return Err(SphError::NonFinite {
                    quantity,
                    particle: i,
                    step,
                    time: self.time(),
                });
            }
            new_dt.push(dt_i);
            if substepped {
                let (hydro, pull, sub) = parts;
                self.hydro_acceleration[i] = hydro;
                self.external_acceleration[i] = pull;
                substep.push(sub);
            }
        }
        self.stats.interactions += interactions;
        self.stats.av_dissipated += heating;
        Ok(DesiredSteps {
            step: new_dt,
            substep,
        })
    }
}
