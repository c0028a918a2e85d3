//! Renumbering the particles: the spatial order at each block, and the removal of accreted
//! ones, carried through every per-particle array.

use super::Simulation;
use crate::neighbours::Tree;
use crate::particles::{self, Renumbering};
use rayon::prelude::*;

impl<const D: usize> Simulation<D> {
    /// Renumbers the particles in the leaf order of a kd-tree over their current positions
    /// (see [`crate::particles::spatial_order`]), with every per-particle array, the
    /// switch's state and the neighbour lists. Called at the start of a block, where every
    /// particle is synchronised. Differential rotation scatters a disc's neighbours across
    /// memory within an orbit; on a shuffled ring the neighbour loops take 1.8 times as long
    /// as in spatial order (2D, 80 000 particles).
    pub(super) fn reorder_spatially(&mut self) {
        let order = particles::spatial_order(&self.particles.position);
        if order.iter().enumerate().all(|(k, &o)| k == o) {
            return;
        }
        self.reindex_particles(&order);
    }

    /// Renumbers the particles (the new particle k is the old particle `indices[k]`; those
    /// not listed are dropped) with every per-particle array, the switch's state and the
    /// neighbour lists (which lose the dropped particles). Returns each old particle's new
    /// index (`u32::MAX` if dropped). The next step builds a new tree.
    pub(super) fn reindex_particles(&mut self, indices: &[usize]) -> Vec<u32> {
        let mut new_index = vec![u32::MAX; self.particles.len()];
        for (k, &o) in indices.iter().enumerate() {
            new_index[o] = k as u32;
        }
        self.renumber_arrays(&Renumbering::Gather(indices));
        // The lists are allocated afresh one after another in the new order, so that they lie
        // in memory in particle order, each with room to be refilled by the next density
        // gather (a few more candidates than neighbours) without being moved.
        let old_lists = std::mem::take(&mut self.neighbours);
        self.neighbours = indices
            .iter()
            .map(|&o| {
                let old = &old_lists[o];
                let mut list = Vec::with_capacity(old.len() + old.len() / 2 + 8);
                list.extend(
                    old.iter()
                        .map(|&j| new_index[j as usize])
                        .filter(|&j| j != u32::MAX),
                );
                list
            })
            .collect();
        self.tree = Tree::default();
        new_index
    }

    /// Removes the particles `removed` (distinct indices) in place: the survivors beyond the
    /// new particle count move into the removed ones' places, all others keep their index.
    /// The lists of the particles in `active` (old numbers) are renumbered in place, and the tree keeps its topology with the
    /// removed particles' slots taken out ([`Tree::remove_particles`]), so the survivors'
    /// neighbour sums keep their order and the cost is O(N) simple passes, not a rebuild
    /// (accretion in the planet-disc bench removed a particle in every other substep).
    /// Returns each old particle's new index (`u32::MAX` if removed).
    pub(super) fn remove_particles(&mut self, removed: &[usize], active: &[u32]) -> Vec<u32> {
        let mut is_removed = vec![false; self.particles.len()];
        for &r in removed {
            is_removed[r] = true;
        }
        let (moves, len, new_index) = particles::removal_moves(&is_removed);
        let renumbering = Renumbering::FillHoles { moves: &moves, len };
        self.renumber_arrays(&renumbering);
        renumbering.apply(&mut self.neighbours);
        // Only the lists of the particles active now are renumbered: an inactive particle's
        // list is read next as the buffer of its next gather (lists are valid for active
        // particles, see `SwitchContext::neighbours`), and at a synchronisation point every
        // particle is active.
        let mut lists: Vec<Vec<u32>> = active
            .iter()
            .map(|&i| new_index[i as usize])
            .filter(|&i| i != u32::MAX)
            .map(|i| std::mem::take(&mut self.neighbours[i as usize]))
            .collect();
        lists.par_iter_mut().for_each(|list| {
            list.retain_mut(|j| {
                *j = new_index[*j as usize];
                *j != u32::MAX
            })
        });
        let survivors = active
            .iter()
            .map(|&i| new_index[i as usize])
            .filter(|&i| i != u32::MAX);
        for (i, list) in survivors.zip(lists) {
            self.neighbours[i as usize] = list;
        }
        if !self.tree.is_empty() {
            self.tree.remove_particles(&new_index, &renumbering);
        }
        new_index
    }

    /// Applies `renumbering` to every per-particle array but the neighbour lists, and to
    /// the switch's state.
    pub(super) fn renumber_arrays(&mut self, renumbering: &Renumbering) {
        let old_len = self.particles.len();
        self.particles.renumber(renumbering);
        self.switch.reindex(&renumbering.indices(old_len));
        renumbering.apply(&mut self.level);
        renumbering.apply(&mut self.step_start);
        renumbering.apply(&mut self.velocity_half);
        renumbering.apply(&mut self.predicted);
        renumbering.apply(&mut self.pair_factors);
        renumbering.apply(&mut self.smoothing_length_rate);
        // Empty unless the point masses' pull is substepped.
        if !self.substep_level.is_empty() {
            renumbering.apply(&mut self.substep_level);
            renumbering.apply(&mut self.hydro_acceleration);
            renumbering.apply(&mut self.external_acceleration);
        }
    }
}
