//! The variable table while [`variables!`](crate::variables) builds it, and the structured
//! names of array elements.

use fmi_export::Variable;

/// The structured name of an array element (1-based indices): `x` -> `x[1]`, `A` -> `A[1,2]`,
/// `der(x)` -> `der(x[1])`; a scalar keeps its name.
pub fn element_name(name: &str, indices: &[usize]) -> String {
    if indices.is_empty() {
        return name.to_string();
    }
    let list: Vec<String> = indices.iter().map(|i| (i + 1).to_string()).collect();
    let subscript = format!("[{}]", list.join(","));
    match name.strip_suffix(')') {
        Some(inner) => format!("{inner}{subscript})"),
        None => format!("{name}{subscript}"),
    }
}

/// The variable table while [`variables!`](crate::variables) builds it: the variables in
/// value-reference order and, per row, the value references of its elements (for the
/// dependencies of outputs and the states of derivatives, which name rows).
pub struct TableBuilder<S> {
    variables: Vec<Variable<S>>,
    rows: Vec<(&'static str, Vec<u32>)>,
}

impl<S> Default for TableBuilder<S> {
    fn default() -> Self {
        Self {
            variables: Vec::new(),
            rows: Vec::new(),
        }
    }
}

impl<S> TableBuilder<S> {
    /// Adds the next element of `row`; returns its value reference.
    pub fn add(&mut self, row: &'static str, variable: Variable<S>) -> u32 {
        let vr = u32::try_from(self.variables.len()).expect("fewer than 2^32 variables");
        self.variables.push(variable);
        match self.rows.last_mut() {
            Some((name, vrs)) if *name == row => vrs.push(vr),
            _ => self.rows.push((row, vec![vr])),
        }
        vr
    }

    /// The value references of the elements of an earlier row.
    pub fn row(&self, row: &str) -> &[u32] {
        self.rows
            .iter()
            .find(|(name, _)| *name == row)
            .map(|(_, vrs)| vrs.as_slice())
            .unwrap_or_else(|| panic!("row {row} is not declared before it is named"))
    }

    /// The number of elements `row` has so far (the index of its next element).
    pub fn elements(&self, row: &str) -> usize {
        match self.rows.last() {
            Some((name, vrs)) if *name == row => vrs.len(),
            _ => 0,
        }
    }

    pub fn into_variables(self) -> Vec<Variable<S>> {
        self.variables
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn element_names_are_structured() {
        assert_eq!(element_name("gamma", &[]), "gamma");
        assert_eq!(element_name("x", &[0]), "x[1]");
        assert_eq!(element_name("A", &[0, 1]), "A[1,2]");
        assert_eq!(element_name("der(x)", &[2]), "der(x[3])");
    }
}
