//! `.npy` and `.npz` round trips on random arrays: what luxel writes it reads back bit for bit,
//! and damaged files are refused without a panic.

use luxel_io::npy::{parse_npy, write_npy, NpyArray, NpyData};
use luxel_io::npz::{parse_npz, write_npz};
use proptest::prelude::*;

/// An array of dtype number `dtype` (0 to 6) and `shape`, its elements made from `bits`
/// (all bit patterns, so NaNs with payloads, subnormals and -0.0 appear).
fn array(dtype: u8, shape: Vec<usize>, bits: &[u64]) -> NpyArray {
    let data = match dtype {
        0 => NpyData::F32(bits.iter().map(|&b| f32::from_bits(b as u32)).collect()),
        1 => NpyData::F64(bits.iter().map(|&b| f64::from_bits(b)).collect()),
        2 => NpyData::I64(bits.iter().map(|&b| b as i64).collect()),
        3 => NpyData::I32(bits.iter().map(|&b| b as i32).collect()),
        4 => NpyData::U32(bits.iter().map(|&b| b as u32).collect()),
        5 => NpyData::U8(bits.iter().map(|&b| b as u8).collect()),
        _ => NpyData::Bool(bits.iter().map(|&b| b & 1 == 1).collect()),
    };
    NpyArray::new(shape, data).unwrap()
}

fn arrays() -> impl Strategy<Value = NpyArray> {
    (0u8..7, prop::collection::vec(0usize..5, 0..5)).prop_flat_map(|(dtype, shape)| {
        let n: usize = shape.iter().product();
        prop::collection::vec(any::<u64>(), n)
            .prop_map(move |bits| array(dtype, shape.clone(), &bits))
    })
}

fn encode(a: &NpyArray) -> Vec<u8> {
    let mut out = Vec::new();
    write_npy(&mut out, a).unwrap();
    out
}

/// Equal shapes, types and element bits (NaN != NaN, so `==` would not do).
fn same(a: &NpyArray, b: &NpyArray) -> bool {
    a.shape() == b.shape()
        && match (a.data(), b.data()) {
            (NpyData::F32(x), NpyData::F32(y)) => x
                .iter()
                .map(|v| v.to_bits())
                .eq(y.iter().map(|v| v.to_bits())),
            (NpyData::F64(x), NpyData::F64(y)) => x
                .iter()
                .map(|v| v.to_bits())
                .eq(y.iter().map(|v| v.to_bits())),
            (x, y) => x == y,
        }
}

proptest! {
    #[test]
    fn npy_round_trip(a in arrays()) {
        let bytes = encode(&a);
        // The data starts on a 64-byte boundary.
        prop_assert_eq!((bytes.len() - a.len() * a.dtype().size()) % 64, 0);
        let back = parse_npy(&bytes).unwrap();
        prop_assert!(same(&a, &back));
    }

    #[test]
    fn npz_round_trip(
        list in prop::collection::vec((arrays(), "[a-z0-9_/. é]{0,8}"), 0..5)
    ) {
        // Distinct names: the writer refuses repeats.
        let mut seen = std::collections::HashSet::new();
        let list: Vec<(String, NpyArray)> =
            list.into_iter().filter(|(_, name)| seen.insert(name.clone())).map(|(a, n)| (n, a)).collect();
        let pairs: Vec<(&str, &NpyArray)> = list.iter().map(|(n, a)| (n.as_str(), a)).collect();
        let mut bytes = Vec::new();
        write_npz(&mut bytes, &pairs).unwrap();
        let back = parse_npz(&bytes).unwrap();
        prop_assert_eq!(back.len(), list.len());
        for ((name, a), (back_name, b)) in list.iter().zip(&back) {
            prop_assert_eq!(name, back_name);
            prop_assert!(same(a, b));
        }
    }

    /// A valid file with some bytes changed, or cut short, is read or refused, never a
    /// panic; what is read writes back and reads the same.
    #[test]
    fn damaged_files_never_panic(
        a in arrays(),
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..4),
        cut in any::<prop::sample::Index>(),
        zipped in any::<bool>(),
    ) {
        let mut bytes = if zipped {
            let mut out = Vec::new();
            write_npz(&mut out, &[("a", &a)]).unwrap();
            out
        } else {
            encode(&a)
        };
        for (at, byte) in edits {
            let i = at.index(bytes.len());
            bytes[i] = byte;
        }
        for input in [&bytes[..], &bytes[..cut.index(bytes.len() + 1)]] {
            if let Ok(read) = parse_npy(input) {
                prop_assert!(same(&read, &parse_npy(&encode(&read)).unwrap()));
            }
            if let Ok(read) = parse_npz(input) {
                let pairs: Vec<(&str, &NpyArray)> = read.iter().map(|(n, a)| (n.as_str(), a)).collect();
                let mut out = Vec::new();
                write_npz(&mut out, &pairs).unwrap();
                let again = parse_npz(&out).unwrap();
                prop_assert_eq!(again.len(), read.len());
                for ((n, x), (m, y)) in read.iter().zip(&again) {
                    prop_assert_eq!(n, m);
                    prop_assert!(same(x, y));
                }
            }
        }
    }
}
