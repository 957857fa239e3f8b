//! Typed physics data outside the core: the [`Resources`] store of [`crate::State`].
//!
//! A physics crate keeps the data it shares with other stages and with drivers (the fluid
//! domains of the pore network, per-particle temperatures, fluid cell fields) in a type of its
//! own, marks it [`Resource`] and inserts it into `state.resources`. Nothing in `hfdem-core`
//! changes for it. Stages declare access to it like to any other field, with
//! [`crate::Field::Data`]`(`[`DataId::of`]`::<T>())`, so the pipeline checks the order of its
//! writers and readers and the ownership table lists it (the idea of Bevy's resources and of
//! LAMMPS's `fix property/atom`).
//!
//! Per-particle data (a value per particle, indexed like [`crate::Particles`]) implements
//! [`ParticleData`] as well and goes in with [`Resources::insert_particle_data`]: it then follows
//! the particles when [`crate::State::retain_particles`] removes some, and
//! [`crate::Pipeline::build`] refuses to start when its length is not the particle count.
//! There is at most one value of each type; use a newtype to keep two of one kind.

use std::any::{Any, TypeId};
use std::fmt;

/// Data that can live in [`Resources`]: a plain type that can be cloned (a [`crate::State`] is
/// cloned whole) and shared between the threads of a stage.
pub trait Resource: Any + Send + Sync + Clone + fmt::Debug {
    /// Writes the bits of its values to `h` for the state's fingerprint
    /// ([`crate::state_fingerprint`]): everything a rerun must reproduce (floats through
    /// `to_bits`, e.g. with [`crate::hash_f64s`]).
    fn hash_bits(&self, h: &mut dyn std::hash::Hasher);
}

/// A [`Resource`] holding one value per particle (LAMMPS's `fix property/atom`).
pub trait ParticleData: Resource {
    /// Number of particles it has values for.
    fn len(&self) -> usize;
    /// Whether it holds no value.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Keeps the values of the particles with `keep[i]`, in order (the particles
    /// [`crate::Particles::retain`] keeps).
    fn retain(&mut self, keep: &[bool]);
}

/// The per-particle operations of a slot that holds [`ParticleData`].
#[derive(Clone, Copy)]
struct ParticleOps {
    len: fn(&dyn Any) -> usize,
    retain: fn(&mut dyn Any, &[bool]),
}

fn particle_ops<T: ParticleData>() -> ParticleOps {
    ParticleOps {
        len: |r| r.downcast_ref::<T>().map_or(0, T::len),
        retain: |r, keep| {
            if let Some(t) = r.downcast_mut::<T>() {
                t.retain(keep)
            }
        },
    }
}

/// Object-safe face of a [`Resource`] (clone and downcast through a box).
trait DynResource: Any + Send + Sync + fmt::Debug {
    fn clone_box(&self) -> Box<dyn DynResource>;
    fn hash_dyn(&self, h: &mut dyn std::hash::Hasher);
}

impl<T: Resource> DynResource for T {
    fn clone_box(&self) -> Box<dyn DynResource> {
        Box::new(self.clone())
    }
    fn hash_dyn(&self, h: &mut dyn std::hash::Hasher) {
        self.hash_bits(h)
    }
}

/// The identity of a resource type, for declared access ([`crate::Field::Data`]).
#[derive(Clone, Copy)]
pub struct DataId {
    type_id: TypeId,
    name: &'static str,
}

impl DataId {
    /// The id of resource type `T`.
    pub fn of<T: Resource>() -> Self {
        Self {
            type_id: TypeId::of::<T>(),
            name: std::any::type_name::<T>(),
        }
    }

    /// The type's full path, e.g. `hfdem_hydro::readout::PoreFluid`.
    pub fn type_name(&self) -> &'static str {
        self.name
    }

    /// The type's name without its module path, e.g. `PoreFluid`.
    pub fn short_name(&self) -> &'static str {
        short_type_name(self.name)
    }
}

/// `a::b::C<d::E>` -> `C<d::E>`: the last path segment before any generic arguments.
fn short_type_name(full: &'static str) -> &'static str {
    let head = full.split('<').next().unwrap_or(full);
    match head.rfind("::") {
        Some(k) => &full[k + 2..],
        None => full,
    }
}

impl PartialEq for DataId {
    fn eq(&self, other: &Self) -> bool {
        self.type_id == other.type_id
    }
}

impl Eq for DataId {}

impl std::hash::Hash for DataId {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.type_id.hash(state)
    }
}

impl fmt::Debug for DataId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.short_name())
    }
}

struct Slot {
    id: DataId,
    value: Box<dyn DynResource>,
    particle: Option<ParticleOps>,
}

/// A typed store of physics data: at most one value per [`Resource`] type, kept in insertion
/// order (which is the order [`Resources::names`] lists them).
#[derive(Default)]
pub struct Resources {
    slots: Vec<Slot>,
}

impl Clone for Resources {
    fn clone(&self) -> Self {
        Self {
            slots: self
                .slots
                .iter()
                .map(|s| Slot {
                    id: s.id,
                    value: s.value.clone_box(),
                    particle: s.particle,
                })
                .collect(),
        }
    }
}

impl fmt::Debug for Resources {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_map()
            .entries(self.slots.iter().map(|s| (s.id.short_name(), &s.value)))
            .finish()
    }
}

impl Resources {
    /// Writes every resource's bits, in insertion order, each after its type name (the state
    /// fingerprint's share).
    pub fn hash_bits(&self, h: &mut dyn std::hash::Hasher) {
        for s in &self.slots {
            h.write(s.id.type_name().as_bytes());
            s.value.hash_dyn(h);
        }
    }

    fn position(&self, id: TypeId) -> Option<usize> {
        self.slots.iter().position(|s| s.id.type_id == id)
    }

    /// Inserts `value`, returning the value of that type it replaces.
    pub fn insert<T: Resource>(&mut self, value: T) -> Option<T> {
        self.insert_slot(value, None)
    }

    /// Inserts per-particle `value` (see [`ParticleData`]), returning the value it replaces.
    pub fn insert_particle_data<T: ParticleData>(&mut self, value: T) -> Option<T> {
        self.insert_slot(value, Some(particle_ops::<T>()))
    }

    fn insert_slot<T: Resource>(&mut self, value: T, particle: Option<ParticleOps>) -> Option<T> {
        match self.position(TypeId::of::<T>()) {
            Some(k) => {
                self.slots[k].particle = particle;
                let old = std::mem::replace(&mut self.slots[k].value, Box::new(value));
                Some(*downcast::<T>(old))
            }
            None => {
                self.slots.push(Slot {
                    id: DataId::of::<T>(),
                    value: Box::new(value),
                    particle,
                });
                None
            }
        }
    }

    /// Keeps the values of the particles with `keep[i]` in every per-particle resource.
    pub fn retain_particles(&mut self, keep: &[bool]) {
        for s in &mut self.slots {
            if let Some(ops) = s.particle {
                let any: &mut dyn Any = s.value.as_mut();
                (ops.retain)(any, keep);
            }
        }
    }

    /// The first per-particle resource whose length is not `particles`: `(its id, its length)`.
    pub fn particle_count_mismatch(&self, particles: usize) -> Option<(DataId, usize)> {
        self.slots.iter().find_map(|s| {
            let ops = s.particle?;
            let any: &dyn Any = s.value.as_ref();
            let n = (ops.len)(any);
            (n != particles).then_some((s.id, n))
        })
    }

    /// The value of type `T`, if one was inserted.
    pub fn get<T: Resource>(&self) -> Option<&T> {
        let k = self.position(TypeId::of::<T>())?;
        (self.slots[k].value.as_ref() as &dyn Any).downcast_ref::<T>()
    }

    /// The value of type `T` for writing, if one was inserted.
    pub fn get_mut<T: Resource>(&mut self) -> Option<&mut T> {
        let k = self.position(TypeId::of::<T>())?;
        (self.slots[k].value.as_mut() as &mut dyn Any).downcast_mut::<T>()
    }

    /// The value of type `T`, inserting `make()` first when there is none.
    pub fn get_or_insert_with<T: Resource>(&mut self, make: impl FnOnce() -> T) -> &mut T {
        if self.position(TypeId::of::<T>()).is_none() {
            self.insert(make());
        }
        self.get_mut::<T>().expect("inserted above")
    }

    /// Removes and returns the value of type `T`.
    pub fn remove<T: Resource>(&mut self) -> Option<T> {
        let k = self.position(TypeId::of::<T>())?;
        Some(*downcast::<T>(self.slots.remove(k).value))
    }

    /// Whether a value of type `T` is present.
    pub fn contains<T: Resource>(&self) -> bool {
        self.position(TypeId::of::<T>()).is_some()
    }

    /// The ids of the values present, in insertion order.
    pub fn ids(&self) -> impl Iterator<Item = DataId> + '_ {
        self.slots.iter().map(|s| s.id)
    }

    /// The short type names of the values present, in insertion order.
    pub fn names(&self) -> Vec<&'static str> {
        self.ids().map(|id| id.short_name()).collect()
    }
}

fn downcast<T: Resource>(b: Box<dyn DynResource>) -> Box<T> {
    let any: Box<dyn Any> = b;
    any.downcast::<T>()
        .unwrap_or_else(|_| unreachable!("slots are keyed by their TypeId"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Clone, PartialEq)]
    struct Temperature(Vec<f64>);
    impl Resource for Temperature {
        fn hash_bits(&self, h: &mut dyn std::hash::Hasher) {
            crate::hash_f64s(h, &self.0);
        }
    }

    #[derive(Debug, Clone, PartialEq, Default)]
    struct Count(u32);
    impl Resource for Count {
        fn hash_bits(&self, h: &mut dyn std::hash::Hasher) {
            h.write_u32(self.0);
        }
    }

    #[test]
    fn typed_values_insert_get_replace_remove() {
        let mut r = Resources::default();
        assert!(r.get::<Temperature>().is_none());
        assert_eq!(r.insert(Temperature(vec![300.0; 3])), None);
        r.get_or_insert_with(Count::default).0 += 2;
        r.get_mut::<Temperature>().unwrap().0[1] = 310.0;
        assert_eq!(r.get::<Temperature>().unwrap().0, [300.0, 310.0, 300.0]);
        assert_eq!(r.get::<Count>(), Some(&Count(2)));
        assert_eq!(r.names(), ["Temperature", "Count"]);
        let copy = r.clone();
        assert_eq!(
            r.insert(Temperature(vec![])),
            Some(Temperature(vec![300.0, 310.0, 300.0]))
        );
        assert_eq!(copy.get::<Temperature>().unwrap().0.len(), 3);
        assert_eq!(r.remove::<Count>(), Some(Count(2)));
        assert!(!r.contains::<Count>());
        assert_eq!(format!("{:?}", DataId::of::<Temperature>()), "Temperature");
        assert_eq!(DataId::of::<Count>(), DataId::of::<Count>());
        assert_ne!(DataId::of::<Count>(), DataId::of::<Temperature>());
    }

    #[derive(Debug, Clone, PartialEq)]
    struct Charge(Vec<f64>);
    impl Resource for Charge {
        fn hash_bits(&self, h: &mut dyn std::hash::Hasher) {
            crate::hash_f64s(h, &self.0);
        }
    }
    impl ParticleData for Charge {
        fn len(&self) -> usize {
            self.0.len()
        }
        fn retain(&mut self, keep: &[bool]) {
            let mut k = 0;
            self.0.retain(|_| {
                k += 1;
                keep[k - 1]
            });
        }
    }

    #[test]
    fn per_particle_data_follows_a_retain_and_reports_a_wrong_length() {
        let mut r = Resources::default();
        r.insert(Count(1));
        r.insert_particle_data(Charge(vec![1.0, 2.0, 3.0, 4.0]));
        assert_eq!(r.particle_count_mismatch(4), None);
        r.retain_particles(&[true, false, true, false]);
        assert_eq!(r.get::<Charge>(), Some(&Charge(vec![1.0, 3.0])));
        assert_eq!(r.get::<Count>(), Some(&Count(1)));
        let (id, n) = r.particle_count_mismatch(4).unwrap();
        assert_eq!((id.short_name(), n), ("Charge", 2));
        // a clone keeps the per-particle operations
        let mut c = r.clone();
        c.retain_particles(&[false, true]);
        assert_eq!(c.get::<Charge>(), Some(&Charge(vec![3.0])));
    }

    #[test]
    fn short_names_drop_the_module_path() {
        assert_eq!(short_type_name("a::b::C"), "C");
        assert_eq!(short_type_name("C"), "C");
        assert_eq!(short_type_name("a::C<b::D>"), "C<b::D>");
    }
}
