//! The pipeline: an ordered list of stages run phase by phase over one state.

use crate::stage::{Access, Phase, Stage, StageError};
use crate::State;
use std::any::Any;
use std::marker::PhantomData;
use std::sync::atomic::{AtomicU64, Ordering};

/// How the time step is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeStepControl {
    /// `dt = safety_factor * min(stage bounds)`, recomputed every `every_steps` steps.
    Auto {
        /// Fraction of the critical step, in (0, 1].
        safety_factor: f64,
        /// Recompute interval in steps (>= 1).
        every_steps: u64,
    },
    /// A fixed step in s chosen by the user; building the pipeline fails if it exceeds the
    /// smallest stage bound (the critical step itself, before any safety factor).
    Fixed(f64),
}

/// Errors building or running a pipeline.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum PipelineError {
    /// Two stages overwrite one field in one phase.
    #[error(
        "stages `{first}` and `{second}` both write {field} in phase {phase:?}; list only one",
        field = field.name()
    )]
    WriteConflict {
        /// First writer.
        first: String,
        /// Second writer.
        second: String,
        /// The field.
        field: crate::Field,
        /// The phase.
        phase: Phase,
    },
    /// A stage reads a field that a stage listed after it in the same phase writes or
    /// accumulates: it would see the field before that stage's contribution.
    #[error(
        "stage `{reader}` reads {field} before `{writer}` changes it in phase {phase:?}; list `{reader}` after `{writer}`, or declare Access::ReadPrevious({field}) in `{reader}` if it means to read the value the previous step left",
        field = field.name()
    )]
    ReadBeforeWrite {
        /// The stage that reads.
        reader: String,
        /// The stage listed after it that writes or accumulates.
        writer: String,
        /// The field.
        field: crate::Field,
        /// The phase.
        phase: Phase,
    },
    /// A per-particle resource does not have one value per particle.
    #[error(
        "the per-particle data {name} has {len} values for {particles} particles; make it with one value per particle (and remove particles with State::retain_particles)"
    )]
    ParticleDataLength {
        /// The resource's type name.
        name: String,
        /// Its length.
        len: usize,
        /// The particle count.
        particles: usize,
    },
    /// Two stages have the same name.
    #[error("two stages are named `{0}`; stage names must be unique")]
    DuplicateName(String),
    /// No stage bounds the step and none was fixed.
    #[error("no stage reports a stable time step; fix the step with `time.dt_s`")]
    NoTimeStep,
    /// A time-step setting is out of range.
    #[error("invalid time step control: {0}")]
    BadTimeStep(String),
    /// A stage failed.
    #[error(transparent)]
    Stage(#[from] StageError),
}

/// A typed handle to a stage of a [`Pipeline`], returned by [`StageList::add`]: the pipeline
/// built from that list gives the stage back as a `T` ([`Pipeline::get`], [`Pipeline::get_mut`])
/// and switches it on and off ([`Pipeline::set_enabled`]).
pub struct StageKey<T> {
    list: u64,
    index: usize,
    _stage: PhantomData<fn() -> T>,
}

impl<T> Clone for StageKey<T> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T> Copy for StageKey<T> {}

impl<T> std::fmt::Debug for StageKey<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "StageKey<{}>({})",
            std::any::type_name::<T>(),
            self.index
        )
    }
}

static NEXT_LIST: AtomicU64 = AtomicU64::new(1);

/// The stages of a scene in listing order, before the pipeline is built.
pub struct StageList {
    id: u64,
    stages: Vec<Box<dyn Stage>>,
}

impl Default for StageList {
    fn default() -> Self {
        Self::new()
    }
}

impl StageList {
    /// An empty list.
    pub fn new() -> Self {
        Self {
            id: NEXT_LIST.fetch_add(1, Ordering::Relaxed),
            stages: Vec::new(),
        }
    }

    /// Appends `stage` and returns its key.
    pub fn add<T: Stage>(&mut self, stage: T) -> StageKey<T> {
        self.stages.push(Box::new(stage));
        StageKey {
            list: self.id,
            index: self.stages.len() - 1,
            _stage: PhantomData,
        }
    }

    /// Appends a boxed stage (one the caller does not need to reach again).
    pub fn push(&mut self, stage: Box<dyn Stage>) {
        self.stages.push(stage);
    }

    /// Number of stages listed.
    pub fn len(&self) -> usize {
        self.stages.len()
    }

    /// Whether no stage is listed.
    pub fn is_empty(&self) -> bool {
        self.stages.is_empty()
    }
}

impl From<Vec<Box<dyn Stage>>> for StageList {
    fn from(stages: Vec<Box<dyn Stage>>) -> Self {
        Self {
            stages,
            ..Self::new()
        }
    }
}

impl Extend<Box<dyn Stage>> for StageList {
    fn extend<I: IntoIterator<Item = Box<dyn Stage>>>(&mut self, iter: I) {
        self.stages.extend(iter)
    }
}

/// An ordered list of stages and the time-step policy.
pub struct Pipeline {
    list: u64,
    stages: Vec<Box<dyn Stage>>,
    /// Indices into `stages`, sorted by phase (stable, so listing order holds within a phase).
    order: Vec<usize>,
    /// Whether each stage (by listing index) runs; a disabled stage neither runs nor bounds the
    /// step (YADE's `dead` flag).
    enabled: Vec<bool>,
    control: TimeStepControl,
    /// Wall time spent in each stage's `run`, ns (LAMMPS-style timing breakdown).
    times_ns: Vec<u64>,
}

impl std::fmt::Debug for Pipeline {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Pipeline")
            .field("stages", &self.stage_names())
            .field("control", &self.control)
            .finish()
    }
}

/// Rejects duplicate names, two writers of one field in one phase, and a read of a field that a
/// stage listed later in the same phase writes or accumulates.
fn check_stages(stages: &[Box<dyn Stage>]) -> Result<(), PipelineError> {
    for (a, s) in stages.iter().enumerate() {
        if stages[..a].iter().any(|t| t.name() == s.name()) {
            return Err(PipelineError::DuplicateName(s.name().to_string()));
        }
    }
    let access: Vec<Vec<Access>> = stages.iter().map(|s| s.access()).collect();
    for (a, s) in stages.iter().enumerate() {
        for (b, t) in stages.iter().enumerate().skip(a + 1) {
            if s.phase() != t.phase() {
                continue;
            }
            for acc in &access[a] {
                match *acc {
                    Access::Write(f) if access[b].contains(&Access::Write(f)) => {
                        return Err(PipelineError::WriteConflict {
                            first: s.name().into(),
                            second: t.name().into(),
                            field: f,
                            phase: s.phase(),
                        });
                    }
                    Access::Read(f) if access[b].iter().any(|x| x.changes() && x.field() == f) => {
                        return Err(PipelineError::ReadBeforeWrite {
                            reader: s.name().into(),
                            writer: t.name().into(),
                            field: f,
                            phase: s.phase(),
                        });
                    }
                    _ => {}
                }
            }
        }
    }
    Ok(())
}

impl Pipeline {
    /// Builds the pipeline: checks names and declared access, runs every stage's `setup` (in
    /// run order), and chooses the first time step. `stages` is a [`StageList`] (whose keys then
    /// reach the stages of this pipeline) or a `Vec<Box<dyn Stage>>`.
    pub fn build(
        stages: impl Into<StageList>,
        control: TimeStepControl,
        state: &mut State,
    ) -> Result<Self, PipelineError> {
        let StageList { id, stages } = stages.into();
        match control {
            TimeStepControl::Auto {
                safety_factor,
                every_steps,
            } => {
                if !(safety_factor > 0.0 && safety_factor <= 1.0) {
                    return Err(PipelineError::BadTimeStep(format!(
                        "safety_factor = {safety_factor}, valid range (0, 1]"
                    )));
                }
                if every_steps == 0 {
                    return Err(PipelineError::BadTimeStep(
                        "every_steps must be >= 1".into(),
                    ));
                }
            }
            TimeStepControl::Fixed(dt) => {
                if !(dt > 0.0 && dt.is_finite()) {
                    return Err(PipelineError::BadTimeStep(format!(
                        "dt_s = {dt}, valid range > 0 s"
                    )));
                }
            }
        }
        check_stages(&stages)?;
        let mut order: Vec<usize> = (0..stages.len()).collect();
        order.sort_by_key(|&k| stages[k].phase());
        let n = stages.len();
        let mut p = Self {
            list: id,
            stages,
            order,
            enabled: vec![true; n],
            control,
            times_ns: vec![0; n],
        };
        for &k in &p.order {
            p.stages[k].setup(state)?;
        }
        let n = state.particles.len();
        if let Some((id, len)) = state.resources.particle_count_mismatch(n) {
            return Err(PipelineError::ParticleDataLength {
                name: id.short_name().to_string(),
                len,
                particles: n,
            });
        }
        p.set_first_dt(state)?;
        Ok(p)
    }

    /// Names of the stages in execution order (the order of [`Pipeline::stage_timings`] too).
    pub fn stage_names(&self) -> Vec<String> {
        self.order
            .iter()
            .map(|&k| self.stages[k].name().to_string())
            .collect()
    }

    /// The smallest bound reported by any enabled stage, if one reports.
    pub fn min_bound(&self, state: &State) -> Option<crate::DtBound> {
        let mut best: Option<crate::DtBound> = None;
        for &k in &self.order {
            if !self.enabled[k] {
                continue;
            }
            if let Some(b) = self.stages[k].stable_dt(state) {
                if best.as_ref().is_none_or(|c| b.dt_s < c.dt_s) {
                    best = Some(b);
                }
            }
        }
        best
    }

    /// The first step: the automatic one, or the fixed one checked against the bounds of this
    /// pipeline's stages (always, even when the state already carries that step from an earlier
    /// pipeline with other stages).
    fn set_first_dt(&mut self, state: &mut State) -> Result<(), PipelineError> {
        match self.control {
            TimeStepControl::Auto { .. } => self.update_auto_dt(state),
            TimeStepControl::Fixed(dt) => {
                state.clock.dt_bound = match self.min_bound(state) {
                    Some(b) if dt > b.dt_s => {
                        return Err(PipelineError::BadTimeStep(format!(
                            "dt_s = {dt:.4e} s exceeds the critical step {:.4e} s ({}); lower time.dt_s or leave it unset for the automatic step",
                            b.dt_s, b.reason
                        )))
                    }
                    Some(b) => format!("fixed by the user ({:.3} of {})", dt / b.dt_s, b.reason),
                    None => "fixed by the user".to_string(),
                };
                state.clock.dt_s = dt;
                Ok(())
            }
        }
    }

    fn update_auto_dt(&mut self, state: &mut State) -> Result<(), PipelineError> {
        if let TimeStepControl::Auto { safety_factor, .. } = self.control {
            let b = self.min_bound(state).ok_or(PipelineError::NoTimeStep)?;
            state.clock.dt_s = safety_factor * b.dt_s;
            state.clock.dt_bound = format!("{} (x {safety_factor})", b.reason);
        }
        Ok(())
    }

    /// Advances the state by one step.
    pub fn step(&mut self, state: &mut State) -> Result<(), PipelineError> {
        state.clock.previous_dt_s = state.clock.dt_s;
        if let TimeStepControl::Auto { every_steps, .. } = self.control {
            if state.clock.step > 0 && state.clock.step.is_multiple_of(every_steps) {
                self.update_auto_dt(state)?;
            }
        }
        state.particles.clear_forces();
        state.walls.clear_reactions();
        let mut advanced = false;
        for &k in &self.order {
            if !advanced && self.stages[k].phase() == Phase::Monitor {
                Self::advance(state);
                advanced = true;
            }
            if !self.enabled[k] {
                continue;
            }
            let t0 = std::time::Instant::now();
            self.stages[k].run(state)?;
            self.times_ns[k] += t0.elapsed().as_nanos() as u64;
        }
        if !advanced {
            Self::advance(state);
        }
        Ok(())
    }

    /// The step is complete once integrated: Monitor stages see the new time and step count.
    fn advance(state: &mut State) {
        state.clock.step += 1;
        state.clock.time_s += state.clock.dt_s;
    }

    /// Runs `n` steps.
    pub fn run_steps(&mut self, state: &mut State, n: u64) -> Result<(), PipelineError> {
        for _ in 0..n {
            self.step(state)?;
        }
        Ok(())
    }

    /// Wall time spent in each stage since the pipeline was built (or the timings reset), in
    /// execution order (that of [`Pipeline::stage_names`]): `(stage name, seconds)`. The clock
    /// costs some 20 ns per stage and step.
    pub fn stage_timings(&self) -> Vec<(String, f64)> {
        self.order
            .iter()
            .map(|&k| {
                (
                    self.stages[k].name().to_string(),
                    self.times_ns[k] as f64 * 1e-9,
                )
            })
            .collect()
    }

    /// Zeroes the stage timings.
    pub fn reset_timings(&mut self) {
        self.times_ns.iter_mut().for_each(|t| *t = 0);
    }

    fn index_of<T>(&self, key: StageKey<T>) -> usize {
        assert!(
            key.list == self.list,
            "{key:?} belongs to another pipeline's stage list"
        );
        key.index
    }

    /// The stage of `key`.
    ///
    /// # Panics
    /// When `key` came from the list of another pipeline.
    pub fn get<T: Stage>(&self, key: StageKey<T>) -> &T {
        let k = self.index_of(key);
        (self.stages[k].as_ref() as &dyn Any)
            .downcast_ref::<T>()
            .expect("a key's index holds a stage of its type")
    }

    /// The stage of `key`, for a driver that adjusts it between steps.
    ///
    /// # Panics
    /// When `key` came from the list of another pipeline.
    pub fn get_mut<T: Stage>(&mut self, key: StageKey<T>) -> &mut T {
        let k = self.index_of(key);
        (self.stages[k].as_mut() as &mut dyn Any)
            .downcast_mut::<T>()
            .expect("a key's index holds a stage of its type")
    }

    /// Ends the pipeline and hands back the stage of `key` (to inspect it after the run).
    ///
    /// # Panics
    /// When `key` came from the list of another pipeline.
    pub fn into_stage<T: Stage>(mut self, key: StageKey<T>) -> T {
        let k = self.index_of(key);
        let any: Box<dyn Any> = self.stages.swap_remove(k);
        *any.downcast::<T>()
            .expect("a key's index holds a stage of its type")
    }

    /// The first stage (in listing order) of type `T`, if the pipeline has one.
    pub fn find<T: Stage>(&self) -> Option<&T> {
        self.stages
            .iter()
            .find_map(|s| (s.as_ref() as &dyn Any).downcast_ref::<T>())
    }

    /// The first stage (in listing order) of type `T`, for writing.
    pub fn find_mut<T: Stage>(&mut self) -> Option<&mut T> {
        self.stages
            .iter_mut()
            .find_map(|s| (s.as_mut() as &mut dyn Any).downcast_mut::<T>())
    }

    /// Switches the stage of `key` on or off. A stage that is off is skipped by
    /// [`Pipeline::step`] and reports no time-step bound; it keeps its data, and runs again
    /// from where it was when switched back on. The step is not recomputed here: under
    /// automatic control it follows at the next recompute.
    pub fn set_enabled<T: Stage>(&mut self, key: StageKey<T>, on: bool) {
        let k = self.index_of(key);
        self.enabled[k] = on;
    }

    /// Whether the stage of `key` runs.
    pub fn is_enabled<T: Stage>(&self, key: StageKey<T>) -> bool {
        self.enabled[self.index_of(key)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{DtBound, Field};

    struct Probe {
        name: &'static str,
        phase: Phase,
        writes: bool,
        log: std::sync::Arc<std::sync::Mutex<Vec<&'static str>>>,
        dt: Option<f64>,
        access: Option<Vec<Access>>,
    }
    impl Stage for Probe {
        fn name(&self) -> &str {
            self.name
        }
        fn phase(&self) -> Phase {
            self.phase
        }
        fn access(&self) -> Vec<Access> {
            if let Some(a) = &self.access {
                return a.clone();
            }
            if self.writes {
                vec![Access::Write(Field::Kinematics)]
            } else {
                vec![Access::Accumulate(Field::Forces)]
            }
        }
        fn stable_dt(&self, _: &State) -> Option<DtBound> {
            self.dt.map(|dt_s| DtBound {
                dt_s,
                reason: self.name.into(),
            })
        }
        fn run(&mut self, _: &mut State) -> Result<(), StageError> {
            self.log.lock().unwrap().push(self.name);
            Ok(())
        }
    }

    fn probe(
        name: &'static str,
        phase: Phase,
        writes: bool,
        dt: Option<f64>,
        log: &std::sync::Arc<std::sync::Mutex<Vec<&'static str>>>,
    ) -> Box<dyn Stage> {
        Box::new(Probe {
            name,
            phase,
            writes,
            log: log.clone(),
            dt,
            access: None,
        })
    }

    fn with_access(name: &'static str, phase: Phase, access: Vec<Access>) -> Probe {
        Probe {
            name,
            phase,
            writes: false,
            log: Default::default(),
            dt: Some(1.0),
            access: Some(access),
        }
    }

    #[test]
    fn a_read_before_a_later_writer_in_one_phase_is_rejected() {
        let mut s = State::default();
        let reader = with_access("drag", Phase::Force, vec![Access::Read(Field::Forces)]);
        let writer = with_access(
            "contact",
            Phase::Force,
            vec![Access::Accumulate(Field::Forces)],
        );
        let mut list = StageList::new();
        list.add(reader);
        list.add(writer);
        let err = Pipeline::build(list, TimeStepControl::Fixed(1e-3), &mut s).unwrap_err();
        assert_eq!(
            err,
            PipelineError::ReadBeforeWrite {
                reader: "drag".into(),
                writer: "contact".into(),
                field: Field::Forces,
                phase: Phase::Force,
            }
        );
        let text = err.to_string();
        assert!(
            text.contains("`drag` reads Forces before `contact`"),
            "{text}"
        );
        // listed after the writer, the same reader is fine
        let mut list = StageList::new();
        list.add(with_access(
            "contact",
            Phase::Force,
            vec![Access::Accumulate(Field::Forces)],
        ));
        list.add(with_access(
            "drag",
            Phase::Force,
            vec![Access::Read(Field::Forces)],
        ));
        Pipeline::build(list, TimeStepControl::Fixed(1e-3), &mut s).unwrap();
        // an explicit ReadPrevious, or a writer in another phase, is fine too
        let mut list = StageList::new();
        list.add(with_access(
            "drag",
            Phase::Force,
            vec![Access::ReadPrevious(Field::Forces)],
        ));
        list.add(with_access(
            "contact",
            Phase::Force,
            vec![Access::Accumulate(Field::Forces)],
        ));
        list.add(with_access(
            "monitor",
            Phase::Monitor,
            vec![Access::Read(Field::Forces)],
        ));
        list.add(with_access(
            "late",
            Phase::Integrate,
            vec![Access::Write(Field::Forces)],
        ));
        Pipeline::build(list, TimeStepControl::Fixed(1e-3), &mut s).unwrap();
    }

    #[test]
    fn data_fields_are_checked_by_type() {
        #[derive(Debug, Clone)]
        struct Heat;
        impl crate::Resource for Heat {
            fn hash_bits(&self, _: &mut dyn std::hash::Hasher) {}
        }
        #[derive(Debug, Clone)]
        struct Pore;
        impl crate::Resource for Pore {
            fn hash_bits(&self, _: &mut dyn std::hash::Hasher) {}
        }
        let heat = Field::Data(crate::DataId::of::<Heat>());
        let pore = Field::Data(crate::DataId::of::<Pore>());
        let mut s = State::default();
        let mut list = StageList::new();
        list.add(with_access("a", Phase::Force, vec![Access::Read(pore)]));
        list.add(with_access("b", Phase::Force, vec![Access::Write(heat)]));
        Pipeline::build(list, TimeStepControl::Fixed(1e-3), &mut s).unwrap();
        let mut list = StageList::new();
        list.add(with_access("a", Phase::Force, vec![Access::Read(heat)]));
        list.add(with_access("b", Phase::Force, vec![Access::Write(heat)]));
        let err = Pipeline::build(list, TimeStepControl::Fixed(1e-3), &mut s).unwrap_err();
        assert!(err.to_string().contains("reads Heat before `b`"), "{err}");
    }

    #[test]
    fn keys_give_the_stage_back_typed_and_switch_it() {
        let mut s = State::default();
        let mut list = StageList::new();
        let a = list.add(with_access("a", Phase::Force, vec![]));
        let log = Default::default();
        list.push(probe("b", Phase::Prepare, false, None, &log));
        let mut p = Pipeline::build(list, TimeStepControl::Fixed(1e-3), &mut s).unwrap();
        assert_eq!(p.get(a).name, "a");
        p.get_mut(a).dt = Some(0.5);
        assert_eq!(p.find::<Probe>().map(|x| x.name), Some("a"));
        p.step(&mut s).unwrap();
        assert_eq!(*log.lock().unwrap(), vec!["b"]);
        assert!(p.is_enabled(a));
        // switched off: skipped and no bound
        p.get_mut(a).dt = Some(1e-9);
        p.set_enabled(a, false);
        assert!(p.min_bound(&s).is_none());
        assert!(!p.is_enabled(a));
        p.set_enabled(a, true);
        assert_eq!(p.min_bound(&s).unwrap().dt_s, 1e-9);
    }

    #[test]
    #[should_panic(expected = "belongs to another pipeline")]
    fn a_key_of_another_list_panics() {
        let mut s = State::default();
        let mut one = StageList::new();
        let key = one.add(with_access("a", Phase::Force, vec![]));
        let mut other = StageList::new();
        other.add(with_access("a", Phase::Force, vec![]));
        let p = Pipeline::build(other, TimeStepControl::Fixed(1e-3), &mut s).unwrap();
        let _ = p.get(key);
    }

    #[test]
    fn a_second_pipeline_with_the_same_fixed_step_is_checked_again() {
        let log = Default::default();
        let mut s = State::default();
        let stages = vec![probe("soft", Phase::Force, false, Some(1e-3), &log)];
        Pipeline::build(stages, TimeStepControl::Fixed(5e-4), &mut s).unwrap();
        assert_eq!(s.clock.dt_s, 5e-4);
        // the state already carries dt = 5e-4; a stiffer stage must still be checked
        let stages = vec![probe("stiff", Phase::Force, false, Some(1e-4), &log)];
        let err = Pipeline::build(stages, TimeStepControl::Fixed(5e-4), &mut s).unwrap_err();
        assert!(
            err.to_string().contains("exceeds the critical step"),
            "{err}"
        );
    }

    #[test]
    fn per_particle_data_of_the_wrong_length_is_refused() {
        #[derive(Debug, Clone)]
        struct Spin(Vec<f64>);
        impl crate::Resource for Spin {
            fn hash_bits(&self, h: &mut dyn std::hash::Hasher) {
                crate::hash_f64s(h, &self.0);
            }
        }
        impl crate::ParticleData for Spin {
            fn len(&self) -> usize {
                self.0.len()
            }
            fn retain(&mut self, _: &[bool]) {}
        }
        let mut s = State::default();
        s.resources.insert_particle_data(Spin(vec![0.0; 3]));
        let log = Default::default();
        let stages = vec![probe("a", Phase::Force, false, Some(1.0), &log)];
        let err = Pipeline::build(stages, TimeStepControl::Fixed(1e-3), &mut s).unwrap_err();
        assert_eq!(
            err,
            PipelineError::ParticleDataLength {
                name: "Spin".into(),
                len: 3,
                particles: 0
            }
        );
    }

    #[test]
    fn timings_and_names_list_stages_in_run_order() {
        let log = Default::default();
        let mut s = State::default();
        let stages = vec![
            probe("integrate", Phase::Integrate, true, None, &log),
            probe("force", Phase::Force, false, Some(1.0), &log),
            probe("prepare", Phase::Prepare, false, None, &log),
        ];
        let mut p = Pipeline::build(stages, TimeStepControl::Fixed(1e-3), &mut s).unwrap();
        p.step(&mut s).unwrap();
        let names = p.stage_names();
        assert_eq!(names, ["prepare", "force", "integrate"]);
        let timed: Vec<String> = p.stage_timings().into_iter().map(|(n, _)| n).collect();
        assert_eq!(timed, names);
    }

    #[test]
    fn phases_order_stages_and_min_bound_sets_dt() {
        let log = Default::default();
        let mut s = State::default();
        let stages = vec![
            probe("integrate", Phase::Integrate, true, None, &log),
            probe("force-a", Phase::Force, false, Some(2e-6), &log),
            probe("prepare", Phase::Prepare, false, None, &log),
            probe("force-b", Phase::Force, false, Some(1e-6), &log),
        ];
        let auto = TimeStepControl::Auto {
            safety_factor: 0.5,
            every_steps: 10,
        };
        let mut p = Pipeline::build(stages, auto, &mut s).unwrap();
        p.step(&mut s).unwrap();
        assert_eq!(
            *log.lock().unwrap(),
            vec!["prepare", "force-a", "force-b", "integrate"]
        );
        assert_eq!(s.clock.dt_s, 0.5e-6);
        assert!(s.clock.dt_bound.starts_with("force-b"));
    }

    #[test]
    fn two_writers_in_one_phase_are_rejected() {
        let log = Default::default();
        let mut s = State::default();
        let stages = vec![
            probe("a", Phase::Integrate, true, Some(1.0), &log),
            probe("b", Phase::Integrate, true, None, &log),
        ];
        let err = Pipeline::build(stages, TimeStepControl::Fixed(1e-3), &mut s).unwrap_err();
        assert!(matches!(err, PipelineError::WriteConflict { .. }), "{err}");
    }

    #[test]
    fn fixed_step_above_the_critical_step_is_rejected() {
        let log = Default::default();
        let mut s = State::default();
        let stages = vec![probe("a", Phase::Force, false, Some(1e-6), &log)];
        let err = Pipeline::build(stages, TimeStepControl::Fixed(2e-6), &mut s).unwrap_err();
        assert!(matches!(err, PipelineError::BadTimeStep(_)), "{err}");
        let stages = vec![probe("a", Phase::Force, false, Some(1e-6), &log)];
        Pipeline::build(stages, TimeStepControl::Fixed(0.5e-6), &mut s).unwrap();
        assert!(
            s.clock
                .dt_bound
                .starts_with("fixed by the user (0.500 of a"),
            "{}",
            s.clock.dt_bound
        );
    }

    #[test]
    fn no_bound_and_no_fixed_step_is_an_error() {
        let log = Default::default();
        let mut s = State::default();
        let stages = vec![probe("a", Phase::Force, false, None, &log)];
        let auto = TimeStepControl::Auto {
            safety_factor: 0.5,
            every_steps: 10,
        };
        assert_eq!(
            Pipeline::build(stages, auto, &mut s).unwrap_err(),
            PipelineError::NoTimeStep
        );
    }
}
