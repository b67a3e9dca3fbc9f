//! The lab's shared secret: 32 random bytes every program of one lab holds, written as 64
//! hexadecimal digits, and the keyed MAC (HMAC-SHA-256, cut to 16 bytes) made from it.

use hmac::{Hmac, Mac};
use sha2::Sha256;
use std::io::Read;
use std::path::Path;

/// Bytes of a key.
pub const KEY_LEN: usize = 32;

/// Bytes of a packet's tag: HMAC-SHA-256 cut to its first 16 bytes.
pub const TAG_LEN: usize = 16;

/// The lab's key. Its `Debug` shows no byte of it, so that a key never reaches a log.
#[derive(Clone)]
pub struct LabKey {
    bytes: [u8; KEY_LEN],
    /// HMAC keyed once: each packet clones it rather than hashing the key again.
    keyed: Hmac<Sha256>,
}

impl PartialEq for LabKey {
    fn eq(&self, other: &Self) -> bool {
        self.bytes == other.bytes
    }
}

impl std::fmt::Debug for LabKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("LabKey(hidden)")
    }
}

/// Why a key was refused.
#[derive(Debug, thiserror::Error)]
pub enum KeyError {
    /// Not 64 hexadecimal digits.
    #[error("a lab key is 64 hexadecimal digits (32 bytes, as `omnitwin robot-config` writes lab.key): {0}")]
    Format(String),
    /// The key file could not be read.
    #[error("{path}: {source}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The system's random source failed.
    #[error("no random bytes for a new key: {0}")]
    Random(String),
}

impl LabKey {
    /// The key of `bytes`.
    pub fn new(bytes: [u8; KEY_LEN]) -> Self {
        let keyed = Hmac::<Sha256>::new_from_slice(&bytes).expect("HMAC takes a key of any length");
        Self { bytes, keyed }
    }

    /// A new key from the operating system's random source.
    pub fn generate() -> Result<Self, KeyError> {
        let mut bytes = [0u8; KEY_LEN];
        getrandom::getrandom(&mut bytes).map_err(|e| KeyError::Random(e.to_string()))?;
        Ok(Self::new(bytes))
    }

    /// The key written as 64 hexadecimal digits (surrounding white space allowed).
    pub fn from_hex(text: &str) -> Result<Self, KeyError> {
        let t = text.trim();
        let digits: Option<Vec<u8>> = t.chars().map(|c| c.to_digit(16).map(|d| d as u8)).collect();
        match digits {
            Some(d) if d.len() == 2 * KEY_LEN => Ok(Self::new(std::array::from_fn(|k| (d[2 * k] << 4) | d[2 * k + 1]))),
            Some(d) => Err(KeyError::Format(format!("{} digits", d.len()))),
            None => Err(KeyError::Format("a character that is not a hexadecimal digit".into())),
        }
    }

    /// The 64 hexadecimal digits of the key (lower case).
    pub fn to_hex(&self) -> String {
        self.bytes.iter().map(|b| format!("{b:02x}")).collect()
    }

    /// The key in the file at `path` (64 hexadecimal digits; at most 1 kB is read).
    pub fn load(path: &Path) -> Result<Self, KeyError> {
        let read = |source| KeyError::Read {
            path: path.display().to_string(),
            source,
        };
        let mut text = String::new();
        std::fs::File::open(path)
            .and_then(|f| f.take(1024).read_to_string(&mut text))
            .map_err(read)?;
        Self::from_hex(&text).map_err(|e| match e {
            KeyError::Format(why) => KeyError::Format(format!("{}: {why}", path.display())),
            other => other,
        })
    }

    /// The tag of `data`: HMAC-SHA-256 under this key, its first [`TAG_LEN`] bytes.
    pub fn tag(&self, data: &[u8]) -> [u8; TAG_LEN] {
        let mut mac = self.keyed.clone();
        mac.update(data);
        let full = mac.finalize().into_bytes();
        full[..TAG_LEN].try_into().expect("SHA-256 gives 32 bytes")
    }

    /// Whether `tag` is the tag of `data`, compared in constant time.
    pub fn verify(&self, data: &[u8], tag: &[u8]) -> bool {
        let mut mac = self.keyed.clone();
        mac.update(data);
        tag.len() == TAG_LEN && mac.verify_truncated_left(tag).is_ok()
    }
}

impl serde::Serialize for LabKey {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.to_hex())
    }
}

impl<'de> serde::Deserialize<'de> for LabKey {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = String::deserialize(d)?;
        Self::from_hex(&text).map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// RFC 4231, test case 2 ("Jefe"), HMAC-SHA-256 cut to 16 bytes: the crate computes
    /// the standard's MAC, so Python's `hmac` and C's OpenSSL agree with it.
    #[test]
    fn the_tag_is_rfc_4231_hmac_sha_256_cut_to_16_bytes() {
        let mut mac = Hmac::<Sha256>::new_from_slice(b"Jefe").unwrap();
        mac.update(b"what do ya want for nothing?");
        let full = mac.finalize().into_bytes();
        let hex: String = full[..16].iter().map(|b| format!("{b:02x}")).collect();
        assert_eq!(hex, "5bdcc146bf60754e6a042426089575c7");
        // And the lab key's own tag of the same message, keyed by 32 bytes 0x00..0x1f.
        let key = LabKey::new(std::array::from_fn(|k| k as u8));
        let mut mac = Hmac::<Sha256>::new_from_slice(&key.bytes).unwrap();
        mac.update(b"what do ya want for nothing?");
        let want = mac.finalize().into_bytes();
        assert_eq!(key.tag(b"what do ya want for nothing?"), want[..16]);
        assert!(key.verify(b"what do ya want for nothing?", &want[..16]));
        assert!(!key.verify(b"what do ya want for nothing!", &want[..16]));
        assert!(!key.verify(b"what do ya want for nothing?", &want[..15]), "a short tag");
    }

    #[test]
    fn a_key_reads_back_from_its_hex_and_never_shows_in_debug() {
        let key = LabKey::generate().unwrap();
        let hex = key.to_hex();
        assert_eq!(hex.len(), 64);
        assert_eq!(LabKey::from_hex(&format!(" {hex}\n")).unwrap(), key);
        assert_eq!(LabKey::from_hex(&hex.to_uppercase()).unwrap(), key);
        assert_eq!(format!("{key:?}"), "LabKey(hidden)");
        assert_ne!(LabKey::generate().unwrap(), key, "two keys drawn alike");
    }

    #[test]
    fn a_bad_key_is_refused_with_what_a_key_is() {
        for bad in ["", "abc", &"g".repeat(64), &"0".repeat(66)] {
            let e = LabKey::from_hex(bad).unwrap_err().to_string();
            assert!(e.contains("64 hexadecimal digits"), "{e}");
        }
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("lab.key");
        std::fs::write(&path, "0".repeat(10_000)).unwrap();
        let e = LabKey::load(&path).unwrap_err().to_string();
        assert!(e.contains("lab.key") && e.contains("1024 digits"), "{e}");
        let e = LabKey::load(&dir.path().join("none.key")).unwrap_err().to_string();
        assert!(e.contains("none.key"), "{e}");
    }
}
