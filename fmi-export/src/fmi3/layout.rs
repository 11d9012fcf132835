//! The FMI 3.0 variables of a model: its scalar variable table grouped into arrays by the
//! structured names (`x[1]`, `x[2]` are the elements of `x`; `A[1,2]` of `A`; `der(x[1])` of
//! `der(x)`), plus the structural parameter `n` (the state dimension).
//!
//! Value references: `n` is 0, the others follow in the order of their first element in
//! the table, then the independent variable `time`, (Model Exchange) the array
//! `eventIndicators` and the model's clocks, so that they do not depend on n. The elements
//! of an array are in row-major order (the order of FMI 3.0's serialized arrays).

use crate::variables::{Access, ModelDescription, Variable};

/// The value reference of the structural parameter `n`.
pub const DIMENSION_VR: u32 = 0;

/// One FMI 3.0 variable: a scalar or an array of the scalar table's variables.
#[derive(Clone, Debug)]
pub struct Grouped {
    /// The FMI 3.0 name (the array's base name).
    pub name: String,
    /// The scalar table's value references of the elements, row-major.
    pub elements: Vec<u32>,
    /// The extent of each dimension; empty for a scalar.
    pub shape: Vec<usize>,
}

/// The FMI 3.0 variables of one state dimension; variable k has value reference k + 1.
#[derive(Clone, Debug)]
pub struct Layout {
    pub variables: Vec<Grouped>,
    /// Per scalar value reference: the FMI 3.0 value reference of its variable.
    group_of: Vec<u32>,
}

/// The base name and the 1-based indices of a structured name; no indices for a scalar.
fn split_name(name: &str) -> (String, Vec<usize>) {
    if let Some(inner) = name.strip_prefix("der(").and_then(|s| s.strip_suffix(')')) {
        let (base, indices) = split_name(inner);
        return (format!("der({base})"), indices);
    }
    let parsed = name.split_once('[').and_then(|(base, rest)| {
        let indices: Option<Vec<usize>> = rest
            .strip_suffix(']')?
            .split(',')
            .map(|i| i.trim().parse().ok().filter(|&i| i >= 1))
            .collect();
        Some((base.to_string(), indices?))
    });
    parsed.unwrap_or_else(|| (name.to_string(), Vec::new()))
}

impl Layout {
    /// Groups the variables of `d`. Panics (a defect of the model's table, found by the
    /// layer's tests) if an array's elements do not fill its shape.
    pub fn of<S>(d: &ModelDescription<S>) -> Layout {
        let mut variables: Vec<Grouped> = Vec::new();
        let mut indices: Vec<Vec<(Vec<usize>, u32)>> = Vec::new();
        let mut group_of = Vec::with_capacity(d.variables.len());
        for (vr, v) in d.variables.iter().enumerate() {
            let (base, index) = split_name(&v.name);
            let k = match variables.iter().position(|g| g.name == base) {
                Some(k) => k,
                None => {
                    variables.push(Grouped {
                        name: base,
                        elements: Vec::new(),
                        shape: vec![0; index.len()],
                    });
                    indices.push(Vec::new());
                    variables.len() - 1
                }
            };
            let g = &mut variables[k];
            assert_eq!(g.shape.len(), index.len(), "{}: mixed ranks", v.name);
            for (extent, &i) in g.shape.iter_mut().zip(&index) {
                *extent = (*extent).max(i);
            }
            indices[k].push((index, vr as u32));
            group_of.push(k as u32 + 1);
        }
        for (g, mut elements) in variables.iter_mut().zip(indices) {
            elements.sort();
            let size: usize = g.shape.iter().product();
            assert_eq!(
                size,
                elements.len(),
                "{}: elements do not fill its shape",
                g.name
            );
            g.elements = elements.into_iter().map(|(_, vr)| vr).collect();
        }
        Layout {
            variables,
            group_of,
        }
    }

    /// The variable with FMI 3.0 value reference `vr` (not `n`).
    pub fn get(&self, vr: u32) -> Option<&Grouped> {
        (vr as usize)
            .checked_sub(1)
            .and_then(|k| self.variables.get(k))
    }

    /// The value reference of the independent variable `time`, after the others.
    pub fn time_vr(&self) -> u32 {
        self.variables.len() as u32 + 1
    }

    /// The value reference of the array `eventIndicators` (Model Exchange's indicators as a
    /// variable, which FMI 3.0's ModelStructure refers to), after `time`.
    pub fn event_indicators_vr(&self) -> u32 {
        self.variables.len() as u32 + 2
    }

    /// The value reference of the model's clock `k` (FMI 3.0 only), after
    /// `eventIndicators`: the clocks come last, so that the other variables keep theirs.
    pub fn clock_vr(&self, k: usize) -> u32 {
        self.variables.len() as u32 + 3 + k as u32
    }

    /// The clock with value reference `vr`, if it is one of the `clocks` of the model.
    pub fn clock_of(&self, vr: u32, clocks: usize) -> Option<usize> {
        let k = (vr as usize).checked_sub(self.clock_vr(0) as usize)?;
        (k < clocks).then_some(k)
    }

    /// The FMI 3.0 value reference of the variable holding scalar `vr`.
    pub fn group_of(&self, scalar_vr: u32) -> u32 {
        self.group_of[scalar_vr as usize]
    }

    /// The first element's table row: what all elements share (type, causality, ...).
    pub fn row<'d, S>(&self, d: &'d ModelDescription<S>, g: &Grouped) -> &'d Variable<S> {
        &d.variables[g.elements[0] as usize]
    }

    /// The accessor family of a variable.
    pub fn access<S>(&self, d: &ModelDescription<S>, g: &Grouped) -> Access {
        self.row(d, g).ty.access()
    }
}

#[cfg(test)]
mod tests {
    use super::split_name;

    #[test]
    fn structured_names() {
        assert_eq!(split_name("A[1,2]"), ("A".into(), vec![1, 2]));
        assert_eq!(split_name("x[3]"), ("x".into(), vec![3]));
        assert_eq!(split_name("der(x[2])"), ("der(x)".into(), vec![2]));
        assert_eq!(split_name("der(u)"), ("der(u)".into(), vec![]));
        assert_eq!(split_name("lambda"), ("lambda".into(), vec![]));
    }
}
