//! A minimal little-endian byte codec for serialized FMU states: the FMI layer writes its
//! envelope with it, the model cores their dynamic state (they depend on this crate only,
//! not on the FMI layer).
//!
//! Models write their dynamic state with [`Writer`] and read it back with [`Reader`];
//! every read is bounds-checked, so a truncated or corrupted blob yields an error,
//! never a panic. (No serde: the states are a few dozen numbers, and a hand-written,
//! versioned layout keeps the format explicit and stable.)

/// Appends values to a byte buffer in little-endian order.
pub struct Writer<'a> {
    out: &'a mut Vec<u8>,
}

impl<'a> Writer<'a> {
    pub fn new(out: &'a mut Vec<u8>) -> Self {
        Self { out }
    }
    pub fn f64(&mut self, v: f64) {
        self.out.extend_from_slice(&v.to_bits().to_le_bytes());
    }
    pub fn u64(&mut self, v: u64) {
        self.out.extend_from_slice(&v.to_le_bytes());
    }
    pub fn u32(&mut self, v: u32) {
        self.out.extend_from_slice(&v.to_le_bytes());
    }
    pub fn i32(&mut self, v: i32) {
        self.out.extend_from_slice(&v.to_le_bytes());
    }
    pub fn bool(&mut self, v: bool) {
        self.out.push(u8::from(v));
    }
    pub fn f64s(&mut self, vs: &[f64]) {
        self.u64(vs.len() as u64);
        for &v in vs {
            self.f64(v);
        }
    }
    pub fn bytes(&mut self, bytes: &[u8]) {
        self.out.extend_from_slice(bytes);
    }
}

/// Reads values written by [`Writer`]; each read fails cleanly past the end.
pub struct Reader<'a> {
    bytes: &'a [u8],
}

/// A serialized state could not be decoded.
#[derive(Debug, Clone, PartialEq)]
pub struct DecodeError(pub String);

impl std::fmt::Display for DecodeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl<'a> Reader<'a> {
    pub fn new(bytes: &'a [u8]) -> Self {
        Self { bytes }
    }
    pub fn remaining(&self) -> usize {
        self.bytes.len()
    }
    pub fn take(&mut self, n: usize) -> Result<&'a [u8], DecodeError> {
        if self.bytes.len() < n {
            return Err(DecodeError(format!(
                "serialized state is truncated: needed {n} more bytes, {} left",
                self.bytes.len()
            )));
        }
        let (head, tail) = self.bytes.split_at(n);
        self.bytes = tail;
        Ok(head)
    }
    fn array<const N: usize>(&mut self) -> Result<[u8; N], DecodeError> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N)?);
        Ok(a)
    }
    pub fn f64(&mut self) -> Result<f64, DecodeError> {
        Ok(f64::from_bits(u64::from_le_bytes(self.array()?)))
    }
    pub fn u64(&mut self) -> Result<u64, DecodeError> {
        Ok(u64::from_le_bytes(self.array()?))
    }
    pub fn u32(&mut self) -> Result<u32, DecodeError> {
        Ok(u32::from_le_bytes(self.array()?))
    }
    pub fn i32(&mut self) -> Result<i32, DecodeError> {
        Ok(i32::from_le_bytes(self.array()?))
    }
    pub fn bool(&mut self) -> Result<bool, DecodeError> {
        match self.array::<1>()?[0] {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(DecodeError(format!(
                "serialized state is corrupted: {b} is not a boolean"
            ))),
        }
    }
    /// Reads a length-prefixed list of f64 into `dst`, whose length it must match.
    pub fn f64s_into(&mut self, dst: &mut [f64]) -> Result<(), DecodeError> {
        let len = self.u64()?;
        if len != dst.len() as u64 {
            return Err(DecodeError(format!(
                "serialized state is corrupted: expected {} values, found a length of {len}",
                dst.len()
            )));
        }
        for d in dst.iter_mut() {
            *d = self.f64()?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_truncation() {
        let mut buf = Vec::new();
        let mut w = Writer::new(&mut buf);
        w.f64(-0.0);
        w.u32(7);
        w.bool(true);
        w.f64s(&[1.5, f64::NAN]);
        let mut r = Reader::new(&buf);
        assert_eq!(r.f64().unwrap().to_bits(), (-0.0f64).to_bits());
        assert_eq!(r.u32().unwrap(), 7);
        assert!(r.bool().unwrap());
        let mut v = [0.0; 2];
        r.f64s_into(&mut v).unwrap();
        assert_eq!(v[0], 1.5);
        assert!(v[1].is_nan());
        assert_eq!(r.remaining(), 0);
        let mut short = Reader::new(&buf[..buf.len() - 1]);
        short.f64().unwrap();
        short.u32().unwrap();
        short.bool().unwrap();
        assert!(short.f64s_into(&mut v).is_err());
        let mut wrong_len = [0.0; 3];
        assert!(Reader::new(&buf[13..]).f64s_into(&mut wrong_len).is_err());
    }
}
