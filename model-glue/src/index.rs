//! Array indices held in slots.

/// A 0-based array index held in a slot: 32 bits, so that a slot (and the layer's dispatch
/// entry around it) stays small enough to be passed in registers on the path of every get
/// and set. (n is far below 2^32: the table has n^2 + ... variables.)
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Index(u32);

impl Index {
    pub fn new(i: usize) -> Self {
        Self(u32::try_from(i).expect("an array index below 2^32"))
    }

    #[inline]
    pub fn get(self) -> usize {
        self.0 as usize
    }
}
