//! The variable table while [`variables!`](crate::variables) builds it, and the structured
//! names of array elements.

use fmi_export::{Clock, Variable};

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
    clocks: Vec<Clock<S>>,
    rows: Vec<(&'static str, Vec<u32>)>,
}

/// What the table of a model declares: its variables (value references in row order) and
/// its output clocks (FMI 3.0 only, beside the variables).
pub struct Declared<S> {
    pub variables: Vec<Variable<S>>,
    pub clocks: Vec<Clock<S>>,
}

/// What one element of a row adds to the table: a variable or a clock.
pub trait Element<S> {
    fn add_to(self, table: &mut TableBuilder<S>, row: &'static str);
}

impl<S> Element<S> for Variable<S> {
    fn add_to(self, table: &mut TableBuilder<S>, row: &'static str) {
        table.add(row, self);
    }
}

impl<S> Element<S> for Clock<S> {
    fn add_to(self, table: &mut TableBuilder<S>, _row: &'static str) {
        table.clocks.push(self);
    }
}

impl<S> Default for TableBuilder<S> {
    fn default() -> Self {
        Self {
            variables: Vec::new(),
            clocks: Vec::new(),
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

    /// The value references of the elements of earlier rows, row after row.
    pub fn rows(&self, rows: &[&str]) -> Vec<u32> {
        rows.iter().flat_map(|r| self.row(r)).copied().collect()
    }

    /// The number of elements `row` has so far (the index of its next element).
    pub fn elements(&self, row: &str) -> usize {
        match self.rows.last() {
            Some((name, vrs)) if *name == row => vrs.len(),
            _ => 0,
        }
    }

    pub fn into_declared(self) -> Declared<S> {
        Declared {
            variables: self.variables,
            clocks: self.clocks,
        }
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
