//! The "dense dry packing" benchmark workload of `docs/benchmarks.md#2-dense-dry-packing` (the `cargo xtask bench` dry rows).
//!
//! | item | value (see [`DenseBedConfig::default`]) |
//! |---|---|
//! | particles | spheres moving in the plane ([`ParticleShape::Sphere`]), 2650 kg/m3, radii uniform in 0.5-0.8 mm from a seeded ChaCha8 stream |
//! | start | hexagonal lattice, spacing 1.62 mm, 200 columns x 50 rows (N = 10^4) in a box of four segment walls |
//! | contact | linear, contact normal stiffness 300 N/m (each material holds 600 N/m: two springs in series), shear stiffness equal to the normal one, normal dashpot for restitution 0.5, Coulomb friction 0.5 |
//! | loading | gravity 9.81 m/s2 downwards |
//! | time | fixed step 6e-6 s ([`TimeStepControl::Fixed`]), Verlet skin 0.2 mm |
//!
//! Larger beds are `copies` of the settled 10^4 bed placed side by side in one wide box (10 copies
//! for 10^5, 100 for 10^6) and settled again briefly: each copy is already at rest, only the seams
//! between copies (where the inner walls were) rearrange a little.
//!
//! ```no_run
//! use hfdem_bench::dry::{DenseBed, DenseBedConfig, SettleOptions};
//! // The settled 10^4 bed (about 6 x 10^4 steps) ...
//! let base = DenseBed::settled(DenseBedConfig::default()).unwrap();
//! // ... tiled ten times into a 10^5 bed, briefly settled again.
//! let mut big = DenseBed::tiled(&base.snapshot(), 10).unwrap();
//! big.settle(SettleOptions::after_tiling()).unwrap();
//! big.pipeline.run_steps(&mut big.state, 100).unwrap();
//! println!("coordination {:.2}", big.coordination());
//! ```
//!
//! A settled bed can be kept as a [`BedSnapshot`] (kinematics, radii and the pair shear history;
//! about 1.3 MB for 10^4 particles) so that the benchmark settles the 10^4 bed once and its child
//! processes tile it.

use hfdem_core::{
    DVec2, Material, ParticleShape, ParticleSpec, Pipeline, PipelineError, Stage, State,
    TimeStepControl, Wall,
};
use hfdem_particles::{Gravity, Leapfrog, LinearContact, LinearContactParams};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::io::{self, Read, Write};

/// Parameters of the dense dry packing; [`Default`] is the workload of `docs/benchmarks.md#2-dense-dry-packing`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DenseBedConfig {
    /// Seed of the radius stream (ChaCha8).
    pub seed: u64,
    /// Lattice columns of one bed.
    pub columns: usize,
    /// Lattice rows of one bed.
    pub rows: usize,
    /// Lattice spacing (distance between neighbouring lattice sites), m.
    pub spacing_m: f64,
    /// Smallest radius, m.
    pub radius_min_m: f64,
    /// Largest radius, m (the radius is uniform in `[radius_min_m, radius_max_m)`).
    pub radius_max_m: f64,
    /// Particle density, kg/m3 (sphere mass `4/3 pi r^3 rho`).
    pub density_kg_m3: f64,
    /// Normal stiffness of a contact, N/m. The material holds twice this value, since a contact
    /// mixes the stiffnesses of its two sides in series (walls use the same material).
    pub contact_stiffness_n_m: f64,
    /// Shear over normal stiffness.
    pub shear_to_normal_stiffness: f64,
    /// Normal coefficient of restitution, in (0, 1]; sets the normal damping ratio
    /// `beta = -ln e / sqrt(pi^2 + ln^2 e)`.
    pub restitution: f64,
    /// Coulomb friction coefficient (particles and walls).
    pub friction: f64,
    /// Gravity magnitude, m/s2 (pointing to -y).
    pub gravity_m_s2: f64,
    /// Fixed time step, s.
    pub dt_s: f64,
    /// Verlet skin, m.
    pub skin_m: f64,
}

impl Default for DenseBedConfig {
    fn default() -> Self {
        Self {
            seed: 0x00de_5eb0,
            columns: 200,
            rows: 50,
            spacing_m: 1.62e-3,
            radius_min_m: 0.5e-3,
            radius_max_m: 0.8e-3,
            density_kg_m3: 2650.0,
            contact_stiffness_n_m: 300.0,
            shear_to_normal_stiffness: 1.0,
            restitution: 0.5,
            friction: 0.5,
            gravity_m_s2: 9.81,
            dt_s: 6e-6,
            skin_m: 0.2e-3,
        }
    }
}

impl DenseBedConfig {
    /// Particles of one bed (`columns x rows`).
    pub fn particles_per_bed(&self) -> usize {
        self.columns * self.rows
    }

    /// Normal damping ratio for the configured restitution: `-ln e / sqrt(pi^2 + ln^2 e)`.
    pub fn damping_ratio(&self) -> f64 {
        let l = self.restitution.ln();
        -l / (std::f64::consts::PI.powi(2) + l * l).sqrt()
    }

    /// The one material of particles and walls (stiffnesses twice the contact value).
    pub fn material(&self) -> Material {
        Material {
            density_kg_m3: self.density_kg_m3,
            normal_stiffness_n_m: 2.0 * self.contact_stiffness_n_m,
            shear_stiffness_n_m: 2.0 * self.contact_stiffness_n_m * self.shear_to_normal_stiffness,
            friction: self.friction,
        }
    }

    /// Contact-stage parameters: normal dashpot from the restitution, no shear dashpot.
    pub fn contact_params(&self) -> LinearContactParams {
        LinearContactParams {
            normal_damping_ratio: self.damping_ratio(),
            shear_damping_ratio: 0.0,
            skin_m: self.skin_m,
        }
    }

    /// Width of one bed's box, m: the lattice plus half a spacing of play.
    pub fn bed_width_m(&self) -> f64 {
        (self.columns as f64 + 0.5) * self.spacing_m
    }

    /// Height of the box, m: the lattice plus one spacing of headroom.
    pub fn box_height_m(&self) -> f64 {
        self.spacing_m * (0.5 + (self.rows.max(1) - 1) as f64 * row_pitch() + 1.0)
    }

    /// The lattice radii, in particle order (row by row, left to right).
    pub fn radii(&self) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        (0..self.particles_per_bed())
            .map(|_| rng.random_range(self.radius_min_m..self.radius_max_m))
            .collect()
    }

    fn to_words(self) -> [u64; 14] {
        [
            self.seed,
            self.columns as u64,
            self.rows as u64,
            self.spacing_m.to_bits(),
            self.radius_min_m.to_bits(),
            self.radius_max_m.to_bits(),
            self.density_kg_m3.to_bits(),
            self.contact_stiffness_n_m.to_bits(),
            self.shear_to_normal_stiffness.to_bits(),
            self.restitution.to_bits(),
            self.friction.to_bits(),
            self.gravity_m_s2.to_bits(),
            self.dt_s.to_bits(),
            self.skin_m.to_bits(),
        ]
    }

    fn from_words(w: [u64; 14]) -> Self {
        let f = f64::from_bits;
        Self {
            seed: w[0],
            columns: w[1] as usize,
            rows: w[2] as usize,
            spacing_m: f(w[3]),
            radius_min_m: f(w[4]),
            radius_max_m: f(w[5]),
            density_kg_m3: f(w[6]),
            contact_stiffness_n_m: f(w[7]),
            shear_to_normal_stiffness: f(w[8]),
            restitution: f(w[9]),
            friction: f(w[10]),
            gravity_m_s2: f(w[11]),
            dt_s: f(w[12]),
            skin_m: f(w[13]),
        }
    }
}

/// Vertical distance between lattice rows over the spacing (`sqrt(3) / 2`).
fn row_pitch() -> f64 {
    0.75f64.sqrt()
}

/// How [`DenseBed::settle`] runs and when it stops.
///
/// The bed first moves freely for `quench_after` steps (it falls and packs under gravity with the
/// plain contact law), then kinetic-energy quenching takes over: the kinetic energy is sampled
/// every `check_every` steps and, each time a sample is lower than the one before while that one
/// was a rise (a peak of the energy has just passed), all velocities and spins are set to zero.
/// This removes the slowly decaying elastic "breathing" of the bed on its contact springs without
/// touching the contact law or the pipeline (a bed left to itself needs some 2 x 10^5 steps to
/// get below 10^-6; quenched, a few thousand steps reach round-off).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SettleOptions {
    /// Steps of free motion before quenching starts.
    pub quench_after: u64,
    /// Never stop before this many steps.
    pub min_steps: u64,
    /// Always stop after this many steps (settled or not).
    pub max_steps: u64,
    /// Steps between two kinetic-energy samples.
    pub check_every: u64,
    /// Settled when [`DenseBed::kinetic_energy_ratio`] is below this.
    pub tolerance: f64,
}

impl SettleOptions {
    /// Settling a bed from the loose lattice: it falls, packs (the neighbour list stops changing
    /// after about 4.5 x 10^4 steps) and is then quenched to rest.
    pub fn from_lattice() -> Self {
        Self {
            quench_after: 50_000,
            min_steps: 52_000,
            max_steps: 200_000,
            check_every: 50,
            tolerance: 1e-12,
        }
    }

    /// Settling a bed tiled from settled copies: only the seams between copies move, so it is
    /// quenched from the start and briefly.
    pub fn after_tiling() -> Self {
        Self {
            quench_after: 0,
            min_steps: 500,
            max_steps: 1_500,
            check_every: 50,
            tolerance: 1e-8,
        }
    }
}

/// What a settling run did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SettleReport {
    /// Steps run.
    pub steps: u64,
    /// Final [`DenseBed::kinetic_energy_ratio`].
    pub kinetic_energy_ratio: f64,
    /// Whether the tolerance was reached (false: stopped at `max_steps`).
    pub settled: bool,
}

/// A dense packing with its dry pipeline (gravity, linear contact, leapfrog) ready to step.
pub struct DenseBed {
    /// The parameters it was built with.
    pub config: DenseBedConfig,
    /// Beds side by side (1 for the plain 10^4 bed).
    pub copies: usize,
    /// The simulation state.
    pub state: State,
    /// The dry pipeline, with a fixed time step.
    pub pipeline: Pipeline,
}

impl std::fmt::Debug for DenseBed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DenseBed")
            .field("config", &self.config)
            .field("copies", &self.copies)
            .field("particles", &self.state.particles.len())
            .field("contacts", &self.state.contacts.len())
            .finish()
    }
}

impl DenseBed {
    /// The loose hexagonal lattice of one bed (not settled), pipeline built.
    pub fn lattice(config: DenseBedConfig) -> Result<Self, PipelineError> {
        let radii = config.radii();
        let s = config.spacing_m;
        let mut state = empty_state(&config, 1);
        let p = &mut state.particles;
        p.reserve(radii.len());
        for r in 0..config.rows {
            for c in 0..config.columns {
                let x = s * (0.5 + c as f64 + 0.5 * (r % 2) as f64);
                let y = s * (0.5 + r as f64 * row_pitch());
                let spec = sphere(DVec2::new(x, y), radii[r * config.columns + c]);
                p.push(spec, config.density_kg_m3);
            }
        }
        Self::with_pipeline(config, 1, state)
    }

    /// The settled 10^4 bed (for the default config): [`DenseBed::lattice`], then
    /// [`DenseBed::settle`] with [`SettleOptions::from_lattice`].
    pub fn settled(config: DenseBedConfig) -> Result<Self, PipelineError> {
        let mut bed = Self::lattice(config)?;
        bed.settle(SettleOptions::from_lattice())?;
        Ok(bed)
    }

    /// `copies` of a (settled) bed side by side in one box `copies` times as wide, with the pair
    /// shear history copied too; not settled again (call [`DenseBed::settle`] with
    /// [`SettleOptions::after_tiling`]). Particle `k * n + i` is particle `i` of copy `k`.
    ///
    /// Every other copy is the mirror image of the bed (`x -> width - x`, with velocities, spins,
    /// angles and shear forces reflected too), so that at each seam the particles that leaned on
    /// the same side wall meet their own mirror images at the same heights: the seams then need
    /// little rearranging, where plain repeats would meet a right edge with a left edge and slump.
    pub fn tiled(snapshot: &BedSnapshot, copies: usize) -> Result<Self, PipelineError> {
        let (config, total, state) = tile_state(snapshot, copies);
        Self::with_pipeline(config, total, state)
    }

    /// [`DenseBed::tiled`] taking the snapshot by value: it is freed before the pipeline is
    /// built, which lowers the peak memory of a small bed.
    pub fn tiled_from(snapshot: BedSnapshot, copies: usize) -> Result<Self, PipelineError> {
        let (config, total, state) = tile_state(&snapshot, copies);
        drop(snapshot);
        Self::with_pipeline(config, total, state)
    }

    /// The benchmark bed of `copies x 10^4` particles from scratch: settled base bed, tiled and
    /// settled again when `copies > 1`.
    pub fn build(config: DenseBedConfig, copies: usize) -> Result<Self, PipelineError> {
        let base = Self::settled(config)?;
        if copies == 1 {
            return Ok(base);
        }
        let snap = base.snapshot();
        drop(base);
        let mut bed = Self::tiled(&snap, copies)?;
        bed.settle(SettleOptions::after_tiling())?;
        Ok(bed)
    }

    fn with_pipeline(
        config: DenseBedConfig,
        copies: usize,
        mut state: State,
    ) -> Result<Self, PipelineError> {
        let pipeline = build_pipeline(&config, &mut state)?;
        Ok(Self {
            config,
            copies,
            state,
            pipeline,
        })
    }

    /// Runs the pipeline, quenching as [`SettleOptions`] describes, until
    /// [`DenseBed::kinetic_energy_ratio`] is below the tolerance (sampled every `check_every`
    /// steps, from `min_steps` on) or `max_steps` have run.
    pub fn settle(&mut self, opts: SettleOptions) -> Result<SettleReport, PipelineError> {
        let mut steps = 0;
        let every = opts.check_every.max(1);
        let (mut last, mut rising) = (f64::INFINITY, false);
        loop {
            let n = every.min(opts.max_steps - steps);
            self.pipeline.run_steps(&mut self.state, n)?;
            steps += n;
            let ratio = self.kinetic_energy_ratio();
            let settled = steps >= opts.min_steps && ratio < opts.tolerance;
            if settled || steps >= opts.max_steps {
                return Ok(SettleReport {
                    steps,
                    kinetic_energy_ratio: ratio,
                    settled,
                });
            }
            if steps >= opts.quench_after && rising && ratio < last {
                let p = &mut self.state.particles;
                p.velocity.fill(DVec2::ZERO);
                p.spin.fill(0.0);
            }
            rising = ratio > last;
            last = ratio;
        }
    }

    /// Kinetic energy over `N m g d` (N particles, mean mass m, gravity g, mean diameter d): the
    /// kinetic energy per particle measured against lifting an average particle by its diameter.
    pub fn kinetic_energy_ratio(&self) -> f64 {
        let p = &self.state.particles;
        let n = p.len();
        if n == 0 {
            return 0.0;
        }
        let mass: f64 = p.mass.iter().sum::<f64>() / n as f64;
        let diameter = 2.0 * p.radius.iter().sum::<f64>() / n as f64;
        self.state.kinetic_energy_j() / (n as f64 * mass * self.config.gravity_m_s2 * diameter)
    }

    /// Coordination number of the bed, see [`coordination_number`].
    pub fn coordination(&self) -> f64 {
        coordination_number(&self.state)
    }

    /// Neighbour-list rebuilds since the pipeline was built (its set-up build included).
    pub fn rebuilds(&self) -> u64 {
        self.pipeline
            .find::<LinearContact>()
            .map_or(0, LinearContact::rebuilds)
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.state.particles.len()
    }

    /// True when the bed has no particle.
    pub fn is_empty(&self) -> bool {
        self.state.particles.is_empty()
    }

    /// The bed's kinematics, radii and pair shear history.
    pub fn snapshot(&self) -> BedSnapshot {
        let p = &self.state.particles;
        let c = &self.state.contacts;
        BedSnapshot {
            config: self.config,
            copies: self.copies,
            radius: p.radius.clone(),
            position: p.position.clone(),
            velocity: p.velocity.clone(),
            spin: p.spin.clone(),
            angle: p.angle.clone(),
            pair_i: c.i.clone(),
            pair_j: c.j.clone(),
            shear: c.shear_force_n.clone(),
        }
    }
}

/// Coordination number `2 C / N`: `C` the particle-particle pairs of the contact list that
/// overlap (`|x_i - x_j| < r_i + r_j`, from the current positions, so it is right even before the
/// first step of a fresh pipeline), `N` all particles. Particle-wall contacts are
/// not counted (they belong to the box, not to the packing), so particles on the walls lower it
/// slightly compared with a periodic packing. Zero for an empty state.
pub fn coordination_number(state: &State) -> f64 {
    let n = state.particles.len();
    if n == 0 {
        return 0.0;
    }
    let (p, c) = (&state.particles, &state.contacts);
    let touching = (0..c.len())
        .filter(|&k| {
            let (i, j) = (c.i[k] as usize, c.j[k] as usize);
            let rsum = p.radius[i] + p.radius[j];
            p.position[i].distance_squared(p.position[j]) < rsum * rsum
        })
        .count();
    2.0 * touching as f64 / n as f64
}

/// The dry pipeline (gravity, linear contact, undamped leapfrog).
fn build_pipeline(config: &DenseBedConfig, state: &mut State) -> Result<Pipeline, PipelineError> {
    let stages: Vec<Box<dyn Stage>> = vec![
        Box::new(Gravity),
        Box::new(LinearContact::new(config.contact_params())),
        Box::new(Leapfrog::default()),
    ];
    Pipeline::build(stages, TimeStepControl::Fixed(config.dt_s), state)
}

/// The state of `copies` mirrored copies of a snapshot (see [`DenseBed::tiled`]): the config,
/// the total number of beds and the state.
fn tile_state(snapshot: &BedSnapshot, copies: usize) -> (DenseBedConfig, usize, State) {
    assert!(copies >= 1, "copies must be >= 1");
    let config = snapshot.config;
    let n = snapshot.radius.len();
    let width = config.bed_width_m() * snapshot.copies as f64;
    let mirror = |v: DVec2| DVec2::new(-v.x, v.y);
    let mut state = empty_state(&config, copies * snapshot.copies);
    let p = &mut state.particles;
    p.reserve(n * copies);
    for k in 0..copies {
        let flip = k % 2 == 1;
        let x0 = k as f64 * width;
        for i in 0..n {
            let (x, v) = (snapshot.position[i], snapshot.velocity[i]);
            let mut spec = sphere(DVec2::ZERO, snapshot.radius[i]);
            if flip {
                spec.position = DVec2::new(x0 + width - x.x, x.y);
                spec.velocity = mirror(v);
                spec.spin = -snapshot.spin[i];
            } else {
                spec.position = DVec2::new(x0 + x.x, x.y);
                spec.velocity = v;
                spec.spin = snapshot.spin[i];
            }
            p.push(spec, config.density_kg_m3);
        }
    }
    for k in 0..copies {
        let sign = if k % 2 == 1 { -1.0 } else { 1.0 };
        for (a, &th) in p.angle[k * n..(k + 1) * n].iter_mut().zip(&snapshot.angle) {
            *a = sign * th;
        }
    }
    // The pair history, offset per copy; stays sorted by (i, j) since copies are contiguous.
    let m = snapshot.pair_i.len();
    let c = &mut state.contacts;
    c.i.reserve_exact(m * copies);
    c.j.reserve_exact(m * copies);
    c.shear_force_n.reserve_exact(m * copies);
    for k in 0..copies {
        let off = (k * n) as u32;
        c.i.extend(snapshot.pair_i.iter().map(|&i| i + off));
        c.j.extend(snapshot.pair_j.iter().map(|&j| j + off));
        if k % 2 == 1 {
            c.shear_force_n
                .extend(snapshot.shear.iter().map(|&f| mirror(f)));
        } else {
            c.shear_force_n.extend_from_slice(&snapshot.shear);
        }
    }
    (config, copies * snapshot.copies, state)
}

fn sphere(position: DVec2, radius_m: f64) -> ParticleSpec {
    ParticleSpec {
        position,
        velocity: DVec2::ZERO,
        spin: 0.0,
        radius_m,
        material: 0,
        shape: ParticleShape::Sphere,
        fixed: false,
    }
}

/// State with the material, gravity and the four walls of a box `copies` beds wide.
fn empty_state(config: &DenseBedConfig, copies: usize) -> State {
    let mut state = State::new(vec![config.material()]);
    state.gravity_m_s2 = DVec2::new(0.0, -config.gravity_m_s2);
    let w = config.bed_width_m() * copies as f64;
    let h = config.box_height_m();
    let (a, b, c, d) = (
        DVec2::ZERO,
        DVec2::new(w, 0.0),
        DVec2::new(w, h),
        DVec2::new(0.0, h),
    );
    for (s, e) in [(a, b), (b, c), (c, d), (d, a)] {
        state.walls.push(Wall::segment(s, e, 0));
    }
    state
}

/// A bed's kinematics, radii and pair shear history (wall-contact history is not kept), to tile
/// it or to keep it on disk in a small binary format ([`BedSnapshot::write`]).
#[derive(Debug, Clone, PartialEq)]
pub struct BedSnapshot {
    /// The parameters of the bed.
    pub config: DenseBedConfig,
    /// Beds side by side in it.
    pub copies: usize,
    /// Radii, m.
    pub radius: Vec<f64>,
    /// Centres, m.
    pub position: Vec<DVec2>,
    /// Velocities, m/s.
    pub velocity: Vec<DVec2>,
    /// Spins, rad/s.
    pub spin: Vec<f64>,
    /// Rotation angles, rad.
    pub angle: Vec<f64>,
    /// First particle of each candidate pair.
    pub pair_i: Vec<u32>,
    /// Second particle of each candidate pair.
    pub pair_j: Vec<u32>,
    /// Shear force history of each pair, N.
    pub shear: Vec<DVec2>,
}

const MAGIC: &[u8; 8] = b"HFDBED01";

impl BedSnapshot {
    /// Writes the snapshot (little-endian, exact bits).
    pub fn write(&self, w: &mut impl Write) -> io::Result<()> {
        let mut buf = Vec::with_capacity(64 + self.radius.len() * 56 + self.pair_i.len() * 24);
        buf.extend_from_slice(MAGIC);
        for x in self.config.to_words() {
            buf.extend_from_slice(&x.to_le_bytes());
        }
        for x in [
            self.copies as u64,
            self.radius.len() as u64,
            self.pair_i.len() as u64,
        ] {
            buf.extend_from_slice(&x.to_le_bytes());
        }
        let mut f = |x: f64| buf.extend_from_slice(&x.to_bits().to_le_bytes());
        self.radius.iter().for_each(|&x| f(x));
        for v in [&self.position, &self.velocity] {
            v.iter().for_each(|x| {
                f(x.x);
                f(x.y)
            });
        }
        self.spin.iter().for_each(|&x| f(x));
        self.angle.iter().for_each(|&x| f(x));
        self.shear.iter().for_each(|x| {
            f(x.x);
            f(x.y)
        });
        for v in [&self.pair_i, &self.pair_j] {
            v.iter()
                .for_each(|x| buf.extend_from_slice(&x.to_le_bytes()));
        }
        w.write_all(&buf)
    }

    /// Reads a snapshot written by [`BedSnapshot::write`] (streaming: no copy of the whole file).
    pub fn read(r: &mut impl Read) -> io::Result<Self> {
        let bad = |what: &str| io::Error::new(io::ErrorKind::InvalidData, what.to_string());
        let mut magic = [0u8; 8];
        r.read_exact(&mut magic)?;
        if &magic != MAGIC {
            return Err(bad("not a dense-bed snapshot (bad magic)"));
        }
        let mut words = |k: usize| -> io::Result<Vec<u64>> {
            let mut buf = vec![0u8; 8 * k];
            r.read_exact(&mut buf)?;
            Ok(buf
                .chunks_exact(8)
                .map(|c| u64::from_le_bytes(c.try_into().unwrap()))
                .collect())
        };
        let head = words(17)?;
        let mut cw = [0u64; 14];
        cw.copy_from_slice(&head[..14]);
        let (copies, n, m) = (head[14] as usize, head[15] as usize, head[16] as usize);
        if n > u32::MAX as usize || m > u32::MAX as usize {
            return Err(bad("snapshot sizes out of range"));
        }
        let mut floats = |k: usize| -> io::Result<Vec<f64>> {
            Ok(words(k)?.into_iter().map(f64::from_bits).collect())
        };
        let vecs = |v: Vec<f64>| -> Vec<DVec2> {
            v.chunks_exact(2).map(|c| DVec2::new(c[0], c[1])).collect()
        };
        let radius = floats(n)?;
        let position = vecs(floats(2 * n)?);
        let velocity = vecs(floats(2 * n)?);
        let spin = floats(n)?;
        let angle = floats(n)?;
        let shear = vecs(floats(2 * m)?);
        let mut u32s = |k: usize| -> io::Result<Vec<u32>> {
            let mut buf = vec![0u8; 4 * k];
            r.read_exact(&mut buf)?;
            Ok(buf
                .chunks_exact(4)
                .map(|c| u32::from_le_bytes(c.try_into().unwrap()))
                .collect())
        };
        let pair_i = u32s(m)?;
        let pair_j = u32s(m)?;
        Ok(Self {
            config: DenseBedConfig::from_words(cw),
            copies,
            radius,
            position,
            velocity,
            spin,
            angle,
            pair_i,
            pair_j,
            shear,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> DenseBedConfig {
        DenseBedConfig {
            columns: 20,
            rows: 6,
            ..Default::default()
        }
    }

    #[test]
    fn damping_ratio_gives_the_restitution() {
        let c = DenseBedConfig::default();
        let b = c.damping_ratio();
        let e = (-std::f64::consts::PI * b / (1.0 - b * b).sqrt()).exp();
        assert!((e - 0.5).abs() < 1e-12, "{e}");
    }

    #[test]
    fn lattice_has_no_overlap_and_fits_the_box() {
        let bed = DenseBed::lattice(DenseBedConfig::default()).unwrap();
        assert_eq!(bed.len(), 10_000);
        assert_eq!(bed.state.contacts.active_count(), 0);
        let (w, h) = (bed.config.bed_width_m(), bed.config.box_height_m());
        let p = &bed.state.particles;
        for i in 0..p.len() {
            let (x, r) = (p.position[i], p.radius[i]);
            assert!(x.x - r > 0.0 && x.x + r < w && x.y - r > 0.0 && x.y + r < h);
            assert!((0.5e-3..0.8e-3).contains(&r));
        }
    }

    #[test]
    fn snapshot_round_trips_and_tiles() {
        let mut bed = DenseBed::lattice(small()).unwrap();
        bed.pipeline.run_steps(&mut bed.state, 3000).unwrap();
        let snap = bed.snapshot();
        let mut bytes = vec![];
        snap.write(&mut bytes).unwrap();
        let back = BedSnapshot::read(&mut bytes.as_slice()).unwrap();
        assert_eq!(back, snap);
        let mut tiled = DenseBed::tiled(&back, 3).unwrap();
        assert_eq!(tiled.len(), 3 * bed.len());
        let w = bed.config.bed_width_m();
        let n = bed.len();
        let p = &tiled.state.particles;
        assert_eq!(
            p.position[2 * n + 5],
            snap.position[5] + DVec2::new(2.0 * w, 0.0)
        );
        let x = snap.position[5];
        assert_eq!(p.position[n + 5], DVec2::new(2.0 * w - x.x, x.y));
        assert!(tiled.coordination() > 0.0);
        tiled.pipeline.step(&mut tiled.state).unwrap();
        assert_eq!(tiled.rebuilds(), 1);
    }
}
