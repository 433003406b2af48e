//! CDR as ROS 2 writes it: XCDR1 (plain CDR), little-endian, after the 4-byte
//! encapsulation header `00 01 00 00`. A primitive is aligned to its own size (at most 8)
//! counted from the end of the header; a string is its length as `u32` (the terminating
//! NUL included), its bytes and a NUL; a sequence is its length as `u32` then its
//! elements.

use thiserror::Error;

/// The encapsulation header of little-endian plain CDR (`CDR_LE`).
pub const HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// What is wrong with a CDR buffer.
#[derive(Debug, Error, PartialEq, Eq)]
pub enum CdrError {
    /// The buffer ends before a value it should hold.
    #[error("CDR: {needed} bytes needed at offset {offset}, only {available} left")]
    Truncated {
        /// Where the value starts (from the start of the buffer).
        offset: usize,
        /// Its size.
        needed: usize,
        /// What is left.
        available: usize,
    },
    /// The encapsulation header is not little-endian plain CDR.
    #[error("CDR: header {found:02x?}, expected {HEADER:02x?} (little-endian plain CDR)")]
    Header {
        /// The first bytes found.
        found: Vec<u8>,
    },
    /// A string is not terminated by a NUL or is not UTF-8.
    #[error("CDR: the string at offset {offset} is {what}")]
    String {
        /// Where the string's length starts.
        offset: usize,
        /// What is wrong.
        what: &'static str,
    },
    /// Bytes are left after the message.
    #[error("CDR: {0} bytes left after the message")]
    Trailing(usize),
}

/// Writes a CDR message: the header, then the values in order.
#[derive(Debug, Clone)]
pub struct CdrWriter {
    buf: Vec<u8>,
}

impl Default for CdrWriter {
    fn default() -> Self {
        Self::new()
    }
}

impl CdrWriter {
    /// A buffer holding the header.
    pub fn new() -> Self {
        CdrWriter {
            buf: HEADER.to_vec(),
        }
    }

    fn align(&mut self, n: usize) {
        let pos = self.buf.len() - HEADER.len();
        let pad = (n - pos % n) % n;
        self.buf.resize(self.buf.len() + pad, 0);
    }

    /// A `float64`.
    pub fn f64(&mut self, v: f64) -> &mut Self {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }

    /// A `uint32`.
    pub fn u32(&mut self, v: u32) -> &mut Self {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }

    /// An `int32`.
    pub fn i32(&mut self, v: i32) -> &mut Self {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }

    /// A `uint64`.
    pub fn u64(&mut self, v: u64) -> &mut Self {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }

    /// A `string`.
    ///
    /// # Panics
    ///
    /// When the string is longer than `u32::MAX - 1` bytes.
    pub fn string(&mut self, s: &str) -> &mut Self {
        let len = u32::try_from(s.len() + 1).expect("a CDR string under 4 GiB");
        self.u32(len);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
        self
    }

    /// The length of a sequence (its elements follow).
    ///
    /// # Panics
    ///
    /// When the sequence has more than `u32::MAX` elements.
    pub fn len(&mut self, n: usize) -> &mut Self {
        self.u32(u32::try_from(n).expect("a CDR sequence under 2^32 elements"))
    }

    /// A `float64[]`.
    pub fn f64_seq(&mut self, v: &[f64]) -> &mut Self {
        self.len(v.len());
        if !v.is_empty() {
            self.align(8);
        }
        for x in v {
            self.buf.extend_from_slice(&x.to_le_bytes());
        }
        self
    }

    /// The message's bytes.
    pub fn finish(self) -> Vec<u8> {
        self.buf
    }
}

/// Reads a CDR message written as [`CdrWriter`] writes it.
#[derive(Debug, Clone)]
pub struct CdrReader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> CdrReader<'a> {
    /// A reader after the header, which must be little-endian plain CDR.
    pub fn new(buf: &'a [u8]) -> Result<Self, CdrError> {
        if buf.len() < 4 || buf[..2] != HEADER[..2] {
            return Err(CdrError::Header {
                found: buf[..buf.len().min(4)].to_vec(),
            });
        }
        Ok(CdrReader { buf, pos: 4 })
    }

    fn align(&mut self, n: usize) {
        let rel = self.pos - HEADER.len();
        self.pos += (n - rel % n) % n;
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], CdrError> {
        let available = self.buf.len().saturating_sub(self.pos);
        if available < n {
            return Err(CdrError::Truncated {
                offset: self.pos,
                needed: n,
                available,
            });
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], CdrError> {
        self.align(N);
        let mut a = [0; N];
        a.copy_from_slice(self.take(N)?);
        Ok(a)
    }

    /// A `float64`.
    pub fn f64(&mut self) -> Result<f64, CdrError> {
        self.array().map(f64::from_le_bytes)
    }

    /// A `uint32`.
    pub fn u32(&mut self) -> Result<u32, CdrError> {
        self.array().map(u32::from_le_bytes)
    }

    /// An `int32`.
    pub fn i32(&mut self) -> Result<i32, CdrError> {
        self.array().map(i32::from_le_bytes)
    }

    /// A `uint64`.
    pub fn u64(&mut self) -> Result<u64, CdrError> {
        self.array().map(u64::from_le_bytes)
    }

    /// A `string`.
    pub fn string(&mut self) -> Result<String, CdrError> {
        let offset = self.pos;
        let n = self.u32()? as usize;
        let bytes = self.take(n)?;
        match bytes.split_last() {
            Some((0, s)) => {
                std::str::from_utf8(s)
                    .map(str::to_string)
                    .map_err(|_| CdrError::String {
                        offset,
                        what: "not UTF-8",
                    })
            }
            _ => Err(CdrError::String {
                offset,
                what: "not terminated by a NUL",
            }),
        }
    }

    /// The length of a sequence, checked against what is left (at least `min_size`
    /// bytes per element), so that a corrupt length never makes a huge allocation.
    pub fn len(&mut self, min_size: usize) -> Result<usize, CdrError> {
        let n = self.u32()? as usize;
        let available = self.buf.len() - self.pos;
        if n.saturating_mul(min_size) > available {
            return Err(CdrError::Truncated {
                offset: self.pos,
                needed: n.saturating_mul(min_size),
                available,
            });
        }
        Ok(n)
    }

    /// A `float64[]`.
    pub fn f64_seq(&mut self) -> Result<Vec<f64>, CdrError> {
        let n = self.len(8)?;
        if n > 0 {
            self.align(8);
        }
        (0..n).map(|_| self.f64()).collect()
    }

    /// Checks that nothing is left but the padding the header's last byte announces
    /// (some writers pad a message to a multiple of 4 bytes).
    pub fn finish(self) -> Result<(), CdrError> {
        let left = self.buf.len() - self.pos.min(self.buf.len());
        if left <= usize::from(self.buf[3] & 3) {
            Ok(())
        } else {
            Err(CdrError::Trailing(left))
        }
    }
}
