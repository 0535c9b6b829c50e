//! The `.npy` and `.npz` readers must never panic; what they accept must write back and read
//! the same, bit for bit (compared as encodings, since NaN != NaN).
#![no_main]

use libfuzzer_sys::fuzz_target;
use luxel_io::npy::{parse_npy, write_npy, NpyArray};
use luxel_io::npz::{parse_npz, write_npz};

fn encode(a: &NpyArray) -> Vec<u8> {
    let mut out = Vec::new();
    write_npy(&mut out, a).unwrap();
    out
}

fuzz_target!(|data: &[u8]| {
    if let Ok(a) = parse_npy(data) {
        let bytes = encode(&a);
        let back = parse_npy(&bytes).expect("a written .npy reads back");
        assert_eq!(back.shape(), a.shape());
        assert_eq!(encode(&back), bytes);
    }
    if let Ok(arrays) = parse_npz(data) {
        let pairs: Vec<(&str, &NpyArray)> = arrays.iter().map(|(n, a)| (n.as_str(), a)).collect();
        let mut out = Vec::new();
        write_npz(&mut out, &pairs).expect("names read from an archive can be written");
        let back = parse_npz(&out).expect("a written .npz reads back");
        assert_eq!(back.len(), arrays.len());
        for ((name, a), (back_name, b)) in arrays.iter().zip(&back) {
            assert_eq!(name, back_name);
            assert_eq!(a.shape(), b.shape());
            assert_eq!(encode(a), encode(b));
        }
    }
});
