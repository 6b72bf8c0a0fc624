//! The chromosome: log10 of the directive weight gamma and of one repulsive weight
//! beta per obstacle (paper section IV; alpha stays 1, so weights are relative to
//! the attraction). Repulsive genes belong to obstacle ids, not positions.

use crate::field::{Weights, DEFAULT_DIRECTIVE, DEFAULT_REPULSIVE};
use crate::world::{ObstacleId, World};

/// The obstacles that own a repulsive gene, in gene order: the static ones, then the
/// moving ones (their repulsion is tuned like any other, [`crate::field::ForceField::moving_repulsion`]).
pub fn gene_owners(world: &World) -> Vec<ObstacleId> {
    world.obstacles().iter().map(|o| o.id).chain(world.moving().iter().map(|m| m.id)).collect()
}

/// For each weight index of `world` (its static obstacles, then its moving ones), the
/// gene of that obstacle among `owners`.
pub fn gene_of_index(world: &World, owners: &[ObstacleId]) -> Vec<Option<usize>> {
    let gene_of_id: std::collections::HashMap<ObstacleId, usize> =
        owners.iter().enumerate().map(|(g, id)| (*id, g)).collect();
    let gene = |id: ObstacleId| gene_of_id.get(&id).copied();
    world.obstacles().iter().map(|o| gene(o.id)).chain(world.moving().iter().map(|m| gene(m.id))).collect()
}

/// Gene of the directive weight when a chromosome has none.
pub fn default_directive_gene() -> f64 {
    DEFAULT_DIRECTIVE.log10()
}

/// Gene of a repulsive weight the chromosome has no value for (a new obstacle in a
/// world that had none).
pub fn default_repulsive_gene() -> f64 {
    DEFAULT_REPULSIVE.log10()
}

/// The gene a new obstacle starts with: the mean repulsive gene of `genes`, so it
/// repels like an average known obstacle.
pub fn mean_repulsive_gene(genes: &[f64]) -> f64 {
    let known = &genes[1.min(genes.len())..];
    if known.is_empty() {
        default_repulsive_gene()
    } else {
        known.iter().sum::<f64>() / known.len() as f64
    }
}

/// Genes are log10 of (gamma, beta_1, ..., beta_m); alpha stays 1.
pub fn weights_from_genes(genes: &[f64], n_obstacles: usize) -> Weights {
    let identity: Vec<Option<usize>> = (0..n_obstacles).map(Some).collect();
    weights_for(genes, &identity)
}

/// Weights for a world whose obstacle `i` has repulsive gene `gene_of_index[i]`
/// (`None`: an obstacle the chromosome does not know, which gets the mean beta).
pub fn weights_for(genes: &[f64], gene_of_index: &[Option<usize>]) -> Weights {
    let gamma = 10f64.powf(genes.first().copied().unwrap_or_else(default_directive_gene));
    let known: Vec<f64> = genes.iter().skip(1).map(|g| 10f64.powf(*g)).collect();
    let default_repulsive =
        if known.is_empty() { DEFAULT_REPULSIVE } else { known.iter().sum::<f64>() / known.len() as f64 };
    let betas =
        gene_of_index.iter().map(|g| g.and_then(|g| known.get(g).copied()).unwrap_or(default_repulsive)).collect();
    Weights { attractive: 1.0, directive: gamma, repulsive: betas, default_repulsive }
}

/// Inverse of [`weights_from_genes`] (alpha is divided out).
pub fn genes_from_weights(w: &Weights, n_obstacles: usize) -> Vec<f64> {
    let a = if w.attractive > 0.0 { w.attractive } else { 1.0 };
    let lg = |x: f64| (x / a).max(1e-12).log10();
    let mut g = vec![lg(w.directive)];
    g.extend((0..n_obstacles).map(|i| lg(w.repulsive(i))));
    g
}
