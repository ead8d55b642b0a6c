//! The `.npz` archives of columnar payloads: a zip of stored (uncompressed) `NAME.npy` members,
//! what `numpy.savez` writes and the service reads and answers (`schemas/columnar.md`).
//!
//! Only what the columnar contract needs: little-endian float64 and int8 arrays in C order,
//! stored members with their CRC-32, no zip64 (an archive below 4 GiB). The writer builds the
//! whole archive in one buffer; the reader checks every member's CRC-32 and header before
//! copying its data out.

use std::collections::HashMap;

/// Element types of the columnar arrays, as `.npy` headers name them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Dtype {
    /// `<f8`: little-endian IEEE float64.
    F64,
    /// `|i1`: int8.
    I8,
}

impl Dtype {
    fn descr(self) -> &'static str {
        match self {
            Dtype::F64 => "<f8",
            Dtype::I8 => "|i1",
        }
    }

    fn size(self) -> usize {
        match self {
            Dtype::F64 => 8,
            Dtype::I8 => 1,
        }
    }
}

/// One float64 member to write: its name (without `.npy`), shape and values in C order.
pub(crate) struct Member<'a> {
    pub name: &'a str,
    pub shape: Vec<usize>,
    pub values: &'a [f64],
}

const LOCAL_SIGNATURE: u32 = 0x0403_4b50;
const CENTRAL_SIGNATURE: u32 = 0x0201_4b50;
const END_SIGNATURE: u32 = 0x0605_4b50;
const LOCAL_SIZE: usize = 30;
const CENTRAL_SIZE: usize = 46;
const END_SIZE: usize = 22;
/// 1980-01-01 00:00, the earliest MS-DOS date: the archive carries no clock.
const DOS_DATE: u16 = (1 << 5) | 1;
/// Byte alignment of every member's array data in a written archive, as the service's own
/// writer aligns it: a reader of the bytes gets aligned float64 views, where unaligned ones
/// cost the service a copy of each array before it solves.
const ALIGN: usize = 64;
/// Extra-field ID of the alignment padding in a local header (zipalign's); readers skip it.
const PADDING_ID: u16 = 0xd935;

/// The local extra field that puts the data of a member whose local header starts at `offset`
/// on an `ALIGN` boundary: empty, or the padding ID, its length and zeros (4 bytes at least).
fn alignment_padding(offset: usize, filename: usize, header: usize) -> Vec<u8> {
    let mut pad = (ALIGN - (offset + LOCAL_SIZE + filename + header) % ALIGN) % ALIGN;
    if pad == 0 {
        return Vec::new();
    }
    if pad < 4 {
        pad += ALIGN;
    }
    let mut extra = Vec::with_capacity(pad);
    put_u16(&mut extra, PADDING_ID);
    put_u16(&mut extra, (pad - 4) as u16);
    extra.resize(pad, 0);
    extra
}

fn npy_header(dtype: Dtype, shape: &[usize]) -> Vec<u8> {
    let dims = match shape {
        [one] => format!("({one},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let mut text = format!(
        "{{'descr': '{}', 'fortran_order': False, 'shape': {dims}, }}",
        dtype.descr()
    );
    // Magic (6), version (2), length (2), text ending in '\n': a multiple of 64 in all.
    let total = 10 + text.len() + 1;
    text.push_str(&" ".repeat((64 - total % 64) % 64));
    text.push('\n');
    let mut header = Vec::with_capacity(10 + text.len());
    header.extend_from_slice(b"\x93NUMPY\x01\x00");
    header.extend_from_slice(&(text.len() as u16).to_le_bytes());
    header.extend_from_slice(text.as_bytes());
    header
}

fn put_u16(out: &mut Vec<u8>, value: u16) {
    out.extend_from_slice(&value.to_le_bytes());
}

fn put_u32(out: &mut Vec<u8>, value: u32) {
    out.extend_from_slice(&value.to_le_bytes());
}

/// Values copied and checksummed per step of `put_f64s` (64 KiB): the CRC-32 reads a block
/// again while it is still in the core's cache, not from memory.
const BLOCK_VALUES: usize = 8 * 1024;

/// Append `values` as little-endian float64 bytes and feed them to `crc`: block by block, one
/// copy of the slice's memory on a little-endian machine (no zero-fill first, no per-value
/// loop; this is most of a 10^5-problem payload's 21.6 MB).
fn put_f64s(out: &mut Vec<u8>, values: &[f64], crc: &mut crc32fast::Hasher) {
    out.reserve(8 * values.len());
    for block in values.chunks(BLOCK_VALUES) {
        let start = out.len();
        if cfg!(target_endian = "little") {
            out.extend_from_slice(f64_bytes(block));
        } else {
            for value in block {
                out.extend_from_slice(&value.to_le_bytes());
            }
        }
        crc.update(&out[start..]);
    }
}

/// The memory of `values` as bytes (native order).
fn f64_bytes(values: &[f64]) -> &[u8] {
    // SAFETY: u8 has alignment 1 and every bit pattern; the slice covers exactly the
    // 8·len bytes `values` owns, borrowed for as long as `values` is.
    unsafe {
        std::slice::from_raw_parts(values.as_ptr().cast::<u8>(), std::mem::size_of_val(values))
    }
}

/// The `.npz` of `members`, in one buffer; `Err` if it would need zip64 (≥ 4 GiB).
pub(crate) fn write(members: &[Member<'_>]) -> Result<Vec<u8>, String> {
    let headers: Vec<Vec<u8>> = members
        .iter()
        .map(|m| npy_header(Dtype::F64, &m.shape))
        .collect();
    let bound: usize = members
        .iter()
        .zip(&headers)
        .map(|(m, h)| {
            2 * (m.name.len() + 4)
                + LOCAL_SIZE
                + CENTRAL_SIZE
                + ALIGN
                + 3
                + h.len()
                + 8 * m.values.len()
        })
        .sum::<usize>()
        + END_SIZE;
    if bound >= u32::MAX as usize {
        return Err(format!("a columnar payload of {bound} bytes needs zip64"));
    }
    let mut out = Vec::with_capacity(bound);
    let mut directory = Vec::new();
    for (member, header) in members.iter().zip(&headers) {
        let values = member.values;
        let filename = format!("{}.npy", member.name);
        let offset = out.len() as u32;
        let size = (header.len() + 8 * values.len()) as u32;
        let local = out.len();
        out.resize(local + LOCAL_SIZE, 0); // filled in once the CRC-32 is known
        out.extend_from_slice(filename.as_bytes());
        let extra = alignment_padding(local, filename.len(), header.len());
        out.extend_from_slice(&extra);
        let mut hasher = crc32fast::Hasher::new();
        hasher.update(header);
        out.extend_from_slice(header);
        put_f64s(&mut out, values, &mut hasher);
        let crc = hasher.finalize();
        let mut fixed = Vec::with_capacity(LOCAL_SIZE);
        put_u32(&mut fixed, LOCAL_SIGNATURE);
        for value in [20, 0, 0, 0, DOS_DATE] {
            put_u16(&mut fixed, value); // version needed, flags, stored, time, date
        }
        for value in [crc, size, size] {
            put_u32(&mut fixed, value);
        }
        put_u16(&mut fixed, filename.len() as u16);
        put_u16(&mut fixed, extra.len() as u16); // the alignment padding
        out[local..local + LOCAL_SIZE].copy_from_slice(&fixed);
        put_u32(&mut directory, CENTRAL_SIGNATURE);
        for value in [(3 << 8) | 20, 20, 0, 0, 0, DOS_DATE] {
            put_u16(&mut directory, value); // made by (unix), needed, flags, stored, time, date
        }
        for value in [crc, size, size] {
            put_u32(&mut directory, value);
        }
        for value in [filename.len() as u16, 0, 0, 0, 0] {
            put_u16(&mut directory, value); // name, extra, comment, disk, internal attributes
        }
        put_u32(&mut directory, 0o100_644 << 16); // a regular file, rw-r--r--
        put_u32(&mut directory, offset);
        directory.extend_from_slice(filename.as_bytes());
    }
    let directory_offset = out.len() as u32;
    out.extend_from_slice(&directory);
    put_u32(&mut out, END_SIGNATURE);
    let count = members.len() as u16;
    for value in [0, 0, count, count] {
        put_u16(&mut out, value);
    }
    put_u32(&mut out, directory.len() as u32);
    put_u32(&mut out, directory_offset);
    put_u16(&mut out, 0); // no comment
    Ok(out)
}

/// One member of a read archive: its `.npy` dtype, shape and data bytes (borrowed).
#[derive(Debug)]
pub(crate) struct Array<'a> {
    pub dtype: Dtype,
    pub shape: Vec<usize>,
    pub data: &'a [u8],
}

impl Array<'_> {
    /// The values of a float64 member: one copy of its bytes on a little-endian machine (the
    /// data need not be aligned for f64 inside the archive).
    pub fn to_f64(&self) -> Vec<f64> {
        if cfg!(target_endian = "little") {
            let mut values = vec![0.0; self.data.len() / 8];
            // SAFETY: as in `f64_bytes`, for the values' memory, borrowed mutably; every bit
            // pattern is a valid f64.
            let bytes = unsafe {
                std::slice::from_raw_parts_mut(
                    values.as_mut_ptr().cast::<u8>(),
                    std::mem::size_of_val(values.as_slice()),
                )
            };
            bytes.copy_from_slice(&self.data[..bytes.len()]);
            values
        } else {
            self.data
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().expect("chunks of 8")))
                .collect()
        }
    }

    /// The values of an int8 member.
    pub fn to_i8(&self) -> Vec<i8> {
        self.data.iter().map(|&b| b as i8).collect()
    }
}

fn u16_at(bytes: &[u8], at: usize) -> Result<u16, String> {
    bytes
        .get(at..at + 2)
        .map(|b| u16::from_le_bytes([b[0], b[1]]))
        .ok_or_else(|| "the archive ends early".to_owned())
}

fn u32_at(bytes: &[u8], at: usize) -> Result<u32, String> {
    bytes
        .get(at..at + 4)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .ok_or_else(|| "the archive ends early".to_owned())
}

/// The members of the `.npz` in `bytes` by name (without `.npy`), borrowing their data.
pub(crate) fn read(bytes: &[u8]) -> Result<HashMap<String, Array<'_>>, String> {
    if bytes.len() < END_SIZE {
        return Err("not a zip archive".to_owned());
    }
    let end = (0..=bytes.len() - END_SIZE)
        .rev()
        .take(END_SIZE + 0xffff)
        .find(|&at| u32_at(bytes, at) == Ok(END_SIGNATURE))
        .ok_or("not a zip archive")?;
    let count = u16_at(bytes, end + 10)? as usize;
    let mut at = u32_at(bytes, end + 16)? as usize;
    let mut arrays = HashMap::with_capacity(count);
    for _ in 0..count {
        if u32_at(bytes, at)? != CENTRAL_SIGNATURE {
            return Err("a broken zip directory".to_owned());
        }
        let method = u16_at(bytes, at + 10)?;
        let crc = u32_at(bytes, at + 16)?;
        let size = u32_at(bytes, at + 24)? as usize;
        let name_len = u16_at(bytes, at + 28)? as usize;
        let skip = name_len + u16_at(bytes, at + 30)? as usize + u16_at(bytes, at + 32)? as usize;
        let local = u32_at(bytes, at + 42)? as usize;
        let name = bytes
            .get(at + CENTRAL_SIZE..at + CENTRAL_SIZE + name_len)
            .and_then(|n| std::str::from_utf8(n).ok())
            .ok_or("a broken zip member name")?;
        at += CENTRAL_SIZE + skip;
        if method != 0 {
            return Err(format!("member {name} is compressed"));
        }
        if u32_at(bytes, local)? != LOCAL_SIGNATURE {
            return Err(format!("member {name}: a broken local header"));
        }
        let start = local
            + LOCAL_SIZE
            + u16_at(bytes, local + 26)? as usize
            + u16_at(bytes, local + 28)? as usize;
        let member = bytes
            .get(start..start + size)
            .ok_or_else(|| format!("member {name} ends beyond the archive"))?;
        if crc32fast::hash(member) != crc {
            return Err(format!("member {name}: CRC-32 mismatch"));
        }
        let array = parse_npy(member).map_err(|e| format!("member {name}: {e}"))?;
        arrays.insert(name.trim_end_matches(".npy").to_owned(), array);
    }
    Ok(arrays)
}

/// A `.npy` member (version 1.0 to 3.0, C order, float64 or int8).
fn parse_npy(member: &[u8]) -> Result<Array<'_>, String> {
    if member.get(..6) != Some(b"\x93NUMPY".as_slice()) {
        return Err("not a .npy".to_owned());
    }
    let (text_start, text_len) = match member.get(6) {
        Some(1) => (10, u16_at(member, 8)? as usize),
        Some(2 | 3) => (12, u32_at(member, 8)? as usize),
        _ => return Err("an unknown .npy version".to_owned()),
    };
    let text = member
        .get(text_start..text_start + text_len)
        .and_then(|t| std::str::from_utf8(t).ok())
        .ok_or("a broken .npy header")?;
    let field = |key: &str| -> Result<&str, String> {
        let after = text
            .split_once(&format!("'{key}':"))
            .ok_or_else(|| format!("no {key} in the .npy header"))?
            .1
            .trim_start();
        Ok(after)
    };
    let descr = field("descr")?;
    let dtype = if descr.starts_with("'<f8'") {
        Dtype::F64
    } else if descr.starts_with("'|i1'") || descr.starts_with("'<i1'") {
        Dtype::I8
    } else {
        return Err(format!(
            "dtype {} is not float64 or int8",
            descr.split(',').next().unwrap_or("")
        ));
    };
    if !field("fortran_order")?.starts_with("False") {
        return Err("Fortran order".to_owned());
    }
    let dims = field("shape")?;
    let dims = dims
        .strip_prefix('(')
        .and_then(|d| d.split_once(')'))
        .ok_or("a broken shape")?
        .0;
    let shape = dims
        .split(',')
        .map(str::trim)
        .filter(|d| !d.is_empty())
        .map(|d| {
            d.parse::<usize>()
                .map_err(|_| format!("a broken shape ({dims})"))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let data = &member[text_start + text_len..];
    // A hostile or broken header may name a shape whose size does not fit in usize: refuse it
    // rather than overflow (a panic in debug builds, a wrapped size in release ones).
    let expected_bytes = shape
        .iter()
        .try_fold(dtype.size(), |bytes, &dim| bytes.checked_mul(dim));
    if expected_bytes != Some(data.len()) {
        return Err(format!("{} data bytes for shape {shape:?}", data.len()));
    }
    Ok(Array { dtype, shape, data })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_is_written_reads_back() {
        let values: Vec<f64> = (0..24).map(|i| f64::from(i) * 0.5 - 3.0).collect();
        let one = [f64::MIN_POSITIVE, -0.0, 1e300];
        let bytes = write(&[
            Member {
                name: "a",
                shape: vec![2, 4, 3],
                values: &values,
            },
            Member {
                name: "b",
                shape: vec![3],
                values: &one,
            },
        ])
        .unwrap();
        let arrays = read(&bytes).unwrap();
        assert_eq!(arrays["a"].shape, vec![2, 4, 3]);
        assert_eq!(arrays["a"].dtype, Dtype::F64);
        assert_eq!(arrays["a"].to_f64(), values);
        assert_eq!(arrays["b"].shape, vec![3]);
        let read_one = arrays["b"].to_f64();
        assert!(read_one
            .iter()
            .zip(one)
            .all(|(a, b)| a.to_bits() == b.to_bits()));
    }

    #[test]
    fn every_member_s_data_starts_on_an_align_boundary() {
        let (three, five): (Vec<f64>, Vec<f64>) = ((0..3).map(f64::from).collect(), vec![0.5; 5]);
        for name in ["a", "com", "required_wrench", "grapple_positions"] {
            let bytes = write(&[
                Member {
                    name,
                    shape: vec![3],
                    values: &three,
                },
                Member {
                    name: "b",
                    shape: vec![5],
                    values: &five,
                },
            ])
            .unwrap();
            let arrays = read(&bytes).unwrap();
            for (key, values) in [(name, &three), ("b", &five)] {
                let data = arrays[key].data;
                let at = data.as_ptr() as usize - bytes.as_ptr() as usize;
                assert_eq!(at % ALIGN, 0, "{key} of {name}: data at {at}");
                assert_eq!(&arrays[key].to_f64(), values);
            }
        }
    }

    #[test]
    fn a_header_is_64_byte_aligned_and_names_its_shape() {
        let header = npy_header(Dtype::F64, &[5]);
        assert_eq!(header.len() % 64, 0);
        let text = std::str::from_utf8(&header[10..]).unwrap();
        assert!(text.contains("'shape': (5,)"), "{text}");
        assert!(text.ends_with('\n'));
    }

    #[test]
    fn a_corrupted_member_is_refused() {
        let values = [1.0, 2.0];
        let mut bytes = write(&[Member {
            name: "a",
            shape: vec![2],
            values: &values,
        }])
        .unwrap();
        let last_data = bytes.len() - END_SIZE - CENTRAL_SIZE - "a.npy".len() - 1;
        bytes[last_data] ^= 1;
        assert!(read(&bytes).unwrap_err().contains("CRC-32"));
        assert!(read(b"not a zip at all, not at all").is_err());
    }

    #[test]
    fn a_shape_too_large_for_memory_is_refused_not_overflowed() {
        let mut member = npy_header(Dtype::F64, &[2]);
        let text_len = member.len() - 10;
        let text = std::str::from_utf8(&member[10..]).unwrap().to_owned();
        // 8 · (2⁶¹ + 2) wraps to 16 bytes, exactly the data that follows: an unchecked product
        // would accept a shape of 2⁶¹ + 2 values over two.
        let huge = text.replace("(2,)", "(2305843009213693954,)");
        let huge = format!("{:<width$}", huge.trim_end(), width = text_len - 1) + "\n";
        assert_eq!(huge.len(), text_len);
        member.truncate(10);
        member.extend_from_slice(huge.as_bytes());
        member.extend_from_slice(&[0u8; 16]);
        let error = parse_npy(&member).unwrap_err();
        assert!(error.contains("data bytes for shape"), "{error}");
    }
}
