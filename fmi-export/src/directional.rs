//! Directional derivatives in Model Exchange (`fmi2GetDirectionalDerivative`, and
//! `fmi3GetDirectionalDerivative` once the front end has spread its arrays into their
//! elements): the layer checks what the importer asks for, the model computes its Jacobian
//! along the seed ([`ModelExchange::directional_derivative`]).

use crate::instance::{Instance, Status};
use crate::model_exchange::ModelExchange;
use crate::state_machine::{Call, FmiState};
use crate::state_machine_me::Interface;
use crate::variables::{Access, Causality, Variability};

/// What an importer asks of `fmi2GetDirectionalDerivative` (and of
/// `fmi3GetDirectionalDerivative`, its arrays spread into elements): scalar value references.
pub struct Request<'a> {
    pub unknowns: &'a [u32],
    pub knowns: &'a [u32],
    pub seed: &'a [f64],
    pub sensitivity: &'a mut [f64],
}

/// What a model gets ([`ModelExchange::directional_derivative`]): each known's slot with
/// its seed, the unknowns' slots, and where their derivatives go (one per unknown).
pub struct Seeds<'a, S> {
    pub known: &'a [(S, f64)],
    pub unknown: &'a [S],
    pub out: &'a mut [f64],
}

impl<M: ModelExchange> Instance<M> {
    /// `sensitivity[j]` = the derivative of the variable `unknowns[j]` along the direction
    /// `seed` of the variables `knowns` (of the [`Request`]), at the current time,
    /// states and inputs. Knowns: continuous states and continuous Real inputs; unknowns:
    /// state derivatives and Real outputs. Refused before initialization is done (the
    /// models' equations hold from then on), in Co-Simulation, and for a model that does not
    /// provide them.
    pub fn directional_derivative(&mut self, function: &str, request: Request) -> Status {
        let Request {
            unknowns,
            knowns,
            seed,
            sensitivity,
        } = request;
        if let Err(s) = self.enter(Call::GetDirectionalDerivative, function) {
            return s;
        }
        if self.interface != Interface::ModelExchange
            || !self.description.provides_directional_derivative
        {
            let interface = self.interface.name();
            return self.fail(&format!(
                "{function}: not provided in {interface} (providesDirectionalDerivative is false there)"
            ));
        }
        if self.state == FmiState::InitializationMode {
            return self.fail(&format!(
                "{function}: provided in event mode and continuous-time mode, not in initialization mode"
            ));
        }
        if knowns.len() != seed.len() || unknowns.len() != sensitivity.len() {
            return self.fail(&format!(
                "{function}: {} knowns with {} seeds, {} unknowns with {} sensitivities",
                knowns.len(),
                seed.len(),
                unknowns.len(),
                sensitivity.len()
            ));
        }
        let d = self.description;
        let mut known = Vec::with_capacity(knowns.len());
        for (&vr, &s) in knowns.iter().zip(seed) {
            let is_state = d.continuous_states().any(|(state, _)| state == vr);
            match d.variables.get(vr as usize) {
                Some(v)
                    if is_state
                        || (v.causality == Causality::Input
                            && v.ty.access() == Access::Real
                            && v.variability == Variability::Continuous) =>
                {
                    if !s.is_finite() {
                        return self.fail(&format!(
                            "{function}: the seed of \"{}\" is {s}, not finite",
                            v.name
                        ));
                    }
                    known.push((v.slot, s));
                }
                _ => {
                    return self.not_a(
                        function,
                        vr,
                        "known: a continuous state or a continuous Real input",
                    );
                }
            }
        }
        let mut unknown = Vec::with_capacity(unknowns.len());
        for &vr in unknowns {
            match d.variables.get(vr as usize) {
                Some(v)
                    if v.derivative_of.is_some()
                        || (v.causality == Causality::Output && v.ty.access() == Access::Real) =>
                {
                    unknown.push(v.slot)
                }
                _ => {
                    return self.not_a(
                        function,
                        vr,
                        "unknown: a state derivative or a Real output",
                    );
                }
            }
        }
        let seeds = Seeds {
            known: &known,
            unknown: &unknown,
            out: sensitivity,
        };
        match self.model.directional_derivative(seeds) {
            Ok(()) => Status::Ok,
            Err(message) => self.fail(&format!("{function}: {message}")),
        }
    }

    #[cold]
    fn not_a(&mut self, function: &str, vr: u32, what: &str) -> Status {
        let name = self
            .description
            .variables
            .get(vr as usize)
            .map_or_else(|| "no variable".to_string(), |v| format!("\"{}\"", v.name));
        self.fail(&format!(
            "{function}: value reference {vr} ({name}) is not a {what}"
        ))
    }
}
