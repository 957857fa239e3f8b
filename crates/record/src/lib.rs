//! # hfdem-record: recorded runs as MCAP files
//!
//! A [`Recorder`] writes one MCAP file per run with these topics, all JSON with `jsonschema`
//! schemas so that Foxglove shows them without plugins:
//!
//! | topic | schema | content |
//! |---|---|---|
//! | `/scenario` | `hfdem.Document` | the resolved scenario (reproduces the run from the file alone) |
//! | `/particles` | `hfdem.ParticleFrame` | positions, radii, velocities, spins, angles, stage fields (temperatures `temperature_k` when the state has them) |
//! | `/scene` | `foxglove.SceneUpdate` | particles as spheres (coloured by speed) and walls as lines |
//! | `/scalars` | `hfdem.Scalars` | kinetic energy, contacts, ledger energies (broken bonds included), crack counts by kind, wall reactions, dt |
//! | `/events` | `hfdem.Document` | discrete events (crack events once bonds exist) |
//! | `/summary` | `hfdem.Document` | the run summary with every metric |
//!
//! Message log times are simulated time in nanoseconds; sub-runs of multi-run cases follow one
//! another in time (their `run` field counts them). Every frame ends its chunk and flushes the
//! file, so a run that is interrupted or goes unstable leaves every frame written so far readable;
//! [`Recorder::finish`] (also called on drop) writes the summary section and footer.
//!
//! ## Per-particle fields of other crates: temperatures
//!
//! A frame's [`ParticleFrame::fields`] carries per-particle scalars of the physics crates, by
//! name with the unit in it: the particles' temperatures, K, under [`TEMPERATURE_FIELD`]
//! (`temperature_k`) when the recorded state holds `hfdem_thermal::ThermalState`. This crate
//! depends on `hfdem-core` only, not on the crates whose data it records: a driver that depends
//! on both hands the recorder a [`ParticleScalar`] per field ([`Recorder::with_particle_scalar`]:
//! a name, the resource's [`DataId`], which [`RecordStage::access`] declares as read, and a
//! function reading the values from the state). The scenario runner registers the
//! temperatures for every recorded run (`hfdem_scenario::recorded_particle_scalars`); a frame
//! of a state without the resource has no such entry, so a recording without temperatures is
//! written as before (`"fields":{}`), and recordings made before the fields existed read as
//! before.
//!
//! Reads the shared [`hfdem_core::State`]; writes only the file. Floats are written with the
//! shortest representation that parses back to the same bits, so [`read`] returns exactly the
//! recorded state (temperatures included). Compression is off (mcap's zstd/lz4 build C code).
#![warn(missing_docs)]

use hfdem_core::{Access, DataId, Field, Phase, Stage, StageError, State};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// JSON schema of `/particles`.
pub const PARTICLE_FRAME_SCHEMA: &str = include_str!("../schemas/particle_frame.json");
/// JSON schema of `/scalars`.
pub const SCALARS_SCHEMA: &str = include_str!("../schemas/scalars.json");
/// JSON schema of `/scene` (the subset of Foxglove's SceneUpdate that is written).
pub const SCENE_UPDATE_SCHEMA: &str = include_str!("../schemas/scene_update.json");
/// JSON schema of `/scenario`, `/events` and `/summary`.
pub const DOCUMENT_SCHEMA: &str = include_str!("../schemas/document.json");

/// Errors of recording or reading.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// File system error.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// MCAP format error.
    #[error("{path}: MCAP error: {message}")]
    Mcap {
        /// The file.
        path: String,
        /// The cause.
        message: String,
    },
    /// A message that does not parse as its schema's JSON.
    #[error("{path}: message {index} on {topic} is not valid JSON of its schema: {message}")]
    Json {
        /// The file.
        path: String,
        /// Topic.
        topic: String,
        /// Message index on the topic.
        index: usize,
        /// Parser message.
        message: String,
    },
}

/// The key of the particles' temperatures, K, in [`ParticleFrame::fields`] (present when the
/// recorded state held `hfdem_thermal::ThermalState`).
pub const TEMPERATURE_FIELD: &str = "temperature_k";

/// A per-particle scalar that the recorder writes into each frame's [`ParticleFrame::fields`]
/// when the state holds it: the hook through which data of a physics crate that `hfdem-record`
/// does not depend on gets into the recording (see the crate docs).
#[derive(Debug, Clone, Copy)]
pub struct ParticleScalar {
    /// Its key in [`ParticleFrame::fields`], unit in the name (e.g. [`TEMPERATURE_FIELD`]).
    pub name: &'static str,
    /// The resource it is read from, declared by [`RecordStage::access`] as read.
    pub data: DataId,
    /// Its value per particle in `state`, `None` when the state does not hold it (the frame
    /// then has no entry of this name).
    pub values: fn(&State) -> Option<&[f64]>,
}

/// One recorded particle frame (`/particles`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleFrame {
    /// Sub-run index.
    pub run: u32,
    /// Step of the sub-run.
    pub step: u64,
    /// Simulated time of the sub-run, s.
    pub time_s: f64,
    /// Centres x, m.
    pub x_m: Vec<f64>,
    /// Centres y, m.
    pub y_m: Vec<f64>,
    /// Radii, m.
    pub radius_m: Vec<f64>,
    /// Velocities x, m/s.
    pub vx_m_s: Vec<f64>,
    /// Velocities y, m/s.
    pub vy_m_s: Vec<f64>,
    /// Spins, rad/s.
    pub spin_rad_s: Vec<f64>,
    /// Rotation angles, rad.
    pub angle_rad: Vec<f64>,
    /// Per-particle fields of other stages, by name with the unit in it: the temperatures, K,
    /// under [`TEMPERATURE_FIELD`] when the recorded state held them ([`ParticleScalar`]).
    pub fields: BTreeMap<String, Vec<f64>>,
}

impl ParticleFrame {
    /// The frame of the current state.
    pub fn of(state: &State, run: u32) -> Self {
        let p = &state.particles;
        Self {
            run,
            step: state.clock.step,
            time_s: state.clock.time_s,
            x_m: p.position.iter().map(|v| v.x).collect(),
            y_m: p.position.iter().map(|v| v.y).collect(),
            radius_m: p.radius.clone(),
            vx_m_s: p.velocity.iter().map(|v| v.x).collect(),
            vy_m_s: p.velocity.iter().map(|v| v.y).collect(),
            spin_rad_s: p.spin.clone(),
            angle_rad: p.angle.clone(),
            fields: BTreeMap::new(),
        }
    }

    /// The frame of the current state with the fields of `scalars` that the state holds.
    pub fn with_scalars(state: &State, run: u32, scalars: &[ParticleScalar]) -> Self {
        let mut f = Self::of(state, run);
        for s in scalars {
            if let Some(v) = (s.values)(state) {
                f.fields.insert(s.name.to_string(), v.to_vec());
            }
        }
        f
    }

    /// The particles' temperatures, K ([`TEMPERATURE_FIELD`]), if the frame has them.
    pub fn temperatures_k(&self) -> Option<&[f64]> {
        self.fields.get(TEMPERATURE_FIELD).map(Vec::as_slice)
    }
}

/// The ledger accounts that [`Scalars`] carries as fields of their own.
const NAMED_ENERGIES: [&str; 6] = [
    "damping_j",
    "friction_j",
    "local_damping_j",
    "wall_work_j",
    "lubrication_j",
    "bond_broken_j",
];

/// Monitored scalars (`/scalars`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scalars {
    /// Sub-run index.
    pub run: u32,
    /// Step.
    pub step: u64,
    /// Simulated time, s.
    pub time_s: f64,
    /// Time step, s.
    pub dt_s: f64,
    /// Kinetic energy, J.
    pub kinetic_energy_j: f64,
    /// Particle-particle contacts in touch.
    pub active_contacts: u64,
    /// Dashpot work so far, J.
    pub damping_j: f64,
    /// Slip work so far, J.
    pub friction_j: f64,
    /// Local damping work so far, J.
    pub local_damping_j: f64,
    /// Wall work so far, J.
    pub wall_work_j: f64,
    /// Lubrication film work so far, J (`hfdem-lubrication`; 0 in a dry scene). Reads as 0 from
    /// recordings made before it was recorded.
    #[serde(default)]
    pub lubrication_j: f64,
    /// Elastic energy of the parallel bonds broken so far, J (the ledger's `bond_broken_j`,
    /// `hfdem-bonds`; 0 without bonds). Reads as 0 from older recordings.
    #[serde(default)]
    pub bond_broken_j: f64,
    /// Tensile micro-cracks so far (the crack log's count; 0 without bonds). Reads as 0 from
    /// older recordings.
    #[serde(default)]
    pub tensile_cracks: u64,
    /// Shear micro-cracks so far. Reads as 0 from older recordings.
    #[serde(default)]
    pub shear_cracks: u64,
    /// Every other account of the energy ledger, by name, J (the accounts of physics crates
    /// beyond the six above, e.g. heat or drag work); empty in older recordings.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub other_energies_j: BTreeMap<String, f64>,
    /// Force of the particles on each wall, N.
    pub wall_reactions_n: Vec<[f64; 2]>,
}

impl Scalars {
    /// The scalars of the current state.
    pub fn of(state: &State, run: u32) -> Self {
        let l = &state.ledger;
        let cracks = state.cracks.counts();
        Self {
            run,
            step: state.clock.step,
            time_s: state.clock.time_s,
            dt_s: state.clock.dt_s,
            kinetic_energy_j: state.kinetic_energy_j(),
            active_contacts: state.contacts.active_count() as u64,
            damping_j: l.get("damping_j"),
            friction_j: l.get("friction_j"),
            local_damping_j: l.get("local_damping_j"),
            wall_work_j: l.get("wall_work_j"),
            lubrication_j: l.get("lubrication_j"),
            bond_broken_j: l.get("bond_broken_j"),
            tensile_cracks: cracks.tensile,
            shear_cracks: cracks.shear,
            other_energies_j: l
                .entries()
                .iter()
                .filter(|e| !NAMED_ENERGIES.contains(&e.account.name))
                .map(|e| (e.account.name.to_string(), e.value_j))
                .collect(),
            wall_reactions_n: state
                .walls
                .list
                .iter()
                .map(|w| [w.reaction_n.x, w.reaction_n.y])
                .collect(),
        }
    }
}

#[derive(Serialize)]
struct Time {
    sec: u64,
    nsec: u64,
}
#[derive(Serialize)]
struct V3 {
    x: f64,
    y: f64,
    z: f64,
}
#[derive(Serialize)]
struct Quat {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}
#[derive(Serialize)]
struct Pose {
    position: V3,
    orientation: Quat,
}
#[derive(Serialize)]
struct Color {
    r: f64,
    g: f64,
    b: f64,
    a: f64,
}
#[derive(Serialize)]
struct Sphere {
    pose: Pose,
    size: V3,
    color: Color,
}
#[derive(Serialize)]
struct Line {
    r#type: u8,
    pose: Pose,
    thickness: f64,
    scale_invariant: bool,
    points: Vec<V3>,
    color: Color,
    colors: Vec<Color>,
    indices: Vec<u32>,
}
#[derive(Serialize)]
struct Entity {
    timestamp: Time,
    frame_id: &'static str,
    id: &'static str,
    lifetime: Time,
    frame_locked: bool,
    metadata: Vec<()>,
    arrows: Vec<()>,
    cubes: Vec<()>,
    spheres: Vec<Sphere>,
    cylinders: Vec<()>,
    lines: Vec<Line>,
    triangles: Vec<()>,
    texts: Vec<()>,
    models: Vec<()>,
}
#[derive(Serialize)]
struct SceneUpdate {
    deletions: Vec<()>,
    entities: Vec<Entity>,
}

fn identity(x: f64, y: f64) -> Pose {
    Pose {
        position: V3 { x, y, z: 0.0 },
        orientation: Quat {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        },
    }
}

/// Blue (slow) to red (fast).
fn ramp(t: f64) -> Color {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    Color {
        r: t,
        g: 0.2 + 0.6 * (1.0 - (2.0 * t - 1.0).abs()),
        b: 1.0 - t,
        a: 1.0,
    }
}

fn scene_of(state: &State, ns: u64) -> SceneUpdate {
    let p = &state.particles;
    let vmax = p.velocity.iter().map(|v| v.length()).fold(0.0, f64::max);
    let spheres = (0..p.len())
        .map(|i| {
            let d = 2.0 * p.radius[i];
            Sphere {
                pose: identity(p.position[i].x, p.position[i].y),
                size: V3 { x: d, y: d, z: d },
                color: ramp(if vmax > 0.0 {
                    p.velocity[i].length() / vmax
                } else {
                    0.0
                }),
            }
        })
        .collect();
    let thick = p
        .radius
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
        .min(1.0)
        * 0.3;
    let lines = state
        .walls
        .list
        .iter()
        .map(|w| {
            let mut pts = vec![];
            for k in 0..w.feature_count() {
                let (a, b) = w.feature(k);
                if k == 0 {
                    pts.push(V3 {
                        x: a.x,
                        y: a.y,
                        z: 0.0,
                    });
                }
                pts.push(V3 {
                    x: b.x,
                    y: b.y,
                    z: 0.0,
                });
            }
            Line {
                r#type: 0,
                pose: identity(0.0, 0.0),
                thickness: if thick.is_finite() { thick } else { 1e-3 },
                scale_invariant: false,
                points: pts,
                color: Color {
                    r: 0.1,
                    g: 0.1,
                    b: 0.1,
                    a: 1.0,
                },
                colors: vec![],
                indices: vec![],
            }
        })
        .collect();
    let ts = Time {
        sec: ns / 1_000_000_000,
        nsec: ns % 1_000_000_000,
    };
    let entity = |id, spheres, lines| Entity {
        timestamp: Time {
            sec: ts.sec,
            nsec: ts.nsec,
        },
        frame_id: "world",
        id,
        lifetime: Time { sec: 0, nsec: 0 },
        frame_locked: false,
        metadata: vec![],
        arrows: vec![],
        cubes: vec![],
        spheres,
        cylinders: vec![],
        lines,
        triangles: vec![],
        texts: vec![],
        models: vec![],
    };
    SceneUpdate {
        deletions: vec![],
        entities: vec![
            entity("particles", spheres, vec![]),
            entity("walls", vec![], lines),
        ],
    }
}

struct Channels {
    scenario: u16,
    particles: u16,
    scene: u16,
    scalars: u16,
    events: u16,
    summary: u16,
}

/// Writes a run to an MCAP file (see the crate docs for the topics).
pub struct Recorder {
    writer: Option<mcap::Writer<BufWriter<File>>>,
    ch: Channels,
    path: PathBuf,
    seq: u32,
    run: u32,
    /// Simulated time before the current sub-run, s.
    offset_s: f64,
    last_time_s: f64,
    buf: Vec<u8>,
    frames: u64,
    scalars: Vec<ParticleScalar>,
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder")
            .field("path", &self.path)
            .field("frames", &self.frames)
            .field(
                "scalars",
                &self.scalars.iter().map(|s| s.name).collect::<Vec<_>>(),
            )
            .finish()
    }
}

impl Recorder {
    /// Creates the file and writes the resolved scenario (`/scenario`).
    pub fn create(path: &Path, scenario: &serde_json::Value) -> Result<Self, RecordError> {
        let shown = path.display().to_string();
        let mc = |e: mcap::McapError| RecordError::Mcap {
            path: shown.clone(),
            message: e.to_string(),
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| RecordError::Io {
                path: shown.clone(),
                source,
            })?;
        }
        let file = File::create(path).map_err(|source| RecordError::Io {
            path: shown.clone(),
            source,
        })?;
        let opts = mcap::WriteOptions::new()
            .compression(None)
            .profile("hfdem")
            .library("hfdem-record");
        let mut w = opts.create(BufWriter::new(file)).map_err(mc)?;
        let none = BTreeMap::new();
        let chan = |w: &mut mcap::Writer<_>,
                    schema_name: &str,
                    schema: &str,
                    topic: &str|
         -> Result<u16, RecordError> {
            let s = w
                .add_schema(schema_name, "jsonschema", schema.as_bytes())
                .map_err(mc)?;
            w.add_channel(s, topic, "json", &none).map_err(mc)
        };
        let ch = Channels {
            scenario: chan(&mut w, "hfdem.Document", DOCUMENT_SCHEMA, "/scenario")?,
            particles: chan(
                &mut w,
                "hfdem.ParticleFrame",
                PARTICLE_FRAME_SCHEMA,
                "/particles",
            )?,
            scene: chan(
                &mut w,
                "foxglove.SceneUpdate",
                SCENE_UPDATE_SCHEMA,
                "/scene",
            )?,
            scalars: chan(&mut w, "hfdem.Scalars", SCALARS_SCHEMA, "/scalars")?,
            events: chan(&mut w, "hfdem.Document", DOCUMENT_SCHEMA, "/events")?,
            summary: chan(&mut w, "hfdem.Document", DOCUMENT_SCHEMA, "/summary")?,
        };
        let mut r = Self {
            writer: Some(w),
            ch,
            path: path.to_path_buf(),
            seq: 0,
            run: 0,
            offset_s: 0.0,
            last_time_s: 0.0,
            buf: vec![],
            frames: 0,
            scalars: vec![],
        };
        let data = serde_json::to_vec(scenario).expect("JSON value serialises");
        r.write(r.ch.scenario, 0, &data)?;
        Ok(r)
    }

    /// Writes `scalar` into every frame of a state that holds it (see [`ParticleScalar`]); a
    /// second scalar of the same name replaces the first.
    pub fn with_particle_scalar(mut self, scalar: ParticleScalar) -> Self {
        self.scalars.retain(|s| s.name != scalar.name);
        self.scalars.push(scalar);
        self
    }

    /// The per-particle scalars the frames carry when the state holds them.
    pub fn particle_scalars(&self) -> &[ParticleScalar] {
        &self.scalars
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Frames written so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    fn log_ns(&self, time_s: f64) -> u64 {
        ((self.offset_s + time_s).max(0.0) * 1e9).round() as u64
    }

    fn write(&mut self, channel: u16, ns: u64, data: &[u8]) -> Result<(), RecordError> {
        let shown = self.path.display().to_string();
        let w = self.writer.as_mut().ok_or_else(|| RecordError::Mcap {
            path: shown.clone(),
            message: "recorder already finished".into(),
        })?;
        self.seq += 1;
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: self.seq,
            log_time: ns,
            publish_time: ns,
        };
        w.write_to_known_channel(&header, data)
            .map_err(|e| RecordError::Mcap {
                path: shown,
                message: e.to_string(),
            })
    }

    /// Starts the next sub-run (time continues after the previous one).
    pub fn next_run(&mut self) {
        self.offset_s += self.last_time_s;
        self.last_time_s = 0.0;
        self.run += 1;
    }

    /// Writes a particle frame (with the [`ParticleScalar`]s the state holds), a scene update
    /// and the scalars of `state`, then flushes.
    pub fn frame(&mut self, state: &State) -> Result<(), RecordError> {
        let ns = self.log_ns(state.clock.time_s);
        self.last_time_s = state.clock.time_s;
        let mut buf = std::mem::take(&mut self.buf);
        buf.clear();
        let frame = ParticleFrame::with_scalars(state, self.run, &self.scalars);
        serde_json::to_writer(&mut buf, &frame).expect("frame serialises");
        self.write(self.ch.particles, ns, &buf)?;
        buf.clear();
        serde_json::to_writer(&mut buf, &scene_of(state, ns)).expect("scene serialises");
        self.write(self.ch.scene, ns, &buf)?;
        self.buf = buf;
        self.scalars(state)?;
        self.frames += 1;
        self.flush()
    }

    /// Writes the scalars of `state` (`/scalars`).
    pub fn scalars(&mut self, state: &State) -> Result<(), RecordError> {
        let ns = self.log_ns(state.clock.time_s);
        let data = serde_json::to_vec(&Scalars::of(state, self.run)).expect("scalars serialise");
        self.write(self.ch.scalars, ns, &data)
    }

    /// Writes a discrete event (`/events`) at simulated time `time_s` of the current sub-run.
    pub fn event(&mut self, time_s: f64, event: &serde_json::Value) -> Result<(), RecordError> {
        let ns = self.log_ns(time_s);
        let data = serde_json::to_vec(event).expect("JSON value serialises");
        self.write(self.ch.events, ns, &data)
    }

    /// Writes the run summary (`/summary`) at the end of the recorded time.
    pub fn summary(&mut self, summary: &serde_json::Value) -> Result<(), RecordError> {
        let ns = self.log_ns(self.last_time_s);
        let data = serde_json::to_vec(summary).expect("JSON value serialises");
        self.write(self.ch.summary, ns, &data)
    }

    /// Ends the current chunk and flushes it to the file.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        let shown = self.path.display().to_string();
        if let Some(w) = self.writer.as_mut() {
            w.flush().map_err(|e| RecordError::Mcap {
                path: shown,
                message: e.to_string(),
            })?;
        }
        Ok(())
    }

    /// Writes the summary section and footer and closes the file.
    pub fn finish(&mut self) -> Result<(), RecordError> {
        if let Some(mut w) = self.writer.take() {
            let shown = self.path.display().to_string();
            w.finish().map_err(|e| RecordError::Mcap {
                path: shown,
                message: e.to_string(),
            })?;
        }
        Ok(())
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

/// A recorder shared between the stage of each sub-run and the runner.
pub type SharedRecorder = Arc<Mutex<Recorder>>;

/// Stage events go to `/events` (a [`SharedRecorder`] is a sink too, through the core's
/// `Arc<Mutex<_>>` impl).
impl hfdem_core::EventSink for Recorder {
    fn event(&mut self, time_s: f64, event: &serde_json::Value) -> Result<(), String> {
        Recorder::event(self, time_s, event).map_err(|e| e.to_string())
    }
}

/// The recording stage: writes a frame when the pipeline is built and every `every_steps` steps.
/// Phase `Monitor`; reads the particles, contacts, walls, cracks, ledger and the resources of
/// the recorder's [`ParticleScalar`]s, writes nothing in the state.
#[derive(Debug)]
pub struct RecordStage {
    recorder: SharedRecorder,
    every_steps: u64,
    /// The resources of the recorder's per-particle scalars (declared as read).
    reads: Vec<DataId>,
}

impl RecordStage {
    /// A stage writing to `recorder` every `every_steps` (>= 1) steps.
    pub fn new(recorder: SharedRecorder, every_steps: u64) -> Self {
        let mut reads: Vec<DataId> = vec![];
        {
            let r = recorder.lock().unwrap_or_else(|e| e.into_inner());
            for s in r.particle_scalars() {
                if !reads.contains(&s.data) {
                    reads.push(s.data);
                }
            }
        }
        Self {
            recorder,
            every_steps: every_steps.max(1),
            reads,
        }
    }

    fn frame(&self, state: &State) -> Result<(), StageError> {
        let mut r = self.recorder.lock().unwrap_or_else(|e| e.into_inner());
        r.frame(state).map_err(|e| StageError::Output {
            stage: "record".into(),
            message: e.to_string(),
        })
    }
}

impl Stage for RecordStage {
    fn name(&self) -> &str {
        "record"
    }
    fn phase(&self) -> Phase {
        Phase::Monitor
    }
    fn access(&self) -> Vec<Access> {
        vec![
            Access::Read(Field::Kinematics),
            Access::Read(Field::Contacts),
            Access::Read(Field::Walls),
            Access::Read(Field::WallReactions),
            Access::Read(Field::Cracks),
            Access::Read(Field::Ledger),
        ]
        .into_iter()
        .chain(self.reads.iter().map(|&d| Access::Read(Field::Data(d))))
        .collect()
    }
    fn setup(&mut self, state: &mut State) -> Result<(), StageError> {
        self.frame(state)
    }
    fn run(&mut self, state: &mut State) -> Result<(), StageError> {
        // Monitor stages run after the pipeline has advanced the clock past this step.
        if state.clock.step.is_multiple_of(self.every_steps) {
            self.frame(state)?;
        }
        Ok(())
    }
}

/// Message count and time span of one topic.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicInfo {
    /// Schema name.
    pub schema: String,
    /// Messages.
    pub count: usize,
    /// First log time, ns.
    pub first_ns: u64,
    /// Last log time, ns.
    pub last_ns: u64,
}

/// A recorded run read back.
#[derive(Debug, Clone, Default)]
pub struct Recording {
    /// The resolved scenario.
    pub scenario: Option<serde_json::Value>,
    /// Particle frames in order.
    pub frames: Vec<ParticleFrame>,
    /// Log times of the frames, ns.
    pub frame_times_ns: Vec<u64>,
    /// Scalar samples in order.
    pub scalars: Vec<Scalars>,
    /// Scene updates (raw JSON) in order.
    pub scenes: Vec<serde_json::Value>,
    /// Events in order.
    pub events: Vec<serde_json::Value>,
    /// The run summary, if the run finished.
    pub summary: Option<serde_json::Value>,
    /// Topics with counts and spans.
    pub topics: BTreeMap<String, TopicInfo>,
    /// True when the file has its summary section and footer (the run ended normally or was
    /// stopped cleanly); false for a file cut short, read up to its last complete chunk.
    pub complete: bool,
    /// Why reading stopped early, for a file cut short.
    pub truncated_by: Option<String>,
}

/// Reads a recorded run. A file cut short (no footer) is read up to its last complete chunk.
pub fn read(path: &Path) -> Result<Recording, RecordError> {
    let shown = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| RecordError::Io {
        path: shown.clone(),
        source,
    })?;
    let mut rec = Recording {
        complete: mcap::read::footer(&bytes).is_ok(),
        ..Default::default()
    };
    let opts = mcap::read::Options::IgnoreEndMagic.into();
    let stream =
        mcap::MessageStream::new_with_options(&bytes, opts).map_err(|e| RecordError::Mcap {
            path: shown.clone(),
            message: e.to_string(),
        })?;
    for msg in stream {
        let msg = match msg {
            Ok(m) => m,
            Err(e) => {
                rec.truncated_by = Some(e.to_string());
                break;
            }
        };
        let topic = msg.channel.topic.clone();
        let schema = msg
            .channel
            .schema
            .as_ref()
            .map_or(String::new(), |s| s.name.clone());
        let info = rec.topics.entry(topic.clone()).or_insert(TopicInfo {
            schema,
            count: 0,
            first_ns: msg.log_time,
            last_ns: msg.log_time,
        });
        let index = info.count;
        info.count += 1;
        info.first_ns = info.first_ns.min(msg.log_time);
        info.last_ns = info.last_ns.max(msg.log_time);
        let bad = |e: serde_json::Error| RecordError::Json {
            path: shown.clone(),
            topic: topic.clone(),
            index,
            message: e.to_string(),
        };
        match topic.as_str() {
            "/particles" => {
                rec.frames
                    .push(serde_json::from_slice(&msg.data).map_err(bad)?);
                rec.frame_times_ns.push(msg.log_time);
            }
            "/scalars" => rec
                .scalars
                .push(serde_json::from_slice(&msg.data).map_err(bad)?),
            "/scene" => rec
                .scenes
                .push(serde_json::from_slice(&msg.data).map_err(bad)?),
            "/scenario" => rec.scenario = Some(serde_json::from_slice(&msg.data).map_err(bad)?),
            "/events" => rec
                .events
                .push(serde_json::from_slice(&msg.data).map_err(bad)?),
            "/summary" => rec.summary = Some(serde_json::from_slice(&msg.data).map_err(bad)?),
            _ => {}
        }
    }
    Ok(rec)
}

/// The raw JSON payloads of every message with their topic and schema text, for validation.
pub fn raw_messages(path: &Path) -> Result<Vec<(String, String, Vec<u8>)>, RecordError> {
    let shown = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| RecordError::Io {
        path: shown.clone(),
        source,
    })?;
    let stream =
        mcap::MessageStream::new_with_options(&bytes, mcap::read::Options::IgnoreEndMagic.into())
            .map_err(|e| RecordError::Mcap {
            path: shown.clone(),
            message: e.to_string(),
        })?;
    let mut out = vec![];
    for m in stream {
        let m = m.map_err(|e| RecordError::Mcap {
            path: shown.clone(),
            message: e.to_string(),
        })?;
        let schema = m.channel.schema.as_ref().map_or(String::new(), |s| {
            String::from_utf8_lossy(&s.data).into_owned()
        });
        out.push((m.channel.topic.clone(), schema, m.data.into_owned()));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use hfdem_core::{DVec2, Material, ParticleShape, ParticleSpec, Wall};

    fn state() -> State {
        let mut s = State::new(vec![Material::default()]);
        for k in 0..50 {
            let spec = ParticleSpec {
                position: DVec2::new(k as f64 * 3.1e-3, (k as f64).sin() * 1e-3),
                velocity: DVec2::new(0.1 / (k as f64 + 1.0), -std::f64::consts::PI * 1e-3),
                spin: 1.0 / 3.0 * k as f64,
                radius_m: 1e-3 * (1.0 + 0.01 * k as f64),
                material: 0,
                shape: ParticleShape::Disk,
                fixed: false,
            };
            s.particles.push(spec, 2650.0);
        }
        s.walls.push(Wall::segment(
            DVec2::new(-1.0, -0.01),
            DVec2::new(1.0, -0.01),
            0,
        ));
        s.walls.push(Wall::polyline(
            vec![DVec2::ZERO, DVec2::X, DVec2::new(2.0, 0.5)],
            0,
        ));
        s
    }

    fn tmp(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!("hfdem-record-{}-{name}.mcap", std::process::id()))
    }

    #[test]
    fn round_trip_is_bit_exact() {
        let path = tmp("roundtrip");
        let mut s = state();
        let mut r = Recorder::create(&path, &serde_json::json!({"case": "test"})).unwrap();
        r.frame(&s).unwrap();
        s.clock.step = 7;
        s.clock.time_s = 1.25e-3;
        s.particles.position[3].x = 0.1 + 0.2;
        r.frame(&s).unwrap();
        r.summary(&serde_json::json!({"ok": true})).unwrap();
        r.finish().unwrap();
        let back = read(&path).unwrap();
        assert!(back.complete);
        assert_eq!(back.frames.len(), 2);
        let f = &back.frames[1];
        assert_eq!(f.step, 7);
        for i in 0..s.particles.len() {
            assert_eq!(f.x_m[i].to_bits(), s.particles.position[i].x.to_bits());
            assert_eq!(f.y_m[i].to_bits(), s.particles.position[i].y.to_bits());
            assert_eq!(f.vx_m_s[i].to_bits(), s.particles.velocity[i].x.to_bits());
            assert_eq!(f.vy_m_s[i].to_bits(), s.particles.velocity[i].y.to_bits());
            assert_eq!(f.spin_rad_s[i].to_bits(), s.particles.spin[i].to_bits());
            assert_eq!(f.radius_m[i].to_bits(), s.particles.radius[i].to_bits());
        }
        assert_eq!(back.scenario.unwrap()["case"], "test");
        assert_eq!(back.topics["/particles"].count, 2);
        assert_eq!(back.topics["/scene"].schema, "foxglove.SceneUpdate");
        std::fs::remove_file(&path).ok();
    }

    /// Per-particle temperatures of a crate this one does not depend on (as
    /// `hfdem_thermal::ThermalState`).
    #[derive(Debug, Clone)]
    struct Temps(Vec<f64>);

    impl hfdem_core::Resource for Temps {
        fn hash_bits(&self, h: &mut dyn std::hash::Hasher) {
            hfdem_core::hash_f64s(h, &self.0);
        }
    }

    fn temperature() -> ParticleScalar {
        ParticleScalar {
            name: TEMPERATURE_FIELD,
            data: DataId::of::<Temps>(),
            values: |s| s.resources.get::<Temps>().map(|t| t.0.as_slice()),
        }
    }

    fn with_temperatures(mut s: State) -> State {
        let n = s.particles.len();
        // values whose shortest decimal forms are long (1/3, pi, round-off of 0.1 + 0.2)
        let kelvin = (0..n)
            .map(|k| 293.15 + k as f64 / 3.0 + std::f64::consts::PI * 1e-7 + (0.1 + 0.2))
            .collect();
        s.resources.insert(Temps(kelvin));
        s
    }

    #[test]
    fn frames_with_temperatures_read_back_bit_for_bit_and_frames_without_still_read() {
        let path = tmp("temperatures");
        let cold = state();
        let mut hot = with_temperatures(state());
        let mut r = Recorder::create(&path, &serde_json::json!({}))
            .unwrap()
            .with_particle_scalar(temperature());
        r.frame(&cold).unwrap();
        r.frame(&hot).unwrap();
        let first = hot.resources.get::<Temps>().unwrap().0.clone();
        hot.clock.step = 3;
        hot.resources.get_mut::<Temps>().unwrap().0[7] = 1e4 - 1.0 / 7.0;
        r.frame(&hot).unwrap();
        r.finish().unwrap();
        let back = read(&path).unwrap();
        assert_eq!(back.frames.len(), 3);
        // a state without the resource: no entry, the frame as written without the hook
        assert!(back.frames[0].fields.is_empty());
        assert_eq!(back.frames[0].temperatures_k(), None);
        assert_eq!(back.frames[0], ParticleFrame::of(&cold, 0));
        let second = &hot.resources.get::<Temps>().unwrap().0;
        for (f, want) in back.frames[1..].iter().zip([&first, second]) {
            let got = f.temperatures_k().expect("temperatures recorded");
            assert_eq!(got.len(), want.len());
            for (a, b) in got.iter().zip(want) {
                assert_eq!(a.to_bits(), b.to_bits());
            }
        }
        assert_eq!(back.frames[2].step, 3);
        assert_eq!(
            back.frames[2],
            ParticleFrame::with_scalars(&hot, 0, &[temperature()])
        );
        std::fs::remove_file(&path).ok();
    }

    #[test]
    fn a_frame_without_temperatures_is_written_as_before_and_old_frames_read() {
        let s = state();
        // the bytes of a frame of a state without temperatures do not depend on the hook
        let plain = serde_json::to_vec(&ParticleFrame::of(&s, 0)).unwrap();
        let hooked = serde_json::to_vec(&ParticleFrame::with_scalars(&s, 0, &[temperature()]));
        assert_eq!(plain, hooked.unwrap());
        assert!(String::from_utf8(plain.clone())
            .unwrap()
            .ends_with(r#""fields":{}}"#));
        // a frame message as recorded before the temperatures existed
        let old = r#"{"run":0,"step":5,"time_s":1e-3,"x_m":[0.1],"y_m":[0.2],"radius_m":[1e-3],"vx_m_s":[0.0],"vy_m_s":[0.0],"spin_rad_s":[0.0],"angle_rad":[0.0],"fields":{}}"#;
        let f: ParticleFrame = serde_json::from_str(old).unwrap();
        assert_eq!((f.step, f.temperatures_k()), (5, None));
    }

    #[test]
    fn the_record_stage_declares_the_resources_of_its_scalars() {
        let path = tmp("access");
        let plain = Recorder::create(&path, &serde_json::json!({})).unwrap();
        let stage = RecordStage::new(Arc::new(Mutex::new(plain)), 10);
        let temps = Access::Read(Field::Data(DataId::of::<Temps>()));
        assert!(!stage.access().contains(&temps));
        let hooked = Recorder::create(&path, &serde_json::json!({}))
            .unwrap()
            .with_particle_scalar(temperature())
            .with_particle_scalar(temperature());
        assert_eq!(hooked.particle_scalars().len(), 1);
        let stage = RecordStage::new(Arc::new(Mutex::new(hooked)), 10);
        assert_eq!(stage.access().iter().filter(|a| **a == temps).count(), 1);
        std::fs::remove_file(&path).ok();
    }

    #[test]
    fn every_message_validates_against_its_schema() {
        let path = tmp("schemas");
        let mut s = state();
        s.ledger.set(
            hfdem_core::EnergyAccount::dissipated("bond_broken_j"),
            2.5e-7,
        );
        s.ledger
            .set(hfdem_core::EnergyAccount::heat("conducted_j"), -1.5e-3);
        s.cracks.push(crack(0, hfdem_core::CrackKind::Shear));
        let mut r = Recorder::create(&path, &serde_json::json!({"case": "test"}))
            .unwrap()
            .with_particle_scalar(temperature());
        r.frame(&s).unwrap();
        let hot = with_temperatures(s.clone());
        r.frame(&hot).unwrap();
        r.event(0.0, &serde_json::json!({"kind": "test"})).unwrap();
        r.summary(&serde_json::json!({"ok": true})).unwrap();
        r.finish().unwrap();
        let msgs = raw_messages(&path).unwrap();
        assert!(msgs.len() >= 9);
        let with_t = msgs
            .iter()
            .filter(|m| m.0 == "/particles")
            .filter(|m| String::from_utf8_lossy(&m.2).contains(TEMPERATURE_FIELD))
            .count();
        assert_eq!(with_t, 1);
        for (topic, schema, data) in msgs {
            let schema: serde_json::Value = serde_json::from_str(&schema).unwrap();
            let v = jsonschema::validator_for(&schema).unwrap();
            let inst: serde_json::Value = serde_json::from_slice(&data).unwrap();
            let errs: Vec<String> = v.iter_errors(&inst).map(|e| e.to_string()).collect();
            assert!(errs.is_empty(), "{topic}: {errs:?}");
        }
        std::fs::remove_file(&path).ok();
    }

    fn crack(k: u32, kind: hfdem_core::CrackKind) -> hfdem_core::Crack {
        hfdem_core::Crack {
            time_s: 1e-4 * k as f64,
            step: 10 * k as u64,
            location_m: DVec2::new(1e-3 * k as f64, 0.0),
            orientation_rad: 0.5,
            length_m: 2e-3,
            kind,
            particles: [k, k + 1],
            bond: k,
            sigma_max_pa: 10e6,
            tau_max_pa: 1e6,
        }
    }

    #[test]
    fn scalars_carry_the_lubrication_work_broken_bond_energy_and_crack_counts() {
        use hfdem_core::CrackKind::{Shear, Tensile};
        let path = tmp("ledger-cracks");
        let mut s = state();
        let lubrication = hfdem_core::EnergyAccount::dissipated("lubrication_j");
        let broken = hfdem_core::EnergyAccount::dissipated("bond_broken_j");
        let heat = hfdem_core::EnergyAccount::heat("conducted_j");
        s.ledger.set(lubrication, 1.0 / 3.0 * 1e-9);
        s.ledger.set(broken, 1.0 / 7.0 * 1e-6);
        s.ledger.set(heat, 1.0 / 9.0);
        for (k, kind) in [Tensile, Shear, Tensile, Tensile, Shear, Tensile]
            .into_iter()
            .enumerate()
        {
            s.cracks.push(crack(k as u32, kind));
        }
        let mut r = Recorder::create(&path, &serde_json::json!({})).unwrap();
        r.frame(&s).unwrap();
        r.finish().unwrap();
        let back = read(&path).unwrap();
        assert_eq!(back.scalars.len(), 1);
        let got = &back.scalars[0];
        assert_eq!(
            got.lubrication_j.to_bits(),
            s.ledger.value(lubrication).to_bits()
        );
        assert_eq!(
            got.bond_broken_j.to_bits(),
            s.ledger.value(broken).to_bits()
        );
        assert_eq!(got.other_energies_j["conducted_j"], 1.0 / 9.0);
        assert_eq!((got.tensile_cracks, got.shear_cracks), (4, 2));
        assert_eq!(got, &Scalars::of(&s, 0));
        // a message of a recording made before the fields existed still reads (as 0)
        let mut old = serde_json::to_value(got).unwrap();
        for f in [
            "lubrication_j",
            "bond_broken_j",
            "tensile_cracks",
            "shear_cracks",
            "other_energies_j",
        ] {
            assert!(old.as_object_mut().unwrap().remove(f).is_some(), "{f}");
        }
        let parsed: Scalars = serde_json::from_value(old).unwrap();
        assert_eq!(parsed.lubrication_j, 0.0);
        assert_eq!(parsed.bond_broken_j, 0.0);
        assert_eq!((parsed.tensile_cracks, parsed.shear_cracks), (0, 0));
        std::fs::remove_file(&path).ok();
    }

    #[test]
    fn a_file_cut_after_a_flushed_frame_reads_back_to_that_frame() {
        let path = tmp("cut");
        let s = state();
        let mut r = Recorder::create(&path, &serde_json::json!({})).unwrap();
        r.frame(&s).unwrap();
        r.frame(&s).unwrap();
        let len = std::fs::metadata(&path).unwrap().len();
        r.frame(&s).unwrap();
        // Simulate a hard kill: copy the bytes written up to the second flush, plus garbage.
        let bytes = std::fs::read(&path).unwrap();
        let cut = tmp("cut-copy");
        let mut part = bytes[..len as usize].to_vec();
        part.extend_from_slice(&bytes[len as usize..len as usize + 100]);
        std::fs::write(&cut, part).unwrap();
        let back = read(&cut).unwrap();
        assert!(!back.complete);
        assert_eq!(back.frames.len(), 2);
        drop(r);
        std::fs::remove_file(&path).ok();
        std::fs::remove_file(&cut).ok();
    }
}
