//! NumPy `.npy` arrays: [`parse_npy`] and [`write_npy`] in memory, [`read_npy_file`] and
//! [`write_npy_file`] by path. The `.npz` container (a ZIP archive of `.npy` members) is in
//! [`crate::npz`].
//!
//! # The format
//! A `.npy` file is the magic string `\x93NUMPY`, a version (`1.0`, `2.0` or `3.0`), the
//! header's length (a little-endian `u16` in version 1.0, `u32` in 2.0 and 3.0), the header,
//! and then the raw element bytes. The header is a Python dict literal such as
//! `{'descr': '<f4', 'fortran_order': False, 'shape': (1000, 6), }`, padded with spaces and
//! ended by `\n`.
//!
//! # Reading
//! [`parse_npy`] parses the header with its own small tokenizer (any spacing, keys in any
//! order, single or double quotes, trailing commas, Python 2's `3L` integers); exactly the keys
//! `descr`, `fortran_order` and `shape` must be present. The element types are those of
//! [`NpyDtype`]: `f4 f8 i8 i4 u4 u1 b1`, little-endian (`<`), big-endian (`>`, byte-swapped on
//! reading), native (`=` or no prefix) or byte-order-free (`|`, for one-byte types). Object
//! arrays, strings, structured dtypes and other widths are refused with an error naming the
//! dtype. A Fortran-order (`fortran_order: True`) array is transposed into C order, so an
//! [`NpyArray`] is always C order (row-major: the last index varies fastest).
//!
//! The data must be exactly what the header promises: fewer bytes are an error naming both
//! counts, and so are extra bytes after the array (numpy never writes them, so they mean a
//! damaged or misread file). Nothing is allocated from the header's shape before the shape has
//! been checked against the bytes present, so a hostile header cannot make the reader allocate
//! more than the input's size. Bool bytes must be 0 or 1. Values are taken as they are:
//! unlike the mesh readers, NaN and infinities are kept (numpy arrays use them, for example
//! `inf` for a ray that hits nothing); callers that need finite values check them.
//!
//! # Writing
//! [`write_npy`] writes what numpy's `save` writes, byte for byte: version 1.0, little-endian,
//! C order, the header padded so that the data starts at a multiple of 64 bytes (with numpy's
//! spare room after the header for growing the first axis).
//!
//! ```
//! use luxel_io::npy::{parse_npy, write_npy, NpyArray, NpyData};
//!
//! let a = NpyArray::new(vec![2, 3], NpyData::F32(vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0]))?;
//! let mut bytes = Vec::new();
//! write_npy(&mut bytes, &a)?;
//! assert!(bytes.starts_with(b"\x93NUMPY\x01\x00"));
//! assert_eq!(parse_npy(&bytes)?, a);
//!
//! // A header that promises more than the file holds.
//! let mut short = bytes.clone();
//! short.truncate(bytes.len() - 4);
//! assert_eq!(
//!     parse_npy(&short).unwrap_err().to_string(),
//!     "header says shape (2, 3) of <f4: 24 bytes, but the file holds 20 bytes of data"
//! );
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::atomic::{write_atomic, WriteError};
use crate::error::Location;
use crate::mesh_file::{read_input, InputError};
use crate::npz::NpzError;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// The longest header [`parse_npy`] reads, in bytes (1 MiB). numpy's own headers are a few
/// hundred bytes; the limit keeps a hostile length field from making the tokenizer work
/// through a huge file.
pub const MAX_HEADER_LEN: usize = 1 << 20;

/// The most dimensions an array may have, as in numpy 2 (`NPY_MAXDIMS`). It also bounds the
/// header [`write_npy`] writes, which must fit version 1.0's 16-bit length.
pub const MAX_DIMS: usize = 64;

/// The first six bytes of every `.npy` file.
const MAGIC: &[u8; 6] = b"\x93NUMPY";

/// The largest array in bytes, as numpy (`isize::MAX`): sizes and offsets stay in range for
/// every caller that multiplies dimensions.
const MAX_ARRAY_BYTES: u64 = isize::MAX as u64;

/// How deeply values may nest in a header (`[[(...)]]`): enough for any structured dtype
/// numpy writes, and a bound on the parser's recursion.
const MAX_NESTING: usize = 32;

/// The element type of an array.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum NpyDtype {
    /// 32-bit float (`f4`, numpy's `float32`).
    F32,
    /// 64-bit float (`f8`, `float64`).
    F64,
    /// 64-bit signed integer (`i8`, `int64`).
    I64,
    /// 32-bit signed integer (`i4`, `int32`).
    I32,
    /// 32-bit unsigned integer (`u4`, `uint32`).
    U32,
    /// 8-bit unsigned integer (`u1`, `uint8`).
    U8,
    /// Boolean, one byte holding 0 or 1 (`b1`, `bool`).
    Bool,
}

impl NpyDtype {
    /// The `descr` that [`write_npy`] writes: `<f4`, `<f8`, `<i8`, `<i4`, `<u4`, `|u1` or
    /// `|b1` (what numpy writes on a little-endian machine).
    #[must_use]
    pub fn descr(self) -> &'static str {
        match self {
            Self::F32 => "<f4",
            Self::F64 => "<f8",
            Self::I64 => "<i8",
            Self::I32 => "<i4",
            Self::U32 => "<u4",
            Self::U8 => "|u1",
            Self::Bool => "|b1",
        }
    }

    /// The size of one element in bytes.
    #[must_use]
    pub fn size(self) -> usize {
        match self {
            Self::F64 | Self::I64 => 8,
            Self::F32 | Self::I32 | Self::U32 => 4,
            Self::U8 | Self::Bool => 1,
        }
    }

    /// numpy's name for the type: `float32`, `float64`, `int64`, `int32`, `uint32`, `uint8`
    /// or `bool`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::F32 => "float32",
            Self::F64 => "float64",
            Self::I64 => "int64",
            Self::I32 => "int32",
            Self::U32 => "uint32",
            Self::U8 => "uint8",
            Self::Bool => "bool",
        }
    }
}

/// The elements of an array, in C order, as one vector of their type.
///
/// `PartialEq` compares values, so an array holding NaN is not equal to itself; compare
/// `to_bits()` (or the bytes [`write_npy`] writes) to test for identical contents.
#[derive(Clone, Debug, PartialEq)]
pub enum NpyData {
    /// `float32` elements.
    F32(Vec<f32>),
    /// `float64` elements.
    F64(Vec<f64>),
    /// `int64` elements.
    I64(Vec<i64>),
    /// `int32` elements.
    I32(Vec<i32>),
    /// `uint32` elements.
    U32(Vec<u32>),
    /// `uint8` elements.
    U8(Vec<u8>),
    /// `bool` elements.
    Bool(Vec<bool>),
}

impl NpyData {
    /// The element type.
    #[must_use]
    pub fn dtype(&self) -> NpyDtype {
        match self {
            Self::F32(_) => NpyDtype::F32,
            Self::F64(_) => NpyDtype::F64,
            Self::I64(_) => NpyDtype::I64,
            Self::I32(_) => NpyDtype::I32,
            Self::U32(_) => NpyDtype::U32,
            Self::U8(_) => NpyDtype::U8,
            Self::Bool(_) => NpyDtype::Bool,
        }
    }

    /// The number of elements.
    #[must_use]
    pub fn len(&self) -> usize {
        match self {
            Self::F32(v) => v.len(),
            Self::F64(v) => v.len(),
            Self::I64(v) => v.len(),
            Self::I32(v) => v.len(),
            Self::U32(v) => v.len(),
            Self::U8(v) => v.len(),
            Self::Bool(v) => v.len(),
        }
    }

    /// Whether there are no elements.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

macro_rules! data_from_vec {
    ($($t:ty => $variant:ident),* $(,)?) => {$(
        impl From<Vec<$t>> for NpyData {
            fn from(v: Vec<$t>) -> Self {
                Self::$variant(v)
            }
        }
    )*};
}

data_from_vec!(f32 => F32, f64 => F64, i64 => I64, i32 => I32, u32 => U32, u8 => U8, bool => Bool);

/// An n-dimensional array in C order: element `(i0, i1, ..., ik)` of shape `(d0, d1, ..., dk)`
/// is `data[((i0 * d1 + i1) * d2 + i2) ... * dk + ik]`. A shape `()` is a scalar (one
/// element); a shape with a 0 holds no elements.
///
/// The fields are private and [`NpyArray::new`] checks them, so an array that exists has
/// exactly as many elements as its shape says, at most [`MAX_DIMS`] dimensions, and a size in
/// bytes below `isize::MAX` (also counting only its non-zero dimensions, as numpy).
#[derive(Clone, Debug, PartialEq)]
pub struct NpyArray {
    shape: Vec<usize>,
    data: NpyData,
}

impl NpyArray {
    /// An array of `shape` holding `data` (in C order).
    ///
    /// # Errors
    /// [`NpyError::ShapeMismatch`] when `data` does not have the product of `shape` elements,
    /// [`NpyError::TooManyDims`] beyond [`MAX_DIMS`] dimensions, and [`NpyError::TooLarge`]
    /// when the shape's non-zero dimensions multiply past `isize::MAX` bytes.
    pub fn new(shape: Vec<usize>, data: NpyData) -> Result<Self, NpyError> {
        let dtype = data.dtype();
        let count = element_count(&shape, dtype, dtype.descr())?;
        if count != data.len() {
            return Err(NpyError::ShapeMismatch {
                shape,
                expected: count,
                found: data.len(),
            });
        }
        Ok(Self { shape, data })
    }

    /// The dimensions, outermost first (`[]` for a scalar).
    #[must_use]
    pub fn shape(&self) -> &[usize] {
        &self.shape
    }

    /// The elements, in C order.
    #[must_use]
    pub fn data(&self) -> &NpyData {
        &self.data
    }

    /// The elements, without the shape.
    #[must_use]
    pub fn into_data(self) -> NpyData {
        self.data
    }

    /// The shape and the elements.
    #[must_use]
    pub fn into_parts(self) -> (Vec<usize>, NpyData) {
        (self.shape, self.data)
    }

    /// The number of elements: the product of the shape (1 for a scalar).
    #[must_use]
    pub fn len(&self) -> usize {
        self.data.len()
    }

    /// Whether the array holds no elements (some dimension is 0).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// The element type.
    #[must_use]
    pub fn dtype(&self) -> NpyDtype {
        self.data.dtype()
    }

    /// The elements if they are `float32`.
    #[must_use]
    pub fn as_f32(&self) -> Option<&[f32]> {
        match &self.data {
            NpyData::F32(v) => Some(v),
            _ => None,
        }
    }

    /// The elements if they are `float64`.
    #[must_use]
    pub fn as_f64(&self) -> Option<&[f64]> {
        match &self.data {
            NpyData::F64(v) => Some(v),
            _ => None,
        }
    }

    /// The elements if they are `int64`.
    #[must_use]
    pub fn as_i64(&self) -> Option<&[i64]> {
        match &self.data {
            NpyData::I64(v) => Some(v),
            _ => None,
        }
    }

    /// The elements if they are `int32`.
    #[must_use]
    pub fn as_i32(&self) -> Option<&[i32]> {
        match &self.data {
            NpyData::I32(v) => Some(v),
            _ => None,
        }
    }

    /// The elements if they are `uint32`.
    #[must_use]
    pub fn as_u32(&self) -> Option<&[u32]> {
        match &self.data {
            NpyData::U32(v) => Some(v),
            _ => None,
        }
    }

    /// The elements if they are `uint8`.
    #[must_use]
    pub fn as_u8(&self) -> Option<&[u8]> {
        match &self.data {
            NpyData::U8(v) => Some(v),
            _ => None,
        }
    }

    /// The elements if they are `bool`.
    #[must_use]
    pub fn as_bool(&self) -> Option<&[bool]> {
        match &self.data {
            NpyData::Bool(v) => Some(v),
            _ => None,
        }
    }

    /// Every element as `f64`, whatever the type: exact for all types but `int64` values
    /// beyond ±2^53, which round to the nearest `f64`; `false` and `true` are 0 and 1. For
    /// callers that take numbers of any type, as numpy's `astype(float)`.
    #[must_use]
    pub fn to_f64_vec(&self) -> Vec<f64> {
        match &self.data {
            NpyData::F32(v) => v.iter().map(|&x| f64::from(x)).collect(),
            NpyData::F64(v) => v.clone(),
            NpyData::I64(v) => v.iter().map(|&x| x as f64).collect(),
            NpyData::I32(v) => v.iter().map(|&x| f64::from(x)).collect(),
            NpyData::U32(v) => v.iter().map(|&x| f64::from(x)).collect(),
            NpyData::U8(v) => v.iter().map(|&x| f64::from(x)).collect(),
            NpyData::Bool(v) => v.iter().map(|&x| f64::from(u8::from(x))).collect(),
        }
    }

    /// Every element as `f32`, rounded to the nearest `f32` where it has no exact one
    /// (`float64` beyond `f32`'s range becomes ±infinity; integers beyond ±2^24 round);
    /// `false` and `true` are 0 and 1. For geometry, which luxel stores in `f32`.
    #[must_use]
    pub fn to_f32_lossy(&self) -> Vec<f32> {
        match &self.data {
            NpyData::F32(v) => v.clone(),
            NpyData::F64(v) => v.iter().map(|&x| x as f32).collect(),
            NpyData::I64(v) => v.iter().map(|&x| x as f32).collect(),
            NpyData::I32(v) => v.iter().map(|&x| x as f32).collect(),
            NpyData::U32(v) => v.iter().map(|&x| x as f32).collect(),
            NpyData::U8(v) => v.iter().map(|&x| f32::from(x)).collect(),
            NpyData::Bool(v) => v.iter().map(|&x| f32::from(u8::from(x))).collect(),
        }
    }
}

/// Why bytes are not a `.npy` array luxel reads, or why an [`NpyArray`] could not be made.
/// Messages give the values involved; header syntax errors start with the byte offset in the
/// file (`byte 23: ...`).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum NpyError {
    /// The input does not start with the `.npy` magic string.
    #[error("not a .npy file: expected the magic string \\x93NUMPY at the start, found {found}")]
    NotNpy {
        /// The first bytes, escaped (`"PK\x03\x04..."`), or `an empty file`.
        found: String,
    },
    /// The input ends inside the preamble (magic, version and header length).
    #[error("the file ends after {len} bytes, inside the .npy preamble of {needed} bytes")]
    Truncated {
        /// The input's length.
        len: usize,
        /// The preamble's length for the version: 10 bytes (1.0) or 12 (2.0, 3.0).
        needed: usize,
    },
    /// A version other than 1.0, 2.0 and 3.0.
    #[error(
        "unsupported .npy format version {major}.{minor}: luxel reads versions 1.0, 2.0 and 3.0"
    )]
    UnsupportedVersion {
        /// The major version byte.
        major: u8,
        /// The minor version byte.
        minor: u8,
    },
    /// The header length field is beyond [`MAX_HEADER_LEN`].
    #[error(
        "the header length field says {len} bytes, more than the limit of {MAX_HEADER_LEN} bytes"
    )]
    HeaderTooLong {
        /// The header length the file states.
        len: u64,
    },
    /// The header length field promises more bytes than follow it.
    #[error("the header length field says {len} bytes, but only {available} bytes follow it")]
    HeaderBeyondFile {
        /// The header length the file states.
        len: u64,
        /// The bytes after the preamble.
        available: usize,
    },
    /// The header is not the dict literal luxel reads.
    #[error("{location}: {message}")]
    Header {
        /// The byte offset of the problem in the file.
        location: Location,
        /// What was expected and what was found.
        message: String,
    },
    /// The header names an element type luxel does not read.
    #[error(
        "dtype {descr} is not supported: luxel reads float32, float64, int64, int32, uint32, \
         uint8 and bool arrays ('<f4', '<f8', '<i8', '<i4', '<u4', '|u1', '|b1', or '>' for \
         big-endian)"
    )]
    UnsupportedDtype {
        /// The `descr` value as written (a quoted string, or the text of a structured
        /// dtype's list, shortened if long).
        descr: String,
    },
    /// The shape has more than [`MAX_DIMS`] dimensions.
    #[error("shape has {ndim} dimensions; at most {MAX_DIMS} are allowed")]
    TooManyDims {
        /// The number of dimensions.
        ndim: usize,
    },
    /// The shape's size in bytes is beyond `isize::MAX` (counting only non-zero dimensions).
    #[error(
        "shape {} of {descr} would take more than 2^63 - 1 bytes",
        fmt_shape(shape)
    )]
    TooLarge {
        /// The shape.
        shape: Vec<usize>,
        /// The element type's `descr`, as written.
        descr: String,
    },
    /// The data is not exactly as long as the header's shape and dtype require.
    #[error(
        "header says shape {} of {descr}: {expected} bytes, but the file holds {found} bytes \
         of data",
        fmt_shape(shape)
    )]
    DataLength {
        /// The shape.
        shape: Vec<usize>,
        /// The element type's `descr`, as written.
        descr: String,
        /// The bytes the shape and dtype require.
        expected: u64,
        /// The bytes after the header.
        found: u64,
    },
    /// A bool element is a byte other than 0 and 1.
    #[error("{location}: bool element {index} is the byte {byte:#04x}; a bool must be 0 or 1")]
    InvalidBool {
        /// The byte's offset in the file.
        location: Location,
        /// The element's index in file order.
        index: usize,
        /// The byte found.
        byte: u8,
    },
    /// [`NpyArray::new`] was given a number of elements that differs from the shape's.
    #[error(
        "shape {} holds {expected} elements, but the data has {found}",
        fmt_shape(shape)
    )]
    ShapeMismatch {
        /// The shape.
        shape: Vec<usize>,
        /// The product of the shape.
        expected: usize,
        /// The number of elements given.
        found: usize,
    },
}

/// Why a `.npy` or `.npz` file could not be read. `Display` starts with the path.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NpyReadError {
    /// The file could not be opened or read.
    #[error("{}: {}", path.display(), crate::describe_io_error(source))]
    Io {
        /// The path.
        path: PathBuf,
        /// What the system said.
        source: io::Error,
    },
    /// The path names a folder.
    #[error("{}: is a folder, expected an array file", path.display())]
    IsDirectory {
        /// The path.
        path: PathBuf,
    },
    /// The path names a device or a socket, which is no array file (and may never end).
    #[error("{}: is {what}, expected an array file", path.display())]
    NotAFile {
        /// The path.
        path: PathBuf,
        /// "a character device", "a block device" or "a socket".
        what: &'static str,
    },
    /// The `.npy` file is malformed.
    #[error("{}: {source}", path.display())]
    Npy {
        /// The path.
        path: PathBuf,
        /// The parse error.
        source: NpyError,
    },
    /// The `.npz` file is malformed.
    #[error("{}: {source}", path.display())]
    Npz {
        /// The path.
        path: PathBuf,
        /// The parse error.
        source: NpzError,
    },
}

impl NpyReadError {
    /// The error for a file that could not be read at all.
    pub(crate) fn from_input(path: &Path, e: InputError) -> Self {
        let path = path.to_path_buf();
        match e {
            InputError::Io(source) => Self::Io { path, source },
            InputError::IsDirectory => Self::IsDirectory { path },
            InputError::NotAFile(what) => Self::NotAFile { path, what },
        }
    }
}

/// A shape as Python writes a tuple: `()`, `(3,)`, `(2, 3)`.
fn fmt_shape(shape: &[usize]) -> String {
    match shape {
        [] => "()".into(),
        [n] => format!("({n},)"),
        _ => {
            let dims: Vec<String> = shape.iter().map(ToString::to_string).collect();
            format!("({})", dims.join(", "))
        }
    }
}

/// The number of elements of `shape`, after checking it against [`MAX_DIMS`] and, as numpy
/// does, that the non-zero dimensions times the element size stay within `isize::MAX` bytes
/// (so a shape such as `(0, 2^62, 2^62)` is refused although it holds nothing).
fn element_count(shape: &[usize], dtype: NpyDtype, descr: &str) -> Result<usize, NpyError> {
    if shape.len() > MAX_DIMS {
        return Err(NpyError::TooManyDims { ndim: shape.len() });
    }
    let too_large = || NpyError::TooLarge {
        shape: shape.to_vec(),
        descr: descr.to_string(),
    };
    let mut bytes = dtype.size() as u64;
    let mut empty = false;
    for &d in shape {
        if d == 0 {
            empty = true;
            continue;
        }
        bytes = bytes
            .checked_mul(d as u64)
            .filter(|&b| b <= MAX_ARRAY_BYTES)
            .ok_or_else(too_large)?;
    }
    if empty {
        return Ok(0);
    }
    // Within isize::MAX bytes, so the element count fits usize.
    usize::try_from(bytes / dtype.size() as u64).map_err(|_| too_large())
}

// ---------------------------------------------------------------------------------------------
// Reading
// ---------------------------------------------------------------------------------------------

/// The byte order of the elements in the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ByteOrder {
    Little,
    Big,
}

impl ByteOrder {
    /// The machine's own order, for `=` and prefix-less dtypes.
    const NATIVE: Self = if cfg!(target_endian = "big") {
        Self::Big
    } else {
        Self::Little
    };
}

/// What the header says.
#[derive(Debug)]
struct Header {
    dtype: NpyDtype,
    order: ByteOrder,
    /// The `descr` as written, for messages (`<f4`, `>i8`).
    descr: String,
    fortran_order: bool,
    shape: Vec<usize>,
}

/// Parses a `.npy` file: magic, version 1.0, 2.0 or 3.0, the header, and data exactly as
/// long as the header says, in any supported dtype and byte order, C or Fortran order (see
/// the [module documentation](self)).
///
/// # Errors
/// [`NpyError`]: a wrong magic or version, a header that is too long, runs past the file or
/// is not the expected dict, an unsupported dtype, a shape with a negative, huge or
/// overflowing size, data shorter or longer than the shape needs, or a bool byte other than
/// 0 and 1.
pub fn parse_npy(bytes: &[u8]) -> Result<NpyArray, NpyError> {
    let (header, data_start) = read_header(bytes)?;
    let data = bytes.get(data_start..).unwrap_or_default();
    let count = element_count(&header.shape, header.dtype, &header.descr)?;
    // Within isize::MAX bytes by element_count.
    let expected = count as u64 * header.dtype.size() as u64;
    if data.len() as u64 != expected {
        return Err(NpyError::DataLength {
            shape: header.shape,
            descr: header.descr,
            expected,
            found: data.len() as u64,
        });
    }
    let big = header.order == ByteOrder::Big;
    let (shape, fortran) = (&header.shape, header.fortran_order);
    let data = match header.dtype {
        NpyDtype::F32 => NpyData::F32(arrange(
            decode(data, big, f32::from_le_bytes, f32::from_be_bytes),
            shape,
            fortran,
        )),
        NpyDtype::F64 => NpyData::F64(arrange(
            decode(data, big, f64::from_le_bytes, f64::from_be_bytes),
            shape,
            fortran,
        )),
        NpyDtype::I64 => NpyData::I64(arrange(
            decode(data, big, i64::from_le_bytes, i64::from_be_bytes),
            shape,
            fortran,
        )),
        NpyDtype::I32 => NpyData::I32(arrange(
            decode(data, big, i32::from_le_bytes, i32::from_be_bytes),
            shape,
            fortran,
        )),
        NpyDtype::U32 => NpyData::U32(arrange(
            decode(data, big, u32::from_le_bytes, u32::from_be_bytes),
            shape,
            fortran,
        )),
        NpyDtype::U8 => NpyData::U8(arrange(data.to_vec(), shape, fortran)),
        NpyDtype::Bool => NpyData::Bool(arrange(decode_bools(data, data_start)?, shape, fortran)),
    };
    NpyArray::new(header.shape, data)
}

/// Reads the preamble and the header; returns the header and the offset of the data.
fn read_header(bytes: &[u8]) -> Result<(Header, usize), NpyError> {
    if !bytes.starts_with(MAGIC) {
        // A prefix of the magic is a truncated file; anything else is another format.
        if !bytes.is_empty() && MAGIC.starts_with(bytes) {
            return Err(NpyError::Truncated {
                len: bytes.len(),
                needed: 10,
            });
        }
        return Err(NpyError::NotNpy {
            found: describe_start(bytes),
        });
    }
    let (Some(&major), Some(&minor)) = (bytes.get(6), bytes.get(7)) else {
        return Err(NpyError::Truncated {
            len: bytes.len(),
            needed: 10,
        });
    };
    let preamble = match (major, minor) {
        (1, 0) => 10,
        (2 | 3, 0) => 12,
        _ => return Err(NpyError::UnsupportedVersion { major, minor }),
    };
    let Some(len_bytes) = bytes.get(8..preamble) else {
        return Err(NpyError::Truncated {
            len: bytes.len(),
            needed: preamble,
        });
    };
    let header_len = len_bytes
        .iter()
        .rev()
        .fold(0u64, |acc, &b| (acc << 8) | u64::from(b));
    if header_len > MAX_HEADER_LEN as u64 {
        return Err(NpyError::HeaderTooLong { len: header_len });
    }
    // At most MAX_HEADER_LEN, so it fits usize.
    let header_len = header_len as usize;
    let available = bytes.len() - preamble;
    if header_len > available {
        return Err(NpyError::HeaderBeyondFile {
            len: header_len as u64,
            available,
        });
    }
    let text = &bytes[preamble..preamble + header_len];
    let header = parse_header(text, preamble)?;
    Ok((header, preamble + header_len))
}

/// The start of a file that is not `.npy`, escaped for a message.
fn describe_start(bytes: &[u8]) -> String {
    if bytes.is_empty() {
        return "an empty file".into();
    }
    let shown: String = bytes
        .iter()
        .take(8)
        .flat_map(|&b| std::ascii::escape_default(b))
        .map(char::from)
        .collect();
    let more = if bytes.len() > 8 { "..." } else { "" };
    format!("\"{shown}{more}\"")
}

/// Decodes fixed-size elements in the file's byte order. `data`'s length is a multiple of
/// `N` (checked against the shape before).
fn decode<T, const N: usize>(
    data: &[u8],
    big: bool,
    from_le: fn([u8; N]) -> T,
    from_be: fn([u8; N]) -> T,
) -> Vec<T> {
    let from = if big { from_be } else { from_le };
    data.chunks_exact(N)
        .map(|c| {
            let mut a = [0; N];
            a.copy_from_slice(c);
            from(a)
        })
        .collect()
}

/// Decodes bool bytes, refusing any byte but 0 and 1: numpy writes only those, and reading
/// another as `true` would make the file read back differently after writing.
fn decode_bools(data: &[u8], data_start: usize) -> Result<Vec<bool>, NpyError> {
    if let Some(index) = data.iter().position(|&b| b > 1) {
        return Err(NpyError::InvalidBool {
            location: Location::Byte((data_start + index) as u64),
            index,
            byte: data[index],
        });
    }
    Ok(data.iter().map(|&b| b == 1).collect())
}

/// Puts elements read in file order into C order: Fortran-order data is transposed.
fn arrange<T: Copy>(values: Vec<T>, shape: &[usize], fortran_order: bool) -> Vec<T> {
    if !fortran_order || shape.len() < 2 || values.is_empty() {
        // One dimension (or none, or no elements) reads the same in both orders.
        return values;
    }
    fortran_to_c(&values, shape)
}

/// The elements of a Fortran-order array (first index fastest) in C order (last index
/// fastest). Walks the C-order index like an odometer, keeping the element's Fortran offset
/// up to date, so each element costs O(1) amortised. `values.len()` is the product of
/// `shape`, which has no zero dimension.
fn fortran_to_c<T: Copy>(values: &[T], shape: &[usize]) -> Vec<T> {
    // Fortran strides: the first dimension is contiguous.
    let mut strides = Vec::with_capacity(shape.len());
    let mut stride = 1usize;
    for &d in shape {
        strides.push(stride);
        stride *= d;
    }
    let mut index = vec![0usize; shape.len()];
    let mut offset = 0usize;
    let mut out = Vec::with_capacity(values.len());
    for _ in 0..values.len() {
        out.push(values[offset]);
        for k in (0..shape.len()).rev() {
            index[k] += 1;
            offset += strides[k];
            if index[k] < shape[k] {
                break;
            }
            // This digit wraps: back to its start, and carry into the next one out.
            offset -= strides[k] * shape[k];
            index[k] = 0;
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------
// The header: a Python dict literal
// ---------------------------------------------------------------------------------------------

/// A Python literal in the header, with its place in the header text.
#[derive(Debug)]
struct Lit {
    kind: LitKind,
    /// Offset of the first byte in the header text.
    start: usize,
    /// Offset just past the last byte.
    end: usize,
}

#[derive(Debug)]
enum LitKind {
    /// A quoted string; its contents are the text between the quotes, escapes not decoded.
    Str,
    /// An integer: its sign and magnitude, `None` beyond `u64::MAX`.
    Int {
        negative: bool,
        magnitude: Option<u64>,
    },
    /// `True` or `False`.
    Bool(bool),
    /// `None`.
    None,
    /// `(a, b)`, `(a,)` or `()`.
    Tuple(Vec<Lit>),
    /// `[a, b]` (only structured dtypes have lists, and those are refused by their text).
    List,
    /// `{k: v, ...}`.
    Dict(Vec<(Lit, Lit)>),
}

/// A recursive-descent parser of the Python literals a header holds.
struct HeaderParser<'a> {
    text: &'a [u8],
    pos: usize,
    /// The file offset of `text[0]`, for error locations.
    base: usize,
}

impl HeaderParser<'_> {
    fn error(&self, at: usize, message: String) -> NpyError {
        NpyError::Header {
            location: Location::Byte((self.base + at) as u64),
            message,
        }
    }

    fn peek(&self) -> Option<u8> {
        self.text.get(self.pos).copied()
    }

    /// Skips Python whitespace.
    fn skip_space(&mut self) {
        while let Some(b' ' | b'\t' | b'\n' | b'\r' | b'\x0c') = self.peek() {
            self.pos += 1;
        }
    }

    /// What is at `pos`, for a message: `end of header`, `'x'` or `byte 0x93`.
    fn found(&self) -> String {
        match self.peek() {
            None => "the end of the header".into(),
            Some(b' ') => "a space".into(),
            Some(b'\'') => "\"'\"".into(),
            Some(b) if b.is_ascii_graphic() => format!("'{}'", char::from(b)),
            Some(b) => format!("byte {b:#04x}"),
        }
    }

    /// The header text from `start` to `end`, for a message (shortened past 60 bytes).
    fn snippet(&self, start: usize, end: usize) -> String {
        snippet(&self.text[start..end.min(self.text.len())])
    }

    fn value(&mut self, depth: usize) -> Result<Lit, NpyError> {
        self.skip_space();
        let start = self.pos;
        if depth > MAX_NESTING {
            return Err(self.error(
                start,
                format!("values nest more than {MAX_NESTING} levels deep"),
            ));
        }
        let kind = match self.peek() {
            Some(q @ (b'\'' | b'"')) => self.string(q)?,
            Some(b'(') => {
                self.pos += 1;
                let (items, comma) = self.items(b')', depth)?;
                if items.len() == 1 && !comma {
                    // `(x)` is x in parentheses, not a tuple.
                    let inner = items.into_iter().next().map(|l| l.kind);
                    inner.unwrap_or(LitKind::Tuple(Vec::new()))
                } else {
                    LitKind::Tuple(items)
                }
            }
            Some(b'[') => {
                self.pos += 1;
                self.items(b']', depth)?;
                LitKind::List
            }
            Some(b'{') => {
                self.pos += 1;
                LitKind::Dict(self.entries(depth)?)
            }
            Some(b'-' | b'0'..=b'9') => self.int()?,
            Some(b) if b.is_ascii_alphabetic() || b == b'_' => {
                while self
                    .peek()
                    .is_some_and(|b| b.is_ascii_alphanumeric() || b == b'_')
                {
                    self.pos += 1;
                }
                match &self.text[start..self.pos] {
                    b"True" => LitKind::Bool(true),
                    b"False" => LitKind::Bool(false),
                    b"None" => LitKind::None,
                    word => {
                        return Err(self.error(
                            start,
                            format!(
                                "unexpected name '{}': a header holds only strings, integers, \
                                 True, False, None, tuples, lists and dicts",
                                snippet(word)
                            ),
                        ))
                    }
                }
            }
            _ => {
                return Err(self.error(
                    start,
                    format!(
                        "expected a value (a string, an integer, True, False or a tuple), found {}",
                        self.found()
                    ),
                ))
            }
        };
        Ok(Lit {
            kind,
            start,
            end: self.pos,
        })
    }

    /// A quoted string starting at `pos`, quote `q`. Escapes are skipped over, not decoded:
    /// no string luxel needs has any.
    fn string(&mut self, q: u8) -> Result<LitKind, NpyError> {
        let start = self.pos;
        self.pos += 1;
        loop {
            match self.peek() {
                Some(b) if b == q => {
                    self.pos += 1;
                    return Ok(LitKind::Str);
                }
                Some(b'\\') => self.pos += 2,
                Some(b'\n') | None => {
                    return Err(self.error(
                        start,
                        "a string is not closed before the end of its line".into(),
                    ))
                }
                Some(_) => self.pos += 1,
            }
        }
    }

    /// A decimal integer, optionally negative, optionally with Python 2's `L` suffix.
    fn int(&mut self) -> Result<LitKind, NpyError> {
        let start = self.pos;
        let negative = self.peek() == Some(b'-');
        if negative {
            self.pos += 1;
        }
        let digits_start = self.pos;
        let mut magnitude = Some(0u64);
        while let Some(d @ b'0'..=b'9') = self.peek() {
            magnitude = magnitude
                .and_then(|m| m.checked_mul(10))
                .and_then(|m| m.checked_add(u64::from(d - b'0')));
            self.pos += 1;
        }
        if self.pos == digits_start {
            return Err(self.error(
                start,
                format!("expected digits after '-', found {}", self.found()),
            ));
        }
        if let Some(b'L' | b'l') = self.peek() {
            self.pos += 1;
        }
        let word = |b: u8| b.is_ascii_alphanumeric() || b == b'.' || b == b'_';
        if self.peek().is_some_and(word) {
            // A float, a hexadecimal number, a name: show the whole token.
            while self.peek().is_some_and(word) {
                self.pos += 1;
            }
            return Err(self.error(
                start,
                format!(
                    "expected an integer, found '{}'",
                    self.snippet(start, self.pos)
                ),
            ));
        }
        Ok(LitKind::Int {
            negative,
            magnitude,
        })
    }

    /// The items of a tuple or list up to `close`, after the opening bracket; also whether a
    /// comma was seen (which makes `(x,)` a tuple).
    fn items(&mut self, close: u8, depth: usize) -> Result<(Vec<Lit>, bool), NpyError> {
        let mut items = Vec::new();
        let mut comma = false;
        loop {
            self.skip_space();
            if self.peek() == Some(close) {
                self.pos += 1;
                return Ok((items, comma));
            }
            items.push(self.value(depth + 1)?);
            self.skip_space();
            match self.peek() {
                Some(b',') => {
                    comma = true;
                    self.pos += 1;
                }
                Some(b) if b == close => {}
                _ => {
                    return Err(self.error(
                        self.pos,
                        format!(
                            "expected ',' or '{}', found {}",
                            char::from(close),
                            self.found()
                        ),
                    ))
                }
            }
        }
    }

    /// The entries of a dict up to `}`, after the `{`.
    fn entries(&mut self, depth: usize) -> Result<Vec<(Lit, Lit)>, NpyError> {
        let mut entries = Vec::new();
        loop {
            self.skip_space();
            if self.peek() == Some(b'}') {
                self.pos += 1;
                return Ok(entries);
            }
            let key = self.value(depth + 1)?;
            self.skip_space();
            if self.peek() != Some(b':') {
                return Err(self.error(
                    self.pos,
                    format!("expected ':' after a key, found {}", self.found()),
                ));
            }
            self.pos += 1;
            let value = self.value(depth + 1)?;
            entries.push((key, value));
            self.skip_space();
            match self.peek() {
                Some(b',') => self.pos += 1,
                Some(b'}') => {}
                _ => {
                    return Err(self.error(
                        self.pos,
                        format!("expected ',' or '}}', found {}", self.found()),
                    ))
                }
            }
        }
    }
}

/// Bytes for a message: lossy UTF-8 with control characters escaped, at most 60 characters.
fn snippet(bytes: &[u8]) -> String {
    let text = String::from_utf8_lossy(bytes);
    let mut out = String::new();
    for c in text.chars().take(60) {
        if c.is_control() {
            out.extend(c.escape_debug());
        } else {
            out.push(c);
        }
    }
    if text.chars().nth(60).is_some() {
        out.push_str("...");
    }
    out
}

/// Parses the header text (which starts at file offset `base`) into what it says.
fn parse_header(text: &[u8], base: usize) -> Result<Header, NpyError> {
    let mut p = HeaderParser { text, pos: 0, base };
    let lit = p.value(0)?;
    p.skip_space();
    if p.pos < text.len() {
        return Err(p.error(
            p.pos,
            format!(
                "expected only spaces after the header's dict, found {}",
                p.found()
            ),
        ));
    }
    let LitKind::Dict(entries) = lit.kind else {
        return Err(p.error(
            lit.start,
            format!(
                "the header must be a dict such as {{'descr': '<f4', 'fortran_order': False, \
                 'shape': (3,)}}, found {}",
                p.snippet(lit.start, lit.end)
            ),
        ));
    };
    let mut descr = None;
    let mut fortran = None;
    let mut shape = None;
    for (key, value) in &entries {
        let name = match key.kind {
            LitKind::Str => &text[key.start + 1..key.end - 1],
            _ => {
                return Err(p.error(
                    key.start,
                    format!(
                        "expected a key string, found {}",
                        p.snippet(key.start, key.end)
                    ),
                ))
            }
        };
        let slot = match name {
            b"descr" => &mut descr,
            b"fortran_order" => &mut fortran,
            b"shape" => &mut shape,
            _ => {
                return Err(p.error(
                    key.start,
                    format!(
                        "unexpected key '{}': a .npy header holds exactly 'descr', \
                         'fortran_order' and 'shape'",
                        snippet(name)
                    ),
                ))
            }
        };
        if slot.is_some() {
            return Err(p.error(
                key.start,
                format!("the key '{}' appears twice", snippet(name)),
            ));
        }
        *slot = Some(value);
    }
    let missing = |key: &str| p.error(text.len(), format!("the header has no '{key}' key"));
    let descr = descr.ok_or_else(|| missing("descr"))?;
    let fortran = fortran.ok_or_else(|| missing("fortran_order"))?;
    let shape = shape.ok_or_else(|| missing("shape"))?;

    let (dtype, order, descr_text) = match descr.kind {
        LitKind::Str => {
            let s = &text[descr.start + 1..descr.end - 1];
            match dtype_of(s) {
                Some((dtype, order)) => (dtype, order, snippet(s)),
                None => {
                    return Err(NpyError::UnsupportedDtype {
                        descr: format!("'{}'", snippet(s)),
                    })
                }
            }
        }
        // A list is a structured dtype; anything else is no dtype at all.
        _ => {
            return Err(NpyError::UnsupportedDtype {
                descr: p.snippet(descr.start, descr.end),
            })
        }
    };
    let LitKind::Bool(fortran_order) = fortran.kind else {
        return Err(p.error(
            fortran.start,
            format!(
                "'fortran_order' must be True or False, found {}",
                p.snippet(fortran.start, fortran.end)
            ),
        ));
    };
    let LitKind::Tuple(dims) = &shape.kind else {
        let hint = if matches!(shape.kind, LitKind::Int { .. }) {
            " (one dimension is written with a comma: (3,))"
        } else {
            ""
        };
        return Err(p.error(
            shape.start,
            format!(
                "'shape' must be a tuple of integers, found {}{hint}",
                p.snippet(shape.start, shape.end)
            ),
        ));
    };
    if dims.len() > MAX_DIMS {
        return Err(NpyError::TooManyDims { ndim: dims.len() });
    }
    let mut sizes = Vec::with_capacity(dims.len());
    for d in dims {
        let text = p.snippet(d.start, d.end);
        let size = match d.kind {
            LitKind::Int {
                negative: false,
                magnitude: Some(m),
            } => usize::try_from(m).ok(),
            LitKind::Int {
                negative: false,
                magnitude: None,
            } => None,
            LitKind::Int { negative: true, .. } => {
                // -0 is 0 in Python.
                if matches!(
                    d.kind,
                    LitKind::Int {
                        magnitude: Some(0),
                        ..
                    }
                ) {
                    Some(0)
                } else {
                    return Err(
                        p.error(d.start, format!("dimension {text} of 'shape' is negative"))
                    );
                }
            }
            _ => return Err(p.error(d.start, format!("'shape' must hold integers, found {text}"))),
        };
        let Some(size) = size else {
            return Err(p.error(d.start, format!("dimension {text} of 'shape' is too large")));
        };
        sizes.push(size);
    }
    Ok(Header {
        dtype,
        order,
        descr: descr_text,
        fortran_order,
        shape: sizes,
    })
}

/// The element type and byte order of a `descr` string such as `<f4`, or `None` for a type
/// luxel does not read. `|` (no byte order) is accepted only for one-byte types, as numpy
/// writes it; a missing prefix means the machine's order, as in `numpy.dtype('f4')`.
fn dtype_of(descr: &[u8]) -> Option<(NpyDtype, ByteOrder)> {
    let (prefix, code) = match descr.first()? {
        p @ (b'<' | b'>' | b'=' | b'|') => (Some(*p), &descr[1..]),
        _ => (None, descr),
    };
    let dtype = match code {
        b"f4" => NpyDtype::F32,
        b"f8" => NpyDtype::F64,
        b"i8" => NpyDtype::I64,
        b"i4" => NpyDtype::I32,
        b"u4" => NpyDtype::U32,
        b"u1" => NpyDtype::U8,
        b"b1" => NpyDtype::Bool,
        _ => return None,
    };
    let order = match prefix {
        Some(b'<') => ByteOrder::Little,
        Some(b'>') => ByteOrder::Big,
        Some(b'|') if dtype.size() == 1 => ByteOrder::Little,
        Some(b'|') => return None,
        _ => ByteOrder::NATIVE,
    };
    Some((dtype, order))
}

// ---------------------------------------------------------------------------------------------
// Writing
// ---------------------------------------------------------------------------------------------

/// The width numpy leaves for the first dimension when it writes a header, so that a file
/// can later grow along that axis in place: 21 characters less the dimension's own digits.
const GROWTH_AXIS_DIGITS: usize = 21;

/// The preamble and header [`write_npy`] writes for `a`: version 1.0, padded with spaces to
/// make the data start at a multiple of 64 bytes, as numpy's `save`.
pub(crate) fn header_bytes(a: &NpyArray) -> io::Result<Vec<u8>> {
    let mut dict = format!(
        "{{'descr': '{}', 'fortran_order': False, 'shape': {}, }}",
        a.dtype().descr(),
        fmt_shape(a.shape())
    );
    if let Some(first) = a.shape().first() {
        let spare = GROWTH_AXIS_DIGITS.saturating_sub(first.to_string().len());
        dict.extend(std::iter::repeat_n(' ', spare));
    }
    // Pad so that magic (6) + version (2) + length (2) + header (ending in '\n') is a
    // multiple of 64; like numpy, a header that would already fit gets 64 more spaces.
    let unpadded = dict.len() + 1;
    let pad = 64 - (10 + unpadded) % 64;
    let header_len = u16::try_from(unpadded + pad).map_err(|_| {
        // MAX_DIMS dimensions of at most 20 digits come to under 2 KiB.
        io::Error::new(
            io::ErrorKind::InvalidInput,
            "the .npy header does not fit version 1.0's 64 KiB",
        )
    })?;
    let mut out = Vec::with_capacity(10 + usize::from(header_len));
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&[1, 0]);
    out.extend_from_slice(&header_len.to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out.extend(std::iter::repeat_n(b' ', pad));
    out.push(b'\n');
    Ok(out)
}

/// The number of data bytes [`write_npy`] writes after the header.
pub(crate) fn data_len(a: &NpyArray) -> u64 {
    // At most isize::MAX by the array's invariant.
    a.len() as u64 * a.dtype().size() as u64
}

/// Writes little-endian element bytes in blocks of about 64 KiB, so that a large array costs
/// few calls to the writer and no copy of its size.
fn write_elements<T: Copy, const N: usize>(
    w: &mut dyn Write,
    values: &[T],
    to_le: fn(T) -> [u8; N],
) -> io::Result<()> {
    let mut block = Vec::with_capacity(1 << 16);
    for chunk in values.chunks((1 << 16) / N) {
        block.clear();
        for &v in chunk {
            block.extend_from_slice(&to_le(v));
        }
        w.write_all(&block)?;
    }
    Ok(())
}

/// Writes the data bytes of `data`, little-endian.
pub(crate) fn write_data(w: &mut dyn Write, data: &NpyData) -> io::Result<()> {
    match data {
        NpyData::F32(v) => write_elements(w, v, f32::to_le_bytes),
        NpyData::F64(v) => write_elements(w, v, f64::to_le_bytes),
        NpyData::I64(v) => write_elements(w, v, i64::to_le_bytes),
        NpyData::I32(v) => write_elements(w, v, i32::to_le_bytes),
        NpyData::U32(v) => write_elements(w, v, u32::to_le_bytes),
        NpyData::U8(v) => w.write_all(v),
        NpyData::Bool(v) => write_elements(w, v, |b| [u8::from(b)]),
    }
}

/// Writes `a` as a `.npy` file: version 1.0, little-endian, C order, data aligned to 64
/// bytes; the same bytes numpy's `save` writes for the array. [`parse_npy`] reads it back
/// bit for bit (NaN payloads included).
///
/// # Errors
/// Any error of `w`.
pub fn write_npy<W: Write>(mut w: W, a: &NpyArray) -> io::Result<()> {
    w.write_all(&header_bytes(a)?)?;
    write_data(&mut w, a.data())
}

/// Reads a `.npy` file: a regular file (memory-mapped when large) or a FIFO; see
/// [`parse_npy`] for what it accepts.
///
/// # Errors
/// [`NpyReadError`] naming the path: the file cannot be read, is a folder or a device, or
/// is malformed ([`NpyReadError::Npy`]).
pub fn read_npy_file(path: &Path) -> Result<NpyArray, NpyReadError> {
    let bytes = read_input(path).map_err(|e| NpyReadError::from_input(path, e))?;
    parse_npy(&bytes).map_err(|source| NpyReadError::Npy {
        path: path.to_path_buf(),
        source,
    })
}

/// Writes `a` to `path` as a `.npy` file, atomically ([`write_atomic`]): the file appears
/// complete or not at all.
///
/// # Errors
/// [`WriteError`] naming the path.
pub fn write_npy_file(path: &Path, a: &NpyArray) -> Result<(), WriteError> {
    write_atomic(path, |w| write_npy(w, a))
}

#[cfg(test)]
mod tests;
