//! One declaration per variable: [`variables!`](crate::variables) turns a model's table of
//! rows (name, slot, array dimensions, kind and causality, type, modifiers, accessor,
//! description) into the slot enum, the variable table (value references in row order,
//! arrays element by element), typed get and set, and the serialized state of the
//! parameters and inputs. The layer then derives modelDescription.xml, the GUID and the
//! dispatch from the table, and packaging the documentation pages and interface tables.
//! The values the expansion passes around are [`crate::value`], the table it builds
//! [`crate::table`].

/// Declares a model's variables in one table, one row per variable (or array):
///
/// ```text
/// model_glue::variables! {
///     /// The variables of `m`.
///     pub enum MSlot for MFmu(self, n = self.x.len()) {
///         // slot (array indices)  kind (rows it names)  type  name  modifiers = get, set |v| ...; description
///         Gain: parameter Real "gain" .tunable() = self.gain, set |v| self.gain = v;
///             "gain of the law";
///         X(i < n): input Real "x" = self.x[i], set |v| self.x[i] = finite_input(v)?;
///             "measured state";
///         Y: output(X) Real "y" .with_unit("m") = self.gain * self.x[0]; "output";
///         DerX(i < n): der(X) Real "der(x)" = self.rate(i); "x' = ...";
///         Event: clock(X) Integer "event" = self.events; "ticks at every event";
///     }
/// }
/// ```
///
/// - kinds: `parameter` (fixed, exact start), `input`, `output(ROWS)` (with the inputs it
///   depends on directly; `output` alone: none), `calculated` (calculated parameter),
///   `der(ROW)` (the derivative of that row's continuous states, element by element),
///   `clock(ROWS)` (an output Clock of FMI 3.0, with the inputs it depends on: no FMI 2.0
///   variable and no value reference of the table; its accessor is the Integer count of
///   its ticks so far, and the layer ticks the clock when the count changes);
/// - modifiers: the builder methods of `fmi_export::Variable` (`.tunable()`,
///   `.with_unit("s")`, `.with_range(1, 4)`, `.with_variability(...)`);
/// - the accessor: `= GET` (an expression of the receiver and the indices) and, for the
///   variables a master may set, `, set |v| SET` (`?` returns the refusal); for a field of
///   the model's parameters, `in params.FIELD` (or a path of fields, `in params.FIELD.FIELD`,
///   and an index, `in params.FIELD[INDEX]`) stands for
///   `= self.params.FIELD, set |v| self.params_mut().FIELD = v` (the model has
///   `params_mut()`, which gives its parameters to be written);
/// - the start value of parameters and inputs is what GET gives on a fresh instance
///   (`Model::new(n)`), so that it is written once, where the instance is made;
/// - dimensions are expressions of `n`, the receiver's state dimension; indices are
///   0-based in the accessor, 1-based in the names (`x[1]`, `A[1,2]`, `der(x[1])`).
///
/// It generates the enum and, on the model type, `declared_variables(n)` (the table),
/// `declared_value(slot)` and `set_declared(slot, value)` (get and set of every row), and
/// `encode_declared` / `decode_declared` (the parameters and inputs, in table order, for
/// the serialized state). [`declared_items!`](crate::declared_items) writes the `Model`
/// items that only forward to them.
#[macro_export]
macro_rules! variables {
    (
        $(#[$meta:meta])*
        $vis:vis enum $slot_ty:ident for $model:ident ($this:tt, $n:ident = $n_of:expr) {
            $(
                $slot:ident $( ( $( $idx:ident < $dim:expr ),+ ) )? :
                $kind:ident $( ( $( $kind_arg:ident ),* ) )? $ty:ident $name:literal
                $( . $modifier:ident ( $( $modifier_arg:expr ),* ) )*
                $( in params $( . $field:ident )+ $( [ $index:expr ] )? )?
                $( = $get:expr $( , set | $v:ident | $set:expr )? )? ;
                $desc:expr ;
            )*
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        $vis enum $slot_ty {
            $( $slot $( ( $( $crate::__index_type!($idx) ),+ ) )? , )*
        }

        impl $model {
            /// The variable table for state dimension `n` (value references in row order)
            /// and the clocks.
            fn declared_variables($n: usize) -> $crate::table::Declared<$slot_ty> {
                let fresh = <$model as $crate::Model>::new($n);
                let mut table = $crate::table::TableBuilder::default();
                $(
                    $crate::__each!([$( $( $idx < $dim ),+ )?] $slot_ty::$slot, |slot, indices| {
                        let row = stringify!($slot);
                        let element = table.elements(row);
                        let variable = $crate::__variable!(
                            $kind $( ( $( $kind_arg ),* ) )?,
                            table, fresh, slot, element, $ty,
                            $crate::table::element_name($name, indices),
                            $desc
                        ) $( . $modifier ( $( $modifier_arg ),* ) )*;
                        let _ = element;
                        $crate::table::Element::add_to(variable, &mut table, row);
                    });
                )*
                table.into_declared()
            }

            /// The value of a variable.
            #[inline(always)]
            fn declared_value(&$this, slot: $slot_ty) -> $crate::value::Value {
                match slot {
                    $(
                        $slot_ty::$slot $( ( $( $idx ),+ ) )? => {
                            $( $( let $idx = $idx.get(); )+ )?
                            $crate::value::Value::$ty($crate::__get!(
                                $this, [$( $get )?] [$( $( . $field )+ $( [$index] )? )?]
                            ))
                        }
                    )*
                }
            }

            /// Sets a parameter or an input (the layer has checked that it may): the inputs'
            /// setters inline, on the path of every exchange, each parameter's setter out of
            /// it ([`out_of_line`](crate::variables::out_of_line)).
            #[inline(always)]
            fn set_declared(
                &mut $this,
                slot: $slot_ty,
                value: $crate::value::Value,
            ) -> $crate::ModelResult<()> {
                match slot {
                    $(
                        $slot_ty::$slot $( ( $( $idx ),+ ) )? => $crate::__set_arm!(
                            $kind, $this, value, $ty, [$( $( $idx ),+ )?],
                            [$( $( | $v | $set )? )? $( in params $( . $field )+ $( [$index] )? )?]
                        ),
                    )*
                }
            }

            /// Writes the parameters and inputs, in table order.
            fn encode_declared(&$this, w: &mut $crate::codec::Writer) {
                let $n = $n_of;
                $(
                    $crate::__if_state!($kind, {
                        $crate::__each!([$( $( $idx < $dim ),+ )?] $slot_ty::$slot, |slot, indices| {
                            let _ = indices;
                            $this.declared_value(slot).encode(w);
                        });
                    });
                )*
            }

            /// Reads what [`Self::encode_declared`] wrote, through the setters (which check
            /// each value as a set would).
            fn decode_declared(
                &mut $this,
                r: &mut $crate::codec::Reader,
            ) -> ::std::result::Result<(), $crate::codec::DecodeError> {
                let $n = $n_of;
                $(
                    $crate::__if_state!($kind, {
                        $crate::__each!([$( $( $idx < $dim ),+ )?] $slot_ty::$slot, |slot, indices| {
                            let _ = indices;
                            let value = $this.declared_value(slot).decode_like(r)?;
                            $this.set_declared(slot, value).map_err(|e| {
                                $crate::codec::DecodeError(format!(
                                    "serialized state is corrupted: {}: {e}",
                                    stringify!($slot)
                                ))
                            })?;
                        });
                    });
                )*
                Ok(())
            }
        }
    };
}

/// The `Model` items of a model declared with [`variables!`](crate::variables), inside its
/// `impl Model` block: the slot type, typed get and set forwarded to the declaration, and
/// `describe` from the table and the model's [`About`](crate::about::About) (for the state
/// dimension the layer asks for, or a fixed one: `dimension = 2`); with a last
/// `no_checkpoint`, also the checkpoint items of [`no_checkpoint!`](crate::no_checkpoint).
#[macro_export]
macro_rules! declared_items {
    ($slot_ty:ident, $about:expr $( , dimension = $dim:expr )?, no_checkpoint) => {
        $crate::declared_items!($slot_ty, $about $( , dimension = $dim )?);
        $crate::no_checkpoint!();
    };
    ($slot_ty:ident, $about:expr) => {
        fn describe(n: usize) -> $crate::ModelDescription<$slot_ty> {
            $about.describe(n, Self::declared_variables(n))
        }

        $crate::declared_items!(@accessors $slot_ty);
    };
    ($slot_ty:ident, $about:expr, dimension = $dim:expr) => {
        fn describe(_n: usize) -> $crate::ModelDescription<$slot_ty> {
            $about.describe($dim, Self::declared_variables($dim))
        }

        $crate::declared_items!(@accessors $slot_ty);
    };
    (@accessors $slot_ty:ident) => {
        type Slot = $slot_ty;

        #[inline]
        fn get_real(&self, slot: $slot_ty) -> f64 {
            self.declared_value(slot).real()
        }

        #[inline]
        fn set_real(&mut self, slot: $slot_ty, value: f64) -> $crate::ModelResult<()> {
            self.set_declared(slot, $crate::value::Value::Real(value))
        }

        fn get_integer(&self, slot: $slot_ty) -> i32 {
            self.declared_value(slot).integer()
        }

        fn set_integer(&mut self, slot: $slot_ty, value: i32) -> $crate::ModelResult<()> {
            self.set_declared(slot, $crate::value::Value::Integer(value))
        }

        fn get_boolean(&self, slot: $slot_ty) -> bool {
            self.declared_value(slot).boolean()
        }

        fn set_boolean(&mut self, slot: $slot_ty, value: bool) -> $crate::ModelResult<()> {
            self.set_declared(slot, $crate::value::Value::Boolean(value))
        }
    };
}

/// The checkpoint items of a model whose failed step changes nothing (it fails before any
/// change, or commits its changes only on success): nothing to save or restore.
#[macro_export]
macro_rules! no_checkpoint {
    () => {
        type Checkpoint = ();

        fn checkpoint(&self) {}

        fn rollback(&mut self, _checkpoint: ()) {}
    };
}

/// The type of one array index in a slot.
#[doc(hidden)]
#[macro_export]
macro_rules! __index_type {
    ($idx:ident) => {
        $crate::Index
    };
}

/// Runs `body` for each element of a row (0, 1 or 2 dimensions, row-major), with the
/// element's slot and its 0-based indices.
#[doc(hidden)]
#[macro_export]
macro_rules! __each {
    ([] $slot:path, |$s:ident, $ix:ident| $body:block) => {{
        let $s = $slot;
        let $ix: &[usize] = &[];
        $body
    }};
    ([$i:ident < $di:expr] $slot:path, |$s:ident, $ix:ident| $body:block) => {
        for $i in 0..$di {
            let $s = $slot($crate::Index::new($i));
            let $ix: &[usize] = &[$i];
            $body
        }
    };
    ([$i:ident < $di:expr, $j:ident < $dj:expr] $slot:path, |$s:ident, $ix:ident| $body:block) => {
        for $i in 0..$di {
            for $j in 0..$dj {
                let $s = $slot($crate::Index::new($i), $crate::Index::new($j));
                let $ix: &[usize] = &[$i, $j];
                $body
            }
        }
    };
}

/// The variable of one row element, by the row's kind.
#[doc(hidden)]
#[macro_export]
macro_rules! __variable {
    (parameter, $t:ident, $fresh:ident, $slot:ident, $k:ident, $ty:ident, $name:expr, $desc:expr) => {
        $crate::Variable::parameter($name, $slot, $fresh.declared_value($slot).start(), $desc)
    };
    (input, $t:ident, $fresh:ident, $slot:ident, $k:ident, $ty:ident, $name:expr, $desc:expr) => {
        $crate::Variable::input($name, $slot, $fresh.declared_value($slot).start(), $desc)
    };
    (output $( ( $( $dep:ident ),* ) )?, $t:ident, $fresh:ident, $slot:ident, $k:ident, $ty:ident, $name:expr, $desc:expr) => {
        $crate::Variable::output(
            $name,
            $slot,
            $crate::VarType::$ty,
            $t.rows(&[$( $( stringify!($dep) ),* )?]),
            $desc,
        )
    };
    (calculated, $t:ident, $fresh:ident, $slot:ident, $k:ident, Real, $name:expr, $desc:expr) => {
        $crate::Variable::calculated_parameter($name, $slot, $desc)
    };
    (der($state:ident), $t:ident, $fresh:ident, $slot:ident, $k:ident, Real, $name:expr, $desc:expr) => {
        $crate::Variable::derivative($name, $slot, $t.row(stringify!($state))[$k], $desc)
    };
    (clock $( ( $( $dep:ident ),* ) )?, $t:ident, $fresh:ident, $slot:ident, $k:ident, Integer, $name:expr, $desc:expr) => {
        $crate::Clock {
            name: $name,
            slot: $slot,
            description: ::std::string::String::from($desc),
            dependencies: $t.rows(&[$( $( stringify!($dep) ),* )?]),
        }
    };
}

/// The getter of one row: its own, or the field of the model's parameters.
#[doc(hidden)]
#[macro_export]
macro_rules! __get {
    ($this:tt, [$get:expr] []) => {
        $get
    };
    ($this:tt, [] [$( . $field:ident )+ $( [$index:expr] )?]) => {
        $this.params $( . $field )+ $( [$index] )?
    };
}

/// The setter arm of one row: the row's own, that of a field of the model's parameters, or
/// none (outputs, calculated values).
#[doc(hidden)]
#[macro_export]
macro_rules! __set {
    ($this:tt, $value:ident, $ty:ident, [$( $idx:ident ),*], [| $v:ident | $set:expr]) => {{
        $( let $idx = $idx.get(); )*
        let $v = $crate::value::FromValue::from_value($value);
        $crate::__typed!($ty, $v);
        $set;
        Ok(())
    }};
    ($this:tt, $value:ident, $ty:ident, [$( $idx:ident ),*], [in params $( . $field:ident )+ $( [$index:expr] )?]) => {
        $crate::__set!($this, $value, $ty, [$( $idx ),*], [|v| $this.params_mut() $( . $field )+ $( [$index] )? = v])
    };
    ($this:tt, $value:ident, $ty:ident, [$( $idx:ident ),*], []) => {{
        $( let _ = $idx; )*
        unreachable!("the layer sets only parameters and inputs")
    }};
}

/// The arm of `set_declared`: an input's setter, a parameter's setter out of line, or none.
#[doc(hidden)]
#[macro_export]
macro_rules! __set_arm {
    (input, $this:tt, $value:ident, $ty:ident, [$( $idx:ident ),*], $setter:tt) => {
        $crate::__set!($this, $value, $ty, [$( $idx ),*], $setter)
    };
    (parameter, $this:tt, $value:ident, $ty:ident, [$( $idx:ident ),*], $setter:tt) => {
        $crate::variables::out_of_line(|| $crate::__set!($this, $value, $ty, [$( $idx ),*], $setter))
    };
    ($kind:ident, $this:tt, $value:ident, $ty:ident, [$( $idx:ident ),*], $setter:tt) => {
        $crate::__set!($this, $value, $ty, [$( $idx ),*], [])
    };
}

/// Runs `set` in a function of its own, never inlined: a parameter's setter, kept out of
/// `set_declared` so that the inputs' path through it stays small.
#[doc(hidden)]
#[inline(never)]
pub fn out_of_line<R>(set: impl FnOnce() -> R) -> R {
    set()
}

/// Fixes the Rust type of a setter's value to the row's type.
#[doc(hidden)]
#[macro_export]
macro_rules! __typed {
    (Real, $v:ident) => {
        let _: f64 = $v;
    };
    (Integer, $v:ident) => {
        let _: i32 = $v;
    };
    (Boolean, $v:ident) => {
        let _: bool = $v;
    };
}

/// The block, for the rows that are part of the serialized state (parameters and inputs).
#[doc(hidden)]
#[macro_export]
macro_rules! __if_state {
    (parameter, $body:block) => {
        $body
    };
    (input, $body:block) => {
        $body
    };
    ($other:ident, $body:block) => {};
}
