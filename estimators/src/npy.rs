//! NumPy `.npy` files (format 1.0): one C-ordered array per file, so `numpy.load` reads each
//! dataset column with no other dependency. Only the element types the dataset uses.

use std::path::Path;

use crate::error::{Result, format_err, io, write_atomic};

const MAGIC: &[u8; 6] = b"\x93NUMPY";

/// An element type that `.npy` files of this crate hold.
pub trait NpyElem: Copy + Default {
    /// The numpy `descr` string (`<f4`, `<u4`, `|u1`, `<i2`).
    const DESCR: &'static str;
    /// Bytes per element.
    const SIZE: usize;
    /// Appends the little-endian bytes.
    fn put(self, out: &mut Vec<u8>);
    /// Reads from exactly [`Self::SIZE`] little-endian bytes.
    fn get(b: &[u8]) -> Self;
}

macro_rules! npy_elem {
    ($t:ty, $descr:literal) => {
        impl NpyElem for $t {
            const DESCR: &'static str = $descr;
            const SIZE: usize = std::mem::size_of::<$t>();
            fn put(self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
            fn get(b: &[u8]) -> Self {
                let mut a = [0u8; std::mem::size_of::<$t>()];
                a.copy_from_slice(b);
                <$t>::from_le_bytes(a)
            }
        }
    };
}
npy_elem!(f32, "<f4");
npy_elem!(u32, "<u4");
npy_elem!(u8, "|u1");
npy_elem!(i16, "<i2");

/// The bytes of a `.npy` file holding `data` with `shape` (C order).
///
/// # Panics
/// Never: a shape whose product is not `data.len()` is a caller bug caught in debug builds.
#[must_use]
pub fn encode<T: NpyElem>(data: &[T], shape: &[usize]) -> Vec<u8> {
    debug_assert_eq!(shape.iter().product::<usize>(), data.len());
    let dims: Vec<String> = shape.iter().map(usize::to_string).collect();
    let shape_txt = match dims.len() {
        1 => format!("({},)", dims[0]),
        _ => format!("({})", dims.join(", ")),
    };
    let mut header = format!(
        "{{'descr': '{}', 'fortran_order': False, 'shape': {shape_txt}, }}",
        T::DESCR
    );
    // Total preamble (magic 6 + version 2 + length 2 + header) is padded to 64 bytes.
    let unpadded = 10 + header.len() + 1;
    header.push_str(&" ".repeat(unpadded.next_multiple_of(64) - unpadded));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + data.len() * T::SIZE);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&[1, 0]);
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for &v in data {
        v.put(&mut out);
    }
    out
}

/// Parses `.npy` bytes of element type `T`; returns the data and the shape. `path` names the
/// file in errors.
///
/// # Errors
/// A bad magic, version, header, element type, Fortran order or a data length that does not
/// match the shape.
pub fn decode<T: NpyElem>(bytes: &[u8], path: &Path) -> Result<(Vec<T>, Vec<usize>)> {
    let bad = |m: &str| format_err(path, format!("not a readable .npy file: {m}"));
    if bytes.len() < 10 || &bytes[..6] != MAGIC {
        return Err(bad("bad magic"));
    }
    if bytes[6] != 1 {
        return Err(bad("only format version 1.0 is read"));
    }
    let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let header = bytes
        .get(10..10 + hlen)
        .and_then(|h| std::str::from_utf8(h).ok())
        .ok_or_else(|| bad("truncated header"))?;
    let field = |key: &str| -> Option<&str> {
        let at = header.find(&format!("'{key}':"))? + key.len() + 3;
        Some(header[at..].trim_start())
    };
    let descr = field("descr").ok_or_else(|| bad("no descr"))?;
    if !descr.starts_with(&format!("'{}'", T::DESCR)) {
        return Err(bad(&format!("element type is not {}", T::DESCR)));
    }
    if !field("fortran_order").is_some_and(|f| f.starts_with("False")) {
        return Err(bad("Fortran order is not supported"));
    }
    let shape_txt = field("shape").ok_or_else(|| bad("no shape"))?;
    let close = shape_txt.find(')').ok_or_else(|| bad("bad shape"))?;
    let shape = shape_txt
        .get(1..close)
        .ok_or_else(|| bad("bad shape"))?
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<usize>().map_err(|_| bad("bad shape")))
        .collect::<Result<Vec<_>>>()?;
    let n = shape
        .iter()
        .try_fold(1usize, |a, &d| a.checked_mul(d))
        .ok_or_else(|| bad("shape overflows"))?;
    let body = &bytes[10 + hlen..];
    if Some(body.len()) != n.checked_mul(T::SIZE) {
        return Err(bad(&format!(
            "{} data bytes for shape {shape:?} of {}",
            body.len(),
            T::DESCR
        )));
    }
    Ok((body.chunks_exact(T::SIZE).map(T::get).collect(), shape))
}

/// Writes `data` with `shape` to `path` atomically.
///
/// # Errors
/// I/O errors naming the file.
pub fn write<T: NpyElem>(path: &Path, data: &[T], shape: &[usize]) -> Result<()> {
    write_atomic(path, &encode(data, shape))
}

/// Reads a `.npy` file of element type `T`.
///
/// # Errors
/// I/O or format errors naming the file.
pub fn read<T: NpyElem>(path: &Path) -> Result<(Vec<T>, Vec<usize>)> {
    let bytes = std::fs::read(path).map_err(io(path))?;
    decode(&bytes, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_is_numpy_format_1_0() {
        let b = encode(&[1.0f32, 2.0, 3.0, 4.0, 5.0, 6.0], &[2, 3]);
        let hlen = u16::from_le_bytes([b[8], b[9]]) as usize;
        assert_eq!((10 + hlen) % 64, 0);
        let h = std::str::from_utf8(&b[10..10 + hlen]).unwrap();
        assert!(h.starts_with("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }"));
        assert!(h.ends_with('\n'));
        assert_eq!(&b[10 + hlen..10 + hlen + 4], &1.0f32.to_le_bytes());
        let one = encode(&[7u8], &[1]);
        assert!(
            std::str::from_utf8(&one[10..])
                .unwrap()
                .contains("'shape': (1,)")
        );
    }

    #[test]
    fn round_trip_and_type_checks() {
        let p = Path::new("x.npy");
        let b = encode(&[3u32, 1, 4], &[3]);
        assert_eq!(decode::<u32>(&b, p).unwrap(), (vec![3, 1, 4], vec![3]));
        let e = decode::<f32>(&b, p).unwrap_err().to_string();
        assert!(e.contains("x.npy") && e.contains("<f4"), "{e}");
        let e = decode::<u32>(&b[..b.len() - 1], p).unwrap_err().to_string();
        assert!(e.contains("data bytes"), "{e}");
        let neg = encode(&[-3i16, 9], &[2]);
        assert_eq!(decode::<i16>(&neg, p).unwrap().0, vec![-3, 9]);
    }
}

#[cfg(test)]
mod proptests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
            let _ = decode::<f32>(&bytes, Path::new("p.npy"));
            let mut b = encode(&[1.0f32], &[1]);
            b.truncate(bytes.len().min(b.len()));
            b.extend_from_slice(&bytes);
            let _ = decode::<f32>(&b, Path::new("p.npy"));
        }

        #[test]
        fn any_matrix_round_trips(rows in 0usize..20, cols in 1usize..9, seed in any::<u32>()) {
            let data: Vec<f32> = (0..rows * cols).map(|i| (i as f32) * 0.5 - seed as f32).collect();
            let b = encode(&data, &[rows, cols]);
            let (back, shape) = decode::<f32>(&b, Path::new("p.npy")).unwrap();
            prop_assert_eq!(shape, vec![rows, cols]);
            prop_assert_eq!(back, data);
        }
    }
}
