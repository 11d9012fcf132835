//! A model variable as both FMI versions declare it (FMI 2.0 section 2.2.7, FMI 3.0 section
//! 2.4.7): its name, value reference, type element, causality, variability, `initial`, the
//! `start`, `min` and `max` attributes as written and (FMI 3.0) its dimensions, read with the
//! standards' defaults; and the lookups both model descriptions make. What differs between the
//! versions (the type elements, the causalities, the default variability) is a [`Schema`].

use std::fmt::Debug;

use crate::xml_elements::Attributes;

/// An enumeration of attribute values: `Name { Variant = "text", ... }` defines the enum,
/// `as_str` (the text) and its [`AttributeValue`] (`from_text`).
macro_rules! attribute_values {
    ($(#[$m:meta])* $name:ident { $($variant:ident = $text:literal),* $(,)? }) => {
        $(#[$m])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum $name { $($variant),* }

        impl $name {
            /// The attribute value (the element name of a type).
            pub fn as_str(self) -> &'static str {
                match self { $(Self::$variant => $text),* }
            }

        }

        impl $crate::variable::AttributeValue for $name {
            fn from_text(text: &str) -> Option<Self> {
                match text {
                    $($text => Some(Self::$variant),)*
                    _ => None,
                }
            }
        }
    };
}

/// One of the values an attribute (or the name of a type element) may take.
pub trait AttributeValue: Copy + Debug + PartialEq {
    /// The value written `text`, if it is one.
    fn from_text(text: &str) -> Option<Self>;

    /// The value of `attribute` written `text`; an error names both.
    fn parse(attribute: &str, text: &str) -> Result<Self, String> {
        Self::from_text(text)
            .ok_or_else(|| format!("{attribute}=\"{text}\" is not a value FMI defines"))
    }
}

attribute_values! {
    /// The `variability` attribute (the same five values in both versions).
    Variability { Constant = "constant", Fixed = "fixed", Tunable = "tunable", Discrete = "discrete", Continuous = "continuous" }
}

attribute_values! {
    /// The `initial` attribute (absent when the FMU leaves it to the defaults).
    Initial { Exact = "exact", Approx = "approx", Calculated = "calculated" }
}

/// What one FMI version's variables are made of.
pub trait Schema {
    /// The type elements.
    type Type: AttributeValue;
    /// The `causality` values (default `local` in both versions).
    type Causality: AttributeValue;
    /// The variability of a variable of type `ty` that declares none.
    fn default_variability(ty: Self::Type) -> Variability;
}

/// One `<Dimension>` of an array variable (FMI 3.0).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dimension {
    /// `start`: a fixed size.
    Fixed(usize),
    /// `valueReference`: the size is the value of that structural parameter.
    Structural(u32),
}

/// A variable (a scalar or, in FMI 3.0, an array).
#[derive(Clone, Debug)]
pub struct Variable<S: Schema> {
    pub name: String,
    /// valueReference.
    pub vr: u32,
    /// The type element.
    pub ty: S::Type,
    pub causality: S::Causality,
    pub variability: Variability,
    /// None where the attribute is absent (the standard's defaults then apply).
    pub initial: Option<Initial>,
    /// The `start` attribute as written (space-separated for arrays).
    pub start: Option<String>,
    pub min: Option<String>,
    pub max: Option<String>,
    /// Empty for a scalar (every FMI 2.0 variable).
    pub dimensions: Vec<Dimension>,
}

impl<S: Schema> Variable<S> {
    /// The variable the element `element` with the attributes `declaration` declares (name,
    /// valueReference, causality, variability, initial), of the type `ty` whose element has
    /// the attributes `values` (start, min, max; FMI 3.0: the same element).
    pub(crate) fn read(
        element: &str,
        declaration: &Attributes,
        ty: S::Type,
        values: &Attributes,
    ) -> Result<Self, String> {
        let name = declaration.required(element, "name")?.to_owned();
        let vr = declaration
            .number("valueReference")?
            .ok_or_else(|| format!("{name}: no valueReference"))?;
        let causality = declaration.get("causality").unwrap_or("local");
        let variability = declaration
            .get("variability")
            .map(|text| Variability::parse("variability", text))
            .transpose()?;
        let initial = declaration
            .get("initial")
            .map(|text| Initial::parse("initial", text))
            .transpose()?;
        let written = |key| values.get(key).map(str::to_owned);
        Ok(Self {
            name,
            vr,
            ty,
            causality: S::Causality::parse("causality", causality)?,
            variability: variability.unwrap_or_else(|| S::default_variability(ty)),
            initial,
            start: written("start"),
            min: written("min"),
            max: written("max"),
            dimensions: Vec::new(),
        })
    }

    /// Calculated from the parameters and inputs (read in initialization mode, it is
    /// calculated from the values set so far).
    pub fn is_calculated(&self) -> bool {
        self.initial == Some(Initial::Calculated)
    }

    pub fn is_array(&self) -> bool {
        !self.dimensions.is_empty()
    }

    /// The number of elements when every structural parameter `p` has the value `size(p)`.
    pub fn elements(&self, size: impl Fn(u32) -> usize) -> usize {
        self.dimensions
            .iter()
            .map(|d| match *d {
                Dimension::Fixed(n) => n,
                Dimension::Structural(vr) => size(vr),
            })
            .product()
    }
}

/// The variable called `name`.
pub(crate) fn named<'a, S: Schema>(
    variables: &'a [Variable<S>],
    name: &str,
) -> Option<&'a Variable<S>> {
    variables.iter().find(|v| v.name == name)
}

/// One past the largest value reference: the first unknown one.
pub(crate) fn first_unknown_vr<S: Schema>(variables: &[Variable<S>]) -> u32 {
    variables.iter().map(|v| v.vr).max().map_or(0, |m| m + 1)
}
