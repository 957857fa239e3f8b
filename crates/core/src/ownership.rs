//! The ownership table: which stage writes, accumulates into or reads which field, generated
//! from the stages' own [`Stage::access`] declarations (the table of `docs/architecture.md` is
//! this function's output, checked by a test).

use crate::stage::{Access, Field, Stage};

impl Field {
    /// The parts of [`crate::State`] the field stands for.
    pub fn state_path(&self) -> String {
        match self {
            Field::Kinematics => "`particles.position`, `.velocity`, `.spin`, `.angle`".into(),
            Field::Forces => {
                "`particles.force`, `.torque` (cleared by the pipeline every step)".into()
            }
            Field::Walls => "`walls.list[k].geometry`, `.velocity_m_s`, `.displacement_m`".into(),
            Field::WallReactions => {
                "`walls.list[k].reaction_n` (cleared by the pipeline every step)".into()
            }
            Field::Contacts => "`contacts` (`ContactList`)".into(),
            Field::Bonds => "`bonds` (`BondList`)".into(),
            Field::Cracks => "`cracks` (`CrackLog`)".into(),
            Field::Ledger => "`ledger` (`EnergyLedger`)".into(),
            Field::Data(id) => format!("`resources` (`{}`)", id.type_name()),
        }
    }
}

/// A Markdown table of the fields the `stages` touch: one row per field (the core's fields in
/// declaration order, then the `Data` fields in order of first appearance), with the stages that
/// write, accumulate into and read it, each named `name (Phase)`, in the order given.
pub fn ownership_table(stages: &[&dyn Stage]) -> String {
    let mut fields: Vec<Field> = vec![
        Field::Kinematics,
        Field::Forces,
        Field::Walls,
        Field::WallReactions,
        Field::Contacts,
        Field::Bonds,
        Field::Cracks,
        Field::Ledger,
    ];
    for s in stages {
        for a in s.access() {
            let f = a.field();
            if !fields.contains(&f) {
                fields.push(f);
            }
        }
    }
    let mut out = String::from(
        "| `Field` | `State` data | written by | accumulated by | read by |\n|---|---|---|---|---|\n",
    );
    for f in fields {
        let who = |keep: &dyn Fn(&Access) -> bool| {
            let names: Vec<String> = stages
                .iter()
                .filter(|s| s.access().iter().any(|a| a.field() == f && keep(a)))
                .map(|s| format!("`{}` ({:?})", s.name(), s.phase()))
                .collect();
            if names.is_empty() {
                "-".to_string()
            } else {
                names.join(", ")
            }
        };
        let field = match f {
            Field::Data(id) => format!("`Data({})`", id.short_name()),
            other => format!("`{other:?}`"),
        };
        out += &format!(
            "| {field} | {} | {} | {} | {} |\n",
            f.state_path(),
            who(&|a| matches!(a, Access::Write(_))),
            who(&|a| matches!(a, Access::Accumulate(_))),
            who(&|a| matches!(a, Access::Read(_) | Access::ReadPrevious(_))),
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Phase, StageError, State};

    struct S(&'static str, Phase, Vec<Access>);
    impl Stage for S {
        fn name(&self) -> &str {
            self.0
        }
        fn phase(&self) -> Phase {
            self.1
        }
        fn access(&self) -> Vec<Access> {
            self.2.clone()
        }
        fn run(&mut self, _: &mut State) -> Result<(), StageError> {
            Ok(())
        }
    }

    #[test]
    fn the_table_lists_each_field_with_its_writers_accumulators_and_readers() {
        #[derive(Debug, Clone)]
        struct Heat;
        impl crate::Resource for Heat {
            fn hash_bits(&self, _: &mut dyn std::hash::Hasher) {}
        }
        let heat = Field::Data(crate::DataId::of::<Heat>());
        let a = S(
            "a",
            Phase::Force,
            vec![Access::Accumulate(Field::Forces), Access::Write(heat)],
        );
        let b = S(
            "b",
            Phase::Integrate,
            vec![Access::Read(Field::Forces), Access::Read(heat)],
        );
        let t = ownership_table(&[&a, &b]);
        assert!(
            t.contains("| `Forces` | `particles.force`, `.torque` (cleared by the pipeline every step) | - | `a` (Force) | `b` (Integrate) |"),
            "{t}"
        );
        assert!(t.contains("| `Data(Heat)` |"), "{t}");
        assert!(t.contains("| `a` (Force) | - | `b` (Integrate) |"), "{t}");
        assert!(
            t.contains("| `Bonds` | `bonds` (`BondList`) | - | - | - |"),
            "{t}"
        );
    }
}
