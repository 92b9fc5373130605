//! CRC-64/ECMA-182 as OpenIGTLink uses it over a message body: polynomial 0x42F0E1EBA9EA3693,
//! not reflected, initial value 0, no final XOR.

const POLY: u64 = 0x42F0_E1EB_A9EA_3693;

/// The table for one byte at a time.
const TABLE: [u64; 256] = {
    let mut t = [0u64; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = (i as u64) << 56;
        let mut k = 0;
        while k < 8 {
            c = if c & (1 << 63) != 0 {
                (c << 1) ^ POLY
            } else {
                c << 1
            };
            k += 1;
        }
        t[i] = c;
        i += 1;
    }
    t
};

/// The CRC of `data`.
pub fn crc64(data: &[u8]) -> u64 {
    data.iter().fold(0u64, |crc, &b| {
        TABLE[usize::from((crc >> 56) as u8 ^ b)] ^ (crc << 8)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ecma_182_check_value() {
        // CRC-64/ECMA-182 of "123456789" (the catalogue's check value).
        assert_eq!(crc64(b"123456789"), 0x6C40_DF5F_0B49_7347);
        assert_eq!(crc64(b""), 0);
    }
}
