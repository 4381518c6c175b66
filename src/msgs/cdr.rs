//! OMG CDR (XCDR1, little endian) as ROS 2 puts it on the wire: a 4-byte encapsulation header,
//! then fields aligned to their size relative to the end of that header.

use thiserror::Error;

/// The encapsulation header of little-endian plain CDR.
pub const ENCAPSULATION_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Why a CDR buffer could not be decoded.
#[derive(Debug, Error, PartialEq)]
pub enum CdrError {
    /// The buffer ended inside a field.
    #[error("CDR buffer ends at byte {at} while reading {what}")]
    Truncated { at: usize, what: &'static str },
    /// The encapsulation header is not little-endian plain CDR.
    #[error("CDR encapsulation {0:02x?} is not little-endian plain CDR (00 01 00 00)")]
    Encapsulation([u8; 2]),
    /// A string is not NUL-terminated UTF-8.
    #[error("CDR string at byte {at} is not NUL-terminated UTF-8")]
    BadString { at: usize },
    /// A sequence length longer than what is left of the buffer.
    #[error("CDR sequence at byte {at} claims {len} elements, more than the buffer holds")]
    BadLength { at: usize, len: usize },
}

/// Appends CDR-encoded values to a byte buffer.
pub struct CdrWriter {
    buf: Vec<u8>,
}

impl Default for CdrWriter {
    fn default() -> Self {
        Self::new()
    }
}

impl CdrWriter {
    /// A buffer that starts with the encapsulation header.
    pub fn new() -> Self {
        Self::with_capacity(64)
    }

    /// As [`CdrWriter::new`], reserving `capacity` bytes.
    pub fn with_capacity(capacity: usize) -> Self {
        let mut buf = Vec::with_capacity(capacity + 4);
        buf.extend_from_slice(&ENCAPSULATION_LE);
        CdrWriter { buf }
    }

    /// The encoded message.
    pub fn into_bytes(self) -> Vec<u8> {
        self.buf
    }

    fn align(&mut self, n: usize) {
        let offset = self.buf.len() - 4;
        let pad = (n - offset % n) % n;
        self.buf.resize(self.buf.len() + pad, 0);
    }

    /// Writes a primitive of `N` bytes, aligned to `N`.
    pub fn primitive<const N: usize>(&mut self, bytes: [u8; N]) {
        self.align(N);
        self.buf.extend_from_slice(&bytes);
    }

    /// Writes a sequence or string length.
    pub fn length(&mut self, n: usize) {
        self.primitive((n as u32).to_le_bytes());
    }

    /// Writes raw bytes (octets need no alignment).
    pub fn octets(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
    }

    /// Writes a string: length including the NUL, the bytes, the NUL.
    pub fn string(&mut self, s: &str) {
        self.length(s.len() + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }
}

/// Reads CDR-encoded values from a byte buffer.
pub struct CdrReader<'a> {
    buf: &'a [u8],
    at: usize,
}

impl<'a> CdrReader<'a> {
    /// Checks the encapsulation header and positions after it.
    pub fn new(buf: &'a [u8]) -> Result<Self, CdrError> {
        if buf.len() < 4 {
            return Err(CdrError::Truncated {
                at: 0,
                what: "encapsulation header",
            });
        }
        if buf[0..2] != ENCAPSULATION_LE[0..2] {
            return Err(CdrError::Encapsulation([buf[0], buf[1]]));
        }
        Ok(CdrReader { buf, at: 4 })
    }

    /// Bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.buf.len() - self.at
    }

    fn align(&mut self, n: usize) {
        let offset = self.at - 4;
        // Padding past the end is truncation, which the next read reports.
        self.at = (self.at + (n - offset % n) % n).min(self.buf.len());
    }

    /// Reads a primitive of `N` bytes, aligned to `N`.
    pub fn primitive<const N: usize>(&mut self, what: &'static str) -> Result<[u8; N], CdrError> {
        self.align(N);
        let bytes = self.octets(N, what)?;
        Ok(bytes.try_into().expect("slice of N bytes"))
    }

    /// Reads a sequence or string length, checked against the bytes left.
    pub fn length(&mut self, element_size: usize) -> Result<usize, CdrError> {
        let at = self.at;
        let len = u32::from_le_bytes(self.primitive("length")?) as usize;
        if len.saturating_mul(element_size.max(1)) > self.remaining() {
            return Err(CdrError::BadLength { at, len });
        }
        Ok(len)
    }

    /// Reads `n` raw bytes.
    pub fn octets(&mut self, n: usize, what: &'static str) -> Result<&'a [u8], CdrError> {
        if self.remaining() < n {
            return Err(CdrError::Truncated { at: self.at, what });
        }
        let bytes = &self.buf[self.at..self.at + n];
        self.at += n;
        Ok(bytes)
    }

    /// Reads a string written by [`CdrWriter::string`].
    pub fn string(&mut self) -> Result<String, CdrError> {
        let len = self.length(1)?;
        let at = self.at;
        let bytes = self.octets(len, "string")?;
        match bytes.split_last() {
            Some((0, text)) => {
                String::from_utf8(text.to_vec()).map_err(|_| CdrError::BadString { at })
            }
            // Some writers send an empty string as length 0.
            None => Ok(String::new()),
            _ => Err(CdrError::BadString { at }),
        }
    }
}
