//! CRC-16/CCITT-FALSE (a.k.a. CRC-16/IBM-3740): width 16, poly 0x1021, init 0xFFFF,
//! refin = refout = false, xorout 0x0000, check("123456789") = 0x29B1.
//!
//! Table driven (256 × u16 = 512 bytes of flash), the table built at compile time.

const POLY: u16 = 0x1021;
const INIT: u16 = 0xFFFF;

const TABLE: [u16; 256] = build_table();

const fn build_table() -> [u16; 256] {
    let mut table = [0u16; 256];
    let mut byte = 0;
    while byte < 256 {
        let mut crc = (byte as u16) << 8;
        let mut bit = 0;
        while bit < 8 {
            crc = if crc & 0x8000 != 0 {
                (crc << 1) ^ POLY
            } else {
                crc << 1
            };
            bit += 1;
        }
        table[byte] = crc;
        byte += 1;
    }
    table
}

/// CRC-16/CCITT-FALSE of `bytes`.
pub fn crc16_ccitt_false(bytes: &[u8]) -> u16 {
    bytes.iter().fold(INIT, |crc, &byte| {
        (crc << 8) ^ TABLE[usize::from((crc >> 8) as u8 ^ byte)]
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_value_of_the_standard_string() {
        assert_eq!(crc16_ccitt_false(b"123456789"), 0x29B1);
    }

    /// The table against a plain bit-by-bit implementation of the same definition.
    #[test]
    fn table_matches_bitwise_definition() {
        fn bitwise(bytes: &[u8]) -> u16 {
            let mut crc = INIT;
            for &byte in bytes {
                crc ^= u16::from(byte) << 8;
                for _ in 0..8 {
                    crc = if crc & 0x8000 != 0 {
                        (crc << 1) ^ POLY
                    } else {
                        crc << 1
                    };
                }
            }
            crc
        }
        let data: std::vec::Vec<u8> = (0..=255u8).chain(0..=255u8).collect();
        for len in [0, 1, 2, 17, 255, 512] {
            assert_eq!(
                crc16_ccitt_false(&data[..len]),
                bitwise(&data[..len]),
                "len {len}"
            );
        }
        assert_eq!(crc16_ccitt_false(&[]), 0xFFFF);
    }
}
