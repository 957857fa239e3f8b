//! Energy ledger: every stage books the work it dissipates or injects here, under a named
//! account, so that conservation tests and reports can close the balance
//! `dE_kin + dE_stored + dissipated = W_ext`.
//!
//! The ledger is open: a physics crate declares its accounts as constants
//! ([`EnergyAccount::dissipated`], [`EnergyAccount::work`], [`EnergyAccount::heat`]) and books
//! into them with [`EnergyLedger::add`]; `hfdem-core` knows none of them. A stage registers its
//! accounts in [`crate::Stage::setup`] ([`EnergyLedger::register`]) so that they are listed (at
//! zero) from the first step on; an account booked before it was registered is registered then.
//! The balance helpers ([`EnergyLedger::dissipated_j`], [`EnergyLedger::work_j`],
//! [`EnergyLedger::heat_j`]) sum the registered accounts of one kind in the order they were
//! registered, so a run's sums have the same bits on every machine.

/// What an account's energy is, for the balance helpers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum EnergyKind {
    /// Mechanical energy turned into something the model does not follow (dashpots, slip,
    /// damping, broken bonds), >= 0.
    Dissipated,
    /// Work done on the particles from outside (moving walls, pumps), of either sign.
    Work,
    /// Heat exchanged with the particles (thermal models), of either sign.
    Heat,
}

impl EnergyKind {
    /// Name for reports.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Dissipated => "dissipated",
            Self::Work => "work",
            Self::Heat => "heat",
        }
    }
}

/// A named account of the [`EnergyLedger`]: declared as a constant by the crate whose stage
/// books it, e.g. `pub const FRICTION: EnergyAccount = EnergyAccount::dissipated("friction_j");`.
/// Two accounts are the same account when their names are equal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct EnergyAccount {
    /// The account's name, in J (ending in `_j` by convention), unique in a run.
    pub name: &'static str,
    /// What kind of energy it books.
    pub kind: EnergyKind,
}

impl EnergyAccount {
    /// An account of dissipated energy.
    pub const fn dissipated(name: &'static str) -> Self {
        Self {
            name,
            kind: EnergyKind::Dissipated,
        }
    }

    /// An account of external work.
    pub const fn work(name: &'static str) -> Self {
        Self {
            name,
            kind: EnergyKind::Work,
        }
    }

    /// An account of heat.
    pub const fn heat(name: &'static str) -> Self {
        Self {
            name,
            kind: EnergyKind::Heat,
        }
    }
}

/// One registered account and its total so far.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnergyEntry {
    /// The account.
    pub account: EnergyAccount,
    /// Energy booked so far, J.
    pub value_j: f64,
}

/// Energy booked by stages under named accounts, each in joules and accumulated over the run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EnergyLedger {
    entries: Vec<EnergyEntry>,
}

impl EnergyLedger {
    /// Registers `account` (at zero) if it is not registered yet, and returns its index. An
    /// account registered again under the same name with another kind is a programming error of
    /// the stages involved and panics with both kinds named.
    pub fn register(&mut self, account: EnergyAccount) -> usize {
        if let Some(k) = self.position(account.name) {
            let old = self.entries[k].account.kind;
            assert!(
                old == account.kind,
                "energy account `{}` registered as {} and as {}",
                account.name,
                old.as_str(),
                account.kind.as_str()
            );
            return k;
        }
        self.entries.push(EnergyEntry {
            account,
            value_j: 0.0,
        });
        self.entries.len() - 1
    }

    fn position(&self, name: &str) -> Option<usize> {
        self.entries.iter().position(|e| e.account.name == name)
    }

    /// Books `energy_j` into `account` (registering it first if needed).
    #[inline]
    pub fn add(&mut self, account: EnergyAccount, energy_j: f64) {
        let k = match self.position(account.name) {
            Some(k) => k,
            None => self.register(account),
        };
        self.entries[k].value_j += energy_j;
    }

    /// The total of the account named `name`, J (0 when nothing registered it).
    pub fn get(&self, name: &str) -> f64 {
        self.position(name).map_or(0.0, |k| self.entries[k].value_j)
    }

    /// The total of `account`, J (0 when it is not registered).
    pub fn value(&self, account: EnergyAccount) -> f64 {
        self.get(account.name)
    }

    /// Sets the total of `account` (registering it), J: for tests and for restoring a state.
    pub fn set(&mut self, account: EnergyAccount, energy_j: f64) {
        let k = self.register(account);
        self.entries[k].value_j = energy_j;
    }

    /// The registered accounts in registration order.
    pub fn entries(&self) -> &[EnergyEntry] {
        &self.entries
    }

    fn sum(&self, kind: EnergyKind) -> f64 {
        self.entries
            .iter()
            .filter(|e| e.account.kind == kind)
            .fold(0.0, |s, e| s + e.value_j)
    }

    /// Total dissipated energy in J (every [`EnergyKind::Dissipated`] account).
    pub fn dissipated_j(&self) -> f64 {
        self.sum(EnergyKind::Dissipated)
    }

    /// Total external work in J (every [`EnergyKind::Work`] account).
    pub fn work_j(&self) -> f64 {
        self.sum(EnergyKind::Work)
    }

    /// Total heat in J (every [`EnergyKind::Heat`] account).
    pub fn heat_j(&self) -> f64 {
        self.sum(EnergyKind::Heat)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: EnergyAccount = EnergyAccount::dissipated("a_j");
    const B: EnergyAccount = EnergyAccount::work("b_j");
    const C: EnergyAccount = EnergyAccount::dissipated("c_j");

    #[test]
    fn accounts_sum_by_kind_in_registration_order() {
        let mut l = EnergyLedger::default();
        assert_eq!(l.dissipated_j(), 0.0);
        l.register(C);
        l.add(A, 1.0);
        l.add(B, -3.0);
        l.add(C, 0.5);
        l.add(A, 2.0);
        assert_eq!(l.get("a_j"), 3.0);
        assert_eq!(l.value(B), -3.0);
        assert_eq!(l.get("missing_j"), 0.0);
        assert_eq!(l.dissipated_j(), 3.5);
        assert_eq!(l.work_j(), -3.0);
        assert_eq!(l.heat_j(), 0.0);
        let names: Vec<_> = l.entries().iter().map(|e| e.account.name).collect();
        assert_eq!(names, ["c_j", "a_j", "b_j"]);
        l.set(A, 0.25);
        assert_eq!(l.get("a_j"), 0.25);
    }

    #[test]
    #[should_panic(expected = "registered as dissipated and as work")]
    fn one_name_with_two_kinds_panics() {
        let mut l = EnergyLedger::default();
        l.register(A);
        l.register(EnergyAccount::work("a_j"));
    }
}
