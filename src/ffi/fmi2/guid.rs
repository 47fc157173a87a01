//! The FMU's GUID, computed at compile time from the very sources the description is generated
//! from: the variable table (variables.rs), the generator (description.rs) and the crate
//! version. Any change that can change modelDescription.xml changes the GUID, and the library
//! carries the same constant that the description prints, so fmi2Instantiate can refuse a
//! description from another build.

use crate::fnv::{fnv1a, BASIS};

const SOURCES: &[&str] = &[include_str!("variables.rs"), include_str!("description.rs"), env!("CARGO_PKG_VERSION")];

/// FNV-1a over all sources, 64 bits, from a given offset basis.
const fn hash(mut h: u64) -> u64 {
    let mut s = 0;
    while s < SOURCES.len() {
        h = fnv1a(h, SOURCES[s].as_bytes());
        // separator, so that moving text between files changes the hash
        h = fnv1a(h, &[0xff]);
        s += 1;
    }
    h
}

const HI: u64 = hash(BASIS);
const LO: u64 = hash(0x84222325_cbf29ce4);

const fn hex(n: u64) -> u8 {
    let n = (n & 0xf) as u8;
    if n < 10 {
        b'0' + n
    } else {
        b'a' + n - 10
    }
}

/// "{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}"
const fn format() -> [u8; 38] {
    let mut out = [0u8; 38];
    out[0] = b'{';
    out[37] = b'}';
    let mut digit = 0; // 0..32
    let mut pos = 1;
    while digit < 32 {
        if pos == 9 || pos == 14 || pos == 19 || pos == 24 {
            out[pos] = b'-';
            pos += 1;
            continue;
        }
        let word = if digit < 16 { HI } else { LO };
        let shift = 60 - 4 * (digit % 16);
        out[pos] = hex(word >> shift);
        pos += 1;
        digit += 1;
    }
    out
}

const BYTES: [u8; 38] = format();

/// The GUID, as printed in modelDescription.xml.
pub const GUID: &str = match core::str::from_utf8(&BYTES) {
    Ok(s) => s,
    Err(_) => panic!("GUID is ASCII"),
};

#[cfg(test)]
mod tests {
    #[test]
    fn guid_has_the_usual_shape() {
        let g = super::GUID;
        assert_eq!(g.len(), 38);
        assert!(g.starts_with('{') && g.ends_with('}'));
        assert_eq!(g.matches('-').count(), 4);
    }
}
