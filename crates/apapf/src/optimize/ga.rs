//! The genetic algorithm over force weights (paper section IV).
//!
//! A chromosome holds `log10` of the directive coefficient gamma and of every
//! repulsive coefficient beta_i; alpha is fixed to 1 because only the direction of
//! the total force steers the vehicle, so scaling every weight by one constant
//! changes no plan (fixing alpha loses nothing). Operators: uniform crossover
//! (probability 0.75), per-gene Gaussian mutation (probability 0.15), binary
//! tournament selection on fitness (the problem's cost of the three objectives) with NSGA-II
//! crowding distance over the objectives breaking near-ties, and elitism.
//!
//! The GA is generic over the evaluation: the caller turns genes into a plan and
//! objectives. Evaluations run in parallel (rayon) with one RNG per individual
//! derived from (seed, generation, index), so results do not depend on the
//! number of threads.

use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// GA parameters (defaults from the paper, section V).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GaConfig {
    pub population: usize,
    pub crossover_probability: f64,
    pub mutation_probability: f64,
    /// Standard deviation of the Gaussian mutation, in log10 units.
    pub mutation_sigma: f64,
    /// Individuals copied unchanged into the next generation.
    pub elites: usize,
    /// Two fitnesses closer than this (relative) are a tie, broken by crowding.
    pub crowding_tolerance: f64,
    /// Range of every gene (log10 of the weight).
    pub gene_min: f64,
    pub gene_max: f64,
}

impl Default for GaConfig {
    fn default() -> Self {
        GaConfig {
            population: 200,
            crossover_probability: 0.75,
            mutation_probability: 0.15,
            mutation_sigma: 0.25,
            elites: 4,
            crowding_tolerance: 0.02,
            gene_min: -1.0,
            gene_max: 2.7,
        }
    }
}

impl GaConfig {
    pub fn validate(&self) -> crate::Result<()> {
        let e = |f: &str, r: &str| Err(crate::Error::argument(f, r.to_string()));
        if self.population < 2 {
            return e("population", "must be at least 2");
        }
        for (n, p) in
            [("crossover_probability", self.crossover_probability), ("mutation_probability", self.mutation_probability)]
        {
            if !(0.0..=1.0).contains(&p) {
                return e(n, "must be in [0, 1]");
            }
        }
        if !(self.mutation_sigma.is_finite() && self.mutation_sigma >= 0.0) {
            return e("mutation_sigma", "must be finite and >= 0");
        }
        if self.elites >= self.population {
            return e("elites", "must be below the population size");
        }
        if !(self.gene_min.is_finite() && self.gene_max.is_finite() && self.gene_min < self.gene_max) {
            return e("gene_min", "gene range must be finite with min < max");
        }
        Ok(())
    }
}

/// What one evaluation returns.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation<P> {
    /// Valid by the validity checker; invalid ones never win.
    pub valid: bool,
    /// The three objectives (length, safety, smoothness terms); lower is better.
    /// Crowding distance is measured over them.
    pub objectives: [f64; 3],
    /// The problem's objective of them ([`crate::problem::Objective::cost`]): the fitness.
    pub cost: f64,
    /// For invalid plans: how far from success (e.g. remaining distance), to rank them.
    pub shortfall: f64,
    /// Whatever the caller keeps with the evaluation (the plan).
    pub payload: P,
}

impl<P> Evaluation<P> {
    /// Scalar fitness: the cost, the same number the best plan is chosen by and the
    /// evaluator reports; infinite when invalid.
    pub fn fitness(&self) -> f64 {
        if self.valid {
            self.cost
        } else {
            f64::INFINITY
        }
    }
}

/// One member of the population.
#[derive(Clone, Debug, PartialEq)]
pub struct Individual<P> {
    pub genes: Vec<f64>,
    pub eval: Evaluation<P>,
    pub crowding: f64,
}

/// `a` better than `b`: valid first, then lower fitness, then smaller shortfall.
fn better<P>(a: &Individual<P>, b: &Individual<P>, tol: f64) -> bool {
    match (a.eval.valid, b.eval.valid) {
        (true, false) => true,
        (false, true) => false,
        (false, false) => a.eval.shortfall < b.eval.shortfall,
        (true, true) => {
            let (fa, fb) = (a.eval.fitness(), b.eval.fitness());
            if (fa - fb).abs() <= tol * fa.abs().max(fb.abs()) {
                a.crowding > b.crowding
            } else {
                fa < fb
            }
        }
    }
}

/// Total order used for elitism and for the best individual.
fn rank_cmp<P>(a: &Individual<P>, b: &Individual<P>) -> std::cmp::Ordering {
    (!a.eval.valid)
        .cmp(&!b.eval.valid)
        .then(a.eval.fitness().total_cmp(&b.eval.fitness()))
        .then(a.eval.shortfall.total_cmp(&b.eval.shortfall))
}

/// NSGA-II crowding distance over the objectives of the valid individuals
/// (boundary individuals get infinity; invalid ones 0).
pub fn crowding_distances<P>(pop: &mut [Individual<P>]) {
    for ind in pop.iter_mut() {
        ind.crowding = 0.0;
    }
    let valid: Vec<usize> = (0..pop.len()).filter(|&i| pop[i].eval.valid).collect();
    if valid.len() < 3 {
        for &i in &valid {
            pop[i].crowding = f64::INFINITY;
        }
        return;
    }
    for m in 0..3 {
        let mut idx = valid.clone();
        idx.sort_by(|&a, &b| pop[a].eval.objectives[m].total_cmp(&pop[b].eval.objectives[m]));
        let lo = pop[idx[0]].eval.objectives[m];
        let hi = pop[idx[idx.len() - 1]].eval.objectives[m];
        pop[idx[0]].crowding = f64::INFINITY;
        pop[idx[idx.len() - 1]].crowding = f64::INFINITY;
        let span = hi - lo;
        if span <= 0.0 {
            continue;
        }
        for k in 1..idx.len() - 1 {
            let gap = pop[idx[k + 1]].eval.objectives[m] - pop[idx[k - 1]].eval.objectives[m];
            pop[idx[k]].crowding += gap / span;
        }
    }
}

/// Uniform crossover: each gene from either parent with probability 1/2.
pub fn uniform_crossover<R: Rng + ?Sized>(a: &[f64], b: &[f64], rng: &mut R) -> (Vec<f64>, Vec<f64>) {
    let mut c1 = a.to_vec();
    let mut c2 = b.to_vec();
    for i in 0..a.len().min(b.len()) {
        if rng.random_bool(0.5) {
            c1[i] = b[i];
            c2[i] = a[i];
        }
    }
    (c1, c2)
}

/// Standard normal sample (Box-Muller), so the GA needs no extra crate.
fn standard_normal<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Gaussian mutation: each gene, with probability `p`, gets N(0, sigma) added;
/// the result is clamped to [min, max].
pub fn gaussian_mutation<R: Rng + ?Sized>(genes: &mut [f64], p: f64, sigma: f64, min: f64, max: f64, rng: &mut R) {
    for g in genes.iter_mut() {
        if rng.random_bool(p) {
            *g = (*g + sigma * standard_normal(rng)).clamp(min, max);
        }
    }
}

/// Seed of the RNG for individual `index` of generation `generation`.
pub fn individual_seed(seed: u64, generation: u64, index: usize) -> u64 {
    // SplitMix64 of the three, so neighbouring individuals get unrelated streams.
    let mut z =
        seed ^ generation.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (index as u64).wrapping_mul(0xD1B5_4A32_D192_ED03);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The population and its evolution. `P` is the caller's payload (the plan).
#[derive(Clone)]
pub struct GeneticAlgorithm<P> {
    pub config: GaConfig,
    seed: u64,
    rng: ChaCha8Rng,
    generation: u64,
    evaluations: u64,
    /// Shared, so that a snapshot of the GA (taken before each generation, to go back
    /// to when the generation is abandoned) costs no copy of the plans it holds.
    population: Arc<Vec<Individual<P>>>,
}

impl<P: Clone + Send + Sync> GeneticAlgorithm<P> {
    pub fn new(config: GaConfig, seed: u64) -> crate::Result<Self> {
        config.validate()?;
        Ok(GeneticAlgorithm {
            config,
            seed,
            rng: ChaCha8Rng::seed_from_u64(seed),
            generation: 0,
            evaluations: 0,
            population: Arc::new(Vec::new()),
        })
    }

    pub fn generation(&self) -> u64 {
        self.generation
    }

    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    pub fn population(&self) -> &[Individual<P>] {
        &self.population
    }

    /// The best individual so far (valid ones first).
    pub fn best(&self) -> Option<&Individual<P>> {
        self.population.iter().min_by(|a, b| rank_cmp(a, b))
    }

    fn evaluate_all<F>(
        &mut self,
        genomes: Vec<Vec<f64>>,
        pool: Option<&rayon::ThreadPool>,
        eval: &F,
    ) -> Vec<Individual<P>>
    where
        F: Fn(&[f64], &mut ChaCha8Rng) -> Evaluation<P> + Sync,
    {
        let (seed, gen) = (self.seed, self.generation);
        let one = |(i, g): (usize, Vec<f64>)| {
            let mut rng = ChaCha8Rng::seed_from_u64(individual_seed(seed, gen, i));
            let e = eval(&g, &mut rng);
            Individual { genes: g, eval: e, crowding: 0.0 }
        };
        // Without a pool everything runs on the calling thread (not on rayon's global
        // pool, which has a thread per core): one thread means one thread.
        let out: Vec<Individual<P>> = match pool {
            Some(p) => p.install(|| genomes.into_par_iter().enumerate().map(one).collect()),
            None => genomes.into_iter().enumerate().map(one).collect(),
        };
        self.evaluations += out.len() as u64;
        out
    }

    /// Creates and evaluates the first population: `seeds` first (e.g. the default
    /// weights, or the best weights of an earlier run), the rest uniform in the range.
    pub fn initialize<F>(&mut self, n_genes: usize, seeds: &[Vec<f64>], pool: Option<&rayon::ThreadPool>, eval: &F)
    where
        F: Fn(&[f64], &mut ChaCha8Rng) -> Evaluation<P> + Sync,
    {
        let c = self.config.clone();
        let mut genomes: Vec<Vec<f64>> = seeds
            .iter()
            .take(c.population)
            .map(|s| {
                let mut g = s.clone();
                g.resize(n_genes, 0.5 * (c.gene_min + c.gene_max));
                g
            })
            .collect();
        while genomes.len() < c.population {
            genomes.push((0..n_genes).map(|_| self.rng.random_range(c.gene_min..c.gene_max)).collect());
        }
        let mut population = self.evaluate_all(genomes, pool, eval);
        crowding_distances(&mut population);
        self.population = Arc::new(population);
        self.generation = 1;
    }

    /// Lets the caller shrink what the evaluations hold (a planner drops the plans it
    /// has taken what it needs from); genes and scores stay as they are.
    pub fn for_each_payload(&mut self, mut f: impl FnMut(&mut P)) {
        for ind in Arc::make_mut(&mut self.population) {
            f(&mut ind.eval.payload);
        }
    }

    /// Adds one gene with `value` to every individual (a new obstacle's weight); the
    /// evaluations are stale afterwards, so call [`GeneticAlgorithm::reevaluate`].
    pub fn append_gene(&mut self, value: f64) {
        for ind in Arc::make_mut(&mut self.population) {
            ind.genes.push(value);
        }
    }

    /// Removes gene `index` from every individual that has it (a removed obstacle's
    /// weight); the evaluations are stale afterwards, as after [`append_gene`](Self::append_gene).
    pub fn remove_gene(&mut self, index: usize) {
        for ind in Arc::make_mut(&mut self.population) {
            if index < ind.genes.len() {
                ind.genes.remove(index);
            }
        }
    }

    /// Replaces the evaluation of the whole population (after the world changed),
    /// keeping the genes.
    pub fn reevaluate<F>(&mut self, pool: Option<&rayon::ThreadPool>, eval: &F)
    where
        F: Fn(&[f64], &mut ChaCha8Rng) -> Evaluation<P> + Sync,
    {
        let genomes: Vec<Vec<f64>> = self.population.iter().map(|i| i.genes.clone()).collect();
        let mut population = self.evaluate_all(genomes, pool, eval);
        crowding_distances(&mut population);
        self.population = Arc::new(population);
    }

    fn tournament(&mut self) -> usize {
        let n = self.population.len();
        let a = self.rng.random_range(0..n);
        let b = self.rng.random_range(0..n);
        if better(&self.population[a], &self.population[b], self.config.crowding_tolerance) {
            a
        } else {
            b
        }
    }

    /// One generation: elites survive, the rest are children of tournament-selected
    /// parents by uniform crossover and Gaussian mutation; children are evaluated.
    pub fn step<F>(&mut self, pool: Option<&rayon::ThreadPool>, eval: &F)
    where
        F: Fn(&[f64], &mut ChaCha8Rng) -> Evaluation<P> + Sync,
    {
        if self.population.is_empty() {
            return;
        }
        let c = self.config.clone();
        let mut order: Vec<usize> = (0..self.population.len()).collect();
        order.sort_by(|&a, &b| rank_cmp(&self.population[a], &self.population[b]));
        let elites: Vec<Individual<P>> = order.iter().take(c.elites).map(|&i| self.population[i].clone()).collect();
        let mut children = Vec::with_capacity(c.population);
        while children.len() + elites.len() < c.population {
            let pa = self.tournament();
            let pb = self.tournament();
            let (mut c1, mut c2) = if self.rng.random_bool(c.crossover_probability) {
                uniform_crossover(&self.population[pa].genes, &self.population[pb].genes, &mut self.rng)
            } else {
                (self.population[pa].genes.clone(), self.population[pb].genes.clone())
            };
            gaussian_mutation(&mut c1, c.mutation_probability, c.mutation_sigma, c.gene_min, c.gene_max, &mut self.rng);
            gaussian_mutation(&mut c2, c.mutation_probability, c.mutation_sigma, c.gene_min, c.gene_max, &mut self.rng);
            children.push(c1);
            if children.len() + elites.len() < c.population {
                children.push(c2);
            }
        }
        let mut next = elites;
        next.extend(self.evaluate_all(children, pool, eval));
        crowding_distances(&mut next);
        self.population = Arc::new(next);
        self.generation += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eval_sphere(g: &[f64], _rng: &mut ChaCha8Rng) -> Evaluation<()> {
        let s: f64 = g.iter().map(|x| (x - 1.0) * (x - 1.0)).sum();
        Evaluation { valid: g[0] > -0.5, objectives: [s, 0.0, 0.0], cost: s, shortfall: -g[0], payload: () }
    }

    #[test]
    fn uniform_crossover_takes_each_gene_from_a_parent() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let a = vec![0.0; 50];
        let b = vec![1.0; 50];
        let (c1, c2) = uniform_crossover(&a, &b, &mut rng);
        let ones = c1.iter().filter(|&&x| x == 1.0).count();
        assert!(ones > 10 && ones < 40, "about half from each parent: {ones}");
        for i in 0..50 {
            assert_eq!(c1[i] + c2[i], 1.0, "complementary children");
        }
    }

    #[test]
    fn gaussian_mutation_rate_and_bounds() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let mut changed = 0;
        let n = 20_000;
        let mut g = vec![0.0; n];
        gaussian_mutation(&mut g, 0.15, 0.3, -10.0, 10.0, &mut rng);
        for x in &g {
            if *x != 0.0 {
                changed += 1;
            }
        }
        let rate = changed as f64 / n as f64;
        assert!((rate - 0.15).abs() < 0.01, "{rate}");
        let mutated: Vec<f64> = g.iter().copied().filter(|x| *x != 0.0).collect();
        let sd = (mutated.iter().map(|x| x * x).sum::<f64>() / mutated.len() as f64).sqrt();
        assert!((sd - 0.3).abs() < 0.02, "sigma 0.3: {sd}");
        let mut h = vec![0.0; 1000];
        gaussian_mutation(&mut h, 1.0, 5.0, -0.5, 0.5, &mut rng);
        assert!(h.iter().all(|x| (-0.5..=0.5).contains(x)), "clamped to the gene range");
    }

    #[test]
    fn crowding_marks_boundaries_infinite() {
        let mk = |o: [f64; 3]| Individual {
            genes: vec![],
            eval: Evaluation { valid: true, objectives: o, cost: o.iter().sum(), shortfall: 0.0, payload: () },
            crowding: 0.0,
        };
        let mut pop = vec![mk([0.0, 3.0, 1.0]), mk([1.0, 2.0, 1.0]), mk([2.0, 1.0, 1.0]), mk([3.0, 0.0, 1.0])];
        crowding_distances(&mut pop);
        assert!(pop[0].crowding.is_infinite() && pop[3].crowding.is_infinite());
        assert!((pop[1].crowding - (2.0 / 3.0 + 2.0 / 3.0)).abs() < 1e-12, "{}", pop[1].crowding);
    }

    #[test]
    fn elitism_never_loses_the_best_and_it_improves() {
        let cfg = GaConfig { population: 40, ..Default::default() };
        let mut ga = GeneticAlgorithm::new(cfg, 3).unwrap();
        ga.initialize(4, &[], None, &eval_sphere);
        let mut best = ga.best().unwrap().eval.fitness();
        let first = best;
        for _ in 0..30 {
            ga.step(None, &eval_sphere);
            let b = ga.best().unwrap().eval.fitness();
            assert!(b <= best, "best never gets worse: {b} > {best}");
            best = b;
        }
        assert!(best < first * 0.2, "{first} -> {best}");
    }

    #[test]
    fn same_seed_same_result_any_thread_count() {
        let cfg = GaConfig { population: 30, ..Default::default() };
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let mut ga = GeneticAlgorithm::new(cfg.clone(), 9).unwrap();
            ga.initialize(3, &[vec![0.0, 0.0, 0.0]], Some(&pool), &eval_sphere);
            for _ in 0..5 {
                ga.step(Some(&pool), &eval_sphere);
            }
            ga.population().iter().map(|i| i.genes.clone()).collect::<Vec<_>>()
        };
        assert_eq!(run(1), run(2));
    }
}
