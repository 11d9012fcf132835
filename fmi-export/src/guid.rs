//! The GUID: a fingerprint of the variable table, so that a modelDescription.xml and a
//! binary built from the same table agree, and any change to the interface changes it.

use crate::variables::{ModelDescription, Start};

/// FNV-1a, 64 bit, with a seed (two seeds give the 128 bits of the GUID).
fn fnv1a(seed: u64, bytes: &[u8]) -> u64 {
    let mut hash = seed;
    for &b in bytes {
        hash ^= u64::from(b);
        hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
    hash
}

/// The canonical text the fingerprint is taken over. Its sixth header field is the number
/// of enumeration types, which is 0 since the layer declares none: kept, so that a GUID
/// changes only when a model's interface does.
fn canonical<S>(d: &ModelDescription<S>) -> String {
    let mut text = format!(
        "{}|{}|{}|{}|{}|0|{}|{}\n",
        d.model_identifier,
        d.version,
        d.dimension,
        d.can_interpolate_inputs,
        d.max_output_derivative_order,
        d.model_exchange,
        d.event_indicators
    );
    for (vr, v) in d.variables.iter().enumerate() {
        let start = match v.start {
            Some(Start::Real(x)) => format!("{:016x}", x.to_bits()),
            Some(Start::Integer(i)) => i.to_string(),
            Some(Start::Boolean(b)) => b.to_string(),
            None => String::new(),
        };
        text.push_str(&format!(
            "{vr}|{}|{:?}|{:?}|{:?}|{:?}|{start}|{:?}\n",
            v.name, v.ty, v.causality, v.variability, v.initial, v.derivative_of
        ));
        if let Some((min, max)) = v.range {
            text.push_str(&format!("{vr}|range {min}..={max}\n"));
        }
    }
    text
}

/// The GUID of a model description, formatted as `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}`.
pub fn fingerprint<S>(d: &ModelDescription<S>) -> String {
    format_fingerprint(&canonical(d))
}

/// The fingerprint of a model description under another interface, named by `interface`
/// (FMI 3.0's instantiationToken: it differs from the FMI 2.0 GUID of the same table).
pub fn fingerprint_as<S>(interface: &str, d: &ModelDescription<S>) -> String {
    format_fingerprint(&format!("{interface}\n{}", canonical(d)))
}

fn format_fingerprint(text: &str) -> String {
    let hi = fnv1a(0xcbf2_9ce4_8422_2325, text.as_bytes());
    let lo = fnv1a(0x84222325_cbf29ce4, text.as_bytes());
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        hi >> 32,
        (hi >> 16) & 0xffff,
        hi & 0xffff,
        lo >> 48,
        lo & 0xffff_ffff_ffff
    )
}
