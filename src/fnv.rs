//! FNV-1a, 64 bits: the hash of the FMU's GUID (over its sources, at compile time) and of a
//! saved state's checksum (over its payload).

/// The FNV-1a offset basis.
pub const BASIS: u64 = 0xcbf2_9ce4_8422_2325;

/// FNV-1a of `bytes`, continued from `h` (`BASIS` to start).
pub const fn fnv1a(mut h: u64, bytes: &[u8]) -> u64 {
    let mut i = 0;
    while i < bytes.len() {
        h ^= bytes[i] as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
        i += 1;
    }
    h
}
