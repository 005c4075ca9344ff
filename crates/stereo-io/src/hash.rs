//! SHA-256 written as lower-case hex: the one spelling of every hash fogbench records (fog
//! manifests, provenance ledgers, cache keys and folder names, the config hash a checkpoint
//! keeps, texture fingerprints).
//!
//! [`sha256_hex`] hashes bytes already in memory; [`Sha256Hex`] hashes a stream of pieces (a
//! key built field by field, several files in a row) and writes the same hex at the end.

use sha2::{Digest, Sha256};

/// The SHA-256 of `bytes`, as 64 lower-case hex digits.
pub fn sha256_hex(bytes: impl AsRef<[u8]>) -> String {
    to_hex(&Sha256::digest(bytes))
}

/// SHA-256 over pieces fed one after the other ([`Sha256Hex::update`]), written as
/// [`sha256_hex`] writes it: `Sha256Hex::new().update(a).update(b).finish()` is
/// `sha256_hex(a ++ b)`.
#[derive(Clone, Debug, Default)]
pub struct Sha256Hex(Sha256);

impl Sha256Hex {
    /// An empty hash.
    pub fn new() -> Self {
        Self::default()
    }

    /// Feeds `bytes` after everything fed so far.
    pub fn update(&mut self, bytes: impl AsRef<[u8]>) -> &mut Self {
        self.0.update(bytes);
        self
    }

    /// The SHA-256 of everything fed, as 64 lower-case hex digits.
    pub fn finish(&self) -> String {
        to_hex(&self.0.clone().finalize())
    }
}

/// Bytes as lower-case hex, two digits each.
fn to_hex(bytes: &[u8]) -> String {
    const DIGITS: &[u8; 16] = b"0123456789abcdef";
    let mut s = String::with_capacity(2 * bytes.len());
    for &b in bytes {
        s.push(char::from(DIGITS[usize::from(b >> 4)]));
        s.push(char::from(DIGITS[usize::from(b & 15)]));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_digests() {
        assert_eq!(
            sha256_hex(b""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        );
        assert_eq!(
            sha256_hex("abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn hex_is_the_per_byte_format_it_replaces() {
        let bytes: Vec<u8> = (0..=255).collect();
        let want: String = bytes.iter().map(|b| format!("{b:02x}")).collect();
        assert_eq!(to_hex(&bytes), want);
    }

    #[test]
    fn streaming_is_the_hash_of_the_concatenation() {
        let mut h = Sha256Hex::new();
        h.update(b"fog").update(vec![0u8, 1, 2]).update("bench");
        assert_eq!(h.finish(), sha256_hex(b"fog\x00\x01\x02bench"));
        // `finish` leaves the hash as it was.
        assert_eq!(h.finish(), sha256_hex(b"fog\x00\x01\x02bench"));
    }
}
