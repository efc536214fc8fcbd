//! [`super::locate_flip`] on known flips.

use super::*;

#[test]
fn locate_flip_finds_a_single_bit_by_its_crc_syndrome() {
    let data: Vec<u8> = (0..20_000u32)
        .map(|i| (i.wrapping_mul(2_654_435_761u32) >> 13) as u8)
        .collect();
    let crc = crc32fast::hash(&data);
    let head = 0..5000u64;
    for (k, j) in [(0usize, 0u8), (17, 3), (1999, 7), (4000, 5)] {
        let mut d = data.clone();
        d[k] ^= 1 << j;
        let syndrome = crc ^ crc32fast::hash(&d);
        let got = locate_flip(&d, d.len(), syndrome, std::slice::from_ref(&head));
        assert_eq!(
            got,
            Some(Flip {
                offset: k as u64,
                bit: j
            }),
            "byte {k} bit {j}"
        );
    }
    // A bit outside the candidates is not claimed by one inside.
    let mut d = data.clone();
    d[15_000] ^= 4;
    let syndrome = crc ^ crc32fast::hash(&d);
    assert_eq!(
        locate_flip(&d, d.len(), syndrome, std::slice::from_ref(&head)),
        None
    );
}
