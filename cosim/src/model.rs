//! An FMU of the loop with its kept instance: made on the first run, returned to the
//! instantiated state by fmi2Reset before every later one (both runners use it).

use fmu_host::fmi2::checked::CheckedInstance as Instance;

use std::path::Path;

use fmu_host::library::Interface;

use crate::fmu::Fmu;

/// Instance counts, for tests and reports.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    pub instantiations: u64,
    pub resets: u64,
    pub runs: u64,
}

/// One FMU of the loop and its instance.
pub(crate) struct Model {
    pub(crate) fmu: Fmu,
    pub(crate) instance_name: &'static str,
    pub(crate) instance: Option<Instance>,
    /// Instantiated and not used since: the next run needs no reset.
    pub(crate) fresh: bool,
}

impl Model {
    /// `fmu` in the role `instance_name`, no instance yet.
    fn new(fmu: Fmu, instance_name: &'static str) -> Self {
        Self {
            fmu,
            instance_name,
            instance: None,
            fresh: false,
        }
    }

    /// The controller and the plant of a loop, imported for `interface`.
    pub(crate) fn pair(
        ctrl: impl AsRef<Path>,
        plant: impl AsRef<Path>,
        interface: Interface,
    ) -> Result<(Self, Self), String> {
        Ok((
            Self::new(Fmu::load(ctrl, "controller", interface)?, "controller"),
            Self::new(Fmu::load(plant, "plant", interface)?, "plant"),
        ))
    }

    /// An instance in the instantiated state: the kept one after fmi2Reset, or a new one
    /// when there is none or its reset fails (e.g. after fmi2Fatal).
    pub(crate) fn ready(&mut self, stats: &mut Stats) -> Result<&mut Instance, String> {
        if let Some(s) = self.instance.as_mut()
            && !self.fresh
        {
            match s.reset() {
                Ok(()) => stats.resets += 1,
                Err(_) => self.instance = None,
            }
        }
        if let Some(s) = self.instance.as_ref() {
            // the messages of earlier runs are no part of this run's error sentences
            s.clear_messages();
        }
        if self.instance.is_none() {
            self.instance = Some(self.fmu.instantiate(self.instance_name)?);
            stats.instantiations += 1;
        }
        self.fresh = false;
        Ok(self.instance.as_mut().expect("instantiated above"))
    }
}
