//! Numeric arrays as base64 of their little-endian bytes: what the page decodes into typed
//! arrays (`Float64Array`, `Float32Array`, `Uint16Array`, `Uint32Array`) without parsing text.

use serde::Serialize;

const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Standard base64 (RFC 4648 §4) with padding, what `atob` reads.
pub fn base64(bytes: &[u8]) -> String {
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(ALPHABET[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// A typed array for the page: its element type and its bytes in base64.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Packed {
    /// `f64`, `f32`, `u16` or `u32`.
    pub dtype: &'static str,
    /// Number of elements.
    pub len: usize,
    /// The little-endian bytes, base64.
    pub data: String,
}

impl Packed {
    /// Doubles, exact.
    pub fn f64(values: &[f64]) -> Self {
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        Self::new("f64", values.len(), &bytes)
    }

    /// Singles (each value rounded to the nearest `f32`; NaN stays NaN, for gaps).
    pub fn f32(values: &[f64]) -> Self {
        let bytes: Vec<u8> = values.iter().flat_map(|&v| (v as f32).to_le_bytes()).collect();
        Self::new("f32", values.len(), &bytes)
    }

    /// Indices: 16-bit when every one fits, else 32-bit.
    pub fn indices(values: &[u32]) -> Self {
        if values.iter().all(|&v| v <= u32::from(u16::MAX)) {
            let bytes: Vec<u8> = values.iter().flat_map(|&v| (v as u16).to_le_bytes()).collect();
            Self::new("u16", values.len(), &bytes)
        } else {
            let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
            Self::new("u32", values.len(), &bytes)
        }
    }

    /// 16-bit unsigned values.
    pub fn u16(values: &[u16]) -> Self {
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        Self::new("u16", values.len(), &bytes)
    }

    fn new(dtype: &'static str, len: usize, bytes: &[u8]) -> Self {
        Self {
            dtype,
            len,
            data: base64(bytes),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_the_rfc_4648_test_vectors() {
        for (input, expected) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(input.as_bytes()), expected);
        }
        assert_eq!(base64(&[0xff, 0xfe, 0xfd]), "//79");
    }

    #[test]
    fn indices_take_16_bits_only_when_every_one_fits() {
        assert_eq!(Packed::indices(&[0, 65535]).dtype, "u16");
        let wide = Packed::indices(&[0, 65536]);
        assert_eq!((wide.dtype, wide.len), ("u32", 2));
        assert_eq!(wide.data, base64(&[0, 0, 0, 0, 0, 0, 1, 0]));
    }
}
