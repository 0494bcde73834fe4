//! FNV-1a 64: the one non-cryptographic hash of the crate, stable across platforms (sweep trial
//! names and draw seeds, checkpoint checksums). The seeds of random streams are `seeding`'s.

const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const PRIME: u64 = 0x0100_0000_01b3;

/// FNV-1a 64 of `bytes`, a byte at a time (the standard function).
pub(crate) fn fnv1a(bytes: &[u8]) -> u64 {
    bytes
        .iter()
        .fold(OFFSET, |h, &b| (h ^ b as u64).wrapping_mul(PRIME))
}

/// FNV-1a 64's steps over `bytes` as little-endian `u64` words (the last one zero-padded),
/// then over their length: eight times fewer steps for long inputs. Each step is a bijection
/// of the running hash, so any one changed word changes the result; with the length,
/// truncation does too.
pub(crate) fn fnv1a_words(bytes: &[u8]) -> u64 {
    let words = bytes.chunks_exact(8);
    let mut tail = [0u8; 8];
    tail[..words.remainder().len()].copy_from_slice(words.remainder());
    words
        .map(|w| u64::from_le_bytes(w.try_into().expect("8 bytes")))
        .chain([u64::from_le_bytes(tail), bytes.len() as u64])
        .fold(OFFSET, |h, w| (h ^ w).wrapping_mul(PRIME))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_matches_the_reference_vectors() {
        // From the FNV reference (Fowler, Noll, Vo): "" and "a".
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
    }

    #[test]
    fn the_word_hash_sees_every_byte_and_the_length() {
        let data: Vec<u8> = (0..37u8).collect();
        let sum = fnv1a_words(&data);
        for i in 0..data.len() {
            let mut flipped = data.clone();
            flipped[i] ^= 0x10;
            assert_ne!(fnv1a_words(&flipped), sum, "flip at byte {i}");
        }
        // Zero padding of the last word must not hide a trailing zero byte.
        let mut padded = data.clone();
        padded.push(0);
        assert_ne!(fnv1a_words(&padded), sum);
        assert_ne!(fnv1a_words(&data[..36]), sum);
    }
}
