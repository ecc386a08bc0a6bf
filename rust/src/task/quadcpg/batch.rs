//! N `QuadCPG-v0` environments stepped in parallel (rayon) with Gymnasium's NEXT_STEP
//! autoreset, as [`crate::task::batch::Batch`] does for `QuadTrot-v0`. Every sub-environment
//! owns its state and generator, so the results are bit-identical to N single environments
//! with the same seeds, whatever the number of threads.

use std::sync::Arc;

use rayon::prelude::*;

use crate::error::Error;
use crate::task::batch::thread_pool;
use crate::task::quadcpg::env::{CpgStep, CpgSummary, QuadCpgEnv};
use crate::task::quadcpg::QuadCpgConfig;

/// A batch of `QuadCPG-v0` environments.
pub struct CpgBatch {
    envs: Vec<QuadCpgEnv>,
    pending_reset: Vec<bool>,
    pool: rayon::ThreadPool,
    obs_dim: usize,
    /// Observations, row-major (n, observation_dim).
    pub observations: Vec<f64>,
    /// Per-sub-env step results of the last call.
    pub results: Vec<CpgStep>,
    /// Per-sub-env episode summaries, valid where the episode just ended.
    pub summaries: Vec<CpgSummary>,
    /// Whether each sub-env was reset by the last step (NEXT_STEP autoreset).
    pub was_reset: Vec<bool>,
}

impl CpgBatch {
    /// `n` copies of the environment on a pool of `threads` workers (0 = one per core);
    /// sub-env `i` starts from seed `i` until the first seeded reset.
    pub fn new(config: QuadCpgConfig, n: usize, threads: usize) -> Result<CpgBatch, Error> {
        if n == 0 {
            return Err(Error::invalid("num_envs", 0, "at least 1"));
        }
        let model = Arc::new(config.build_model()?);
        let obs_dim = config.observation_dim();
        let env = QuadCpgEnv::new(Arc::new(config), model)?;
        let summary = env.summary();
        let envs = (0..n)
            .map(|i| {
                let mut e = env.clone();
                e.reset(i as u64);
                e
            })
            .collect();
        Ok(CpgBatch {
            envs,
            pending_reset: vec![false; n],
            pool: thread_pool(threads)?,
            obs_dim,
            observations: vec![0.0; n * obs_dim],
            results: vec![CpgStep::ZERO; n],
            summaries: vec![summary; n],
            was_reset: vec![false; n],
        })
    }

    /// Number of sub-environments.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Whether the batch is empty (never: construction requires n ≥ 1).
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// Observation components per sub-env.
    pub fn observation_dim(&self) -> usize {
        self.obs_dim
    }

    /// Action components per sub-env.
    pub fn action_dim(&self) -> usize {
        self.envs[0].config().action_dim()
    }

    /// Resets every sub-env, sub-env `i` with `seeds[i]` (or continuing its generator).
    pub fn reset(&mut self, seeds: Option<&[u64]>) -> Result<(), Error> {
        if let Some(s) = seeds {
            if s.len() != self.envs.len() {
                return Err(Error::invalid(
                    "seed",
                    format!("{} seeds", s.len()),
                    &format!("{} seeds", self.envs.len()),
                ));
            }
        }
        let d = self.obs_dim;
        let obs = &mut self.observations;
        self.pool.install(|| {
            self.envs
                .par_iter_mut()
                .zip(obs.par_chunks_mut(d))
                .enumerate()
                .for_each(|(i, (env, o))| {
                    match seeds {
                        Some(s) => env.reset(s[i]),
                        None => env.reset_with_rng(),
                    }
                    env.observation(o);
                })
        });
        self.pending_reset.fill(false);
        Ok(())
    }

    /// Resets at once the sub-envs whose episode ended in the last step (the same-step reset
    /// Stable-Baselines3 expects) and updates their observations; returns which were reset.
    pub fn reset_finished(&mut self) -> Vec<bool> {
        let reset = self.pending_reset.clone();
        let d = self.obs_dim;
        for (i, env) in self.envs.iter_mut().enumerate() {
            if self.pending_reset[i] {
                env.reset_with_rng();
                env.observation(&mut self.observations[i * d..(i + 1) * d]);
                self.pending_reset[i] = false;
            }
        }
        reset
    }

    /// Steps every sub-env with its row of `actions` (row-major (n, action_dim)), checked for
    /// shape and finiteness before anything is simulated.
    pub fn step(&mut self, actions: &[f64]) -> Result<(), Error> {
        let k = self.action_dim();
        let n = self.envs.len();
        if actions.len() != n * k {
            return Err(Error::invalid(
                "actions",
                format!("{} values", actions.len()),
                &format!("shape ({n}, {k})"),
            ));
        }
        crate::error::check_finite("actions", actions)?;
        let d = self.obs_dim;
        let obs = &mut self.observations;
        let results = &mut self.results;
        let summaries = &mut self.summaries;
        let was_reset = &mut self.was_reset;
        let pending = &mut self.pending_reset;
        self.pool.install(|| {
            self.envs
                .par_iter_mut()
                .zip(obs.par_chunks_mut(d))
                .zip(actions.par_chunks(k))
                .zip(results.par_iter_mut())
                .zip(summaries.par_iter_mut())
                .zip(was_reset.par_iter_mut())
                .zip(pending.par_iter_mut())
                .try_for_each(|((((((env, o), a), r), s), reset), p)| {
                    if *p {
                        env.reset_with_rng();
                        *r = CpgStep {
                            command: env.command(),
                            ..CpgStep::ZERO
                        };
                        *reset = true;
                        *p = false;
                    } else {
                        *r = env.step(a)?;
                        *reset = false;
                        if r.terminated || r.truncated {
                            *s = env.summary();
                            *p = true;
                        }
                    }
                    env.observation(o);
                    Ok(())
                })
        })
    }
}
